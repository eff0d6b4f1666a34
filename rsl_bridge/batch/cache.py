"""Translations cached by content, so a batch (and a second batch) translates each
(shader, mode, rig) once.

The key is a SHA-256 of: the shader file's text, the mode, the defines, the include
folders, the rig file's text, and a fingerprint of the translator (every ``.py`` file of
the rsl_bridge package, so a changed translator never reuses an old result). An entry
(``DIR/<key>.json``) also lists every file the preprocessor read (the includes) with the
SHA-256 of its text; a lookup whose files changed since is a miss. Entries are written
atomically. What is cached: ok, the OSL, the rig as TOML, the diagnostics as rendered
text and their codes, the translation time.

No bpy here (the translation path).
"""

from __future__ import annotations

import hashlib
import json
import time
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

from .store import read_record, write_json_atomically


@dataclass
class Translated:
    """A translation as a batch uses it."""

    ok: bool
    osl: str | None
    rig_toml: str | None
    diagnostics: str = ""
    codes: list[str] = field(default_factory=list)
    seconds: float = 0.0
    cached: bool = False
    key: str = ""
    translation: Any = None  # the api.Translation, when a comparison needs the IR (not cached)
    scene_lights: bool = False  # rig_toml is a .blend's lights, set per frame (not cached)


@lru_cache(maxsize=1)
def translator_fingerprint() -> str:
    """A hash of the rsl_bridge package's Python sources."""
    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        h.update(path.relative_to(root).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def cache_key(shader: Path, mode: str, defines: dict[str, str], include: list[Path],
              rig: Path | None) -> str:
    """The content key of a translation (see the module docstring); OSError when the
    shader or rig cannot be read."""
    parts = {
        "source": _sha(shader.read_bytes()),
        "mode": mode,
        "defines": sorted(defines.items()),
        "include": [str(p) for p in include],
        "rig": _sha(rig.read_bytes()) if rig else None,
        "translator": translator_fingerprint(),
    }
    return _sha(json.dumps(parts, sort_keys=True).encode())


def _deps_unchanged(deps: dict[str, str]) -> bool:
    for name, digest in deps.items():
        try:
            if _sha(Path(name).read_bytes()) != digest:
                return False
        except OSError:
            return False
    return True


def _translate(shader: Path, mode: str, defines: dict[str, str], include: list[Path],
               rig: Path | None) -> tuple[Translated, dict[str, str]]:
    from ..api import Options, translate_file
    from ..diagnostics.render import render_all_text

    start = time.perf_counter()
    opts = Options(include_dirs=list(include), defines=dict(defines), mode=mode)
    tr = translate_file(shader, opts, lights=str(rig) if rig else None)
    diags = tr.diagnostics
    text = render_all_text(diags, tr.smap) if diags else ""
    ok = bool(tr.ok and tr.osl is not None)
    out = Translated(ok, tr.osl if ok else None, tr.rig.to_toml() if ok and tr.rig else None,
                     text, [d.code for d in diags], time.perf_counter() - start)
    deps: dict[str, str] = {}
    pre = tr.front.pre
    for f in pre.files[1:] if pre is not None else []:
        if f.path is not None:
            deps[str(f.path)] = _sha(f.text.encode("utf-8"))
    return out, deps


def translate_cached(shader: Path, mode: str, defines: dict[str, str], include: list[Path],
                     rig: Path | None, cache_dir: Path | None) -> Translated:
    """The translation of ``shader`` from ``cache_dir`` (None: no cache), else made now
    and stored. Include files are compared by the hash of their decoded text."""
    try:
        key = cache_key(shader, mode, defines, include, rig)
    except OSError:
        key = ""
    entry = cache_dir / f"{key}.json" if cache_dir is not None and key else None
    if entry is not None:
        data = read_record(entry)
        if data is not None and _deps_unchanged(data.get("deps", {})):
            out = Translated(**data["translation"])
            out.cached, out.key = True, key
            return out
    out, deps = _translate(shader, mode, defines, include, rig)
    out.key = key
    if entry is not None:
        stored: dict[str, Any] = {k: getattr(out, k) for k in
                                  ("ok", "osl", "rig_toml", "diagnostics", "codes", "seconds")}
        try:
            write_json_atomically(entry, {"deps": deps, "translation": stored})
        except OSError:
            pass  # a cache that cannot be written only costs time
    return out
