"""A .blend's own lights as the rig of a batch task (no bpy here).

A task on a .blend scene with no rig of its own (the job's ``rigs`` left out) is lit by
the .blend's lights: this module reads their layout once per (file content, mode) in a
child bpy process (``python -m rsl_bridge.blender.scene_rig``) and stores it as a rig
TOML in ``OUT/.cache/rigs/``; the shader is translated with that rig (so the cache key of
the translation holds the lights), and the worker sets the light sockets from the
lights at each frame (rsl_bridge.blender.lights.apply_scene_lights): one translation and
one OSL compile serve every frame. A .blend without a light object that renders gives
None (the built-in rig lights it, as before). A file that cannot be read raises
:class:`SceneRigError`.
"""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

from .cache import translator_fingerprint

#: Reads (blend path, mode) -> rig TOML text or None; raises SceneRigError.
Probe = Callable[[str, str], "str | None"]
_NONE = "# no lights\n"


class SceneRigError(RuntimeError):
    """The .blend's lights could not be read."""


def probe_subprocess(blend: str, mode: str, timeout: float = 120.0) -> str | None:
    """Read ``blend``'s lights in a child bpy process (rsl_bridge.blender.scene_rig)."""
    from ..blender.client import _child_env

    with tempfile.TemporaryDirectory(prefix="rsl_scene_rig_") as tmp:
        out = Path(tmp) / "rig.json"
        cmd = [sys.executable, "-m", "rsl_bridge.blender.scene_rig", blend, mode, str(out)]
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout,
                                  env=_child_env())
        except subprocess.TimeoutExpired:
            raise SceneRigError(f"reading the lights of {blend} took over {timeout:g} s"
                                ) from None
        try:
            result = json.loads(out.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            why = "the bpy module is not installed" if "No module named 'bpy'" in (
                proc.stderr or "") else f"exit {proc.returncode}: {(proc.stderr or '')[-800:]}"
            raise SceneRigError(f"cannot read the lights of {blend} ({why}); give the "
                                "job a rig to light it instead") from None
    if not result.get("ok"):
        raise SceneRigError(f"cannot read the lights of {blend}: {result.get('error')}")
    return result.get("toml")


def scene_rig_path(blend: str | Path, mode: str, cache_dir: Path,
                   probe: Probe | None = None) -> Path | None:
    """The rig file of ``blend``'s lights for ``mode`` (see the module docstring), read
    with ``probe`` (default :func:`probe_subprocess`) unless cached; None: no lights."""
    blend = Path(blend)
    try:
        digest = hashlib.sha256(blend.read_bytes()).hexdigest()
    except OSError as exc:
        raise SceneRigError(f"cannot read {blend}: {exc.strerror or exc}") from None
    key = hashlib.sha256(f"{digest}:{mode}:{translator_fingerprint()}".encode()).hexdigest()
    path = cache_dir / f"{key[:32]}.toml"
    if not path.is_file():
        text = (probe or probe_subprocess)(str(blend.resolve()), mode)
        cache_dir.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_text(text if text is not None else _NONE, encoding="utf-8")
        tmp.replace(path)
    return None if path.read_text(encoding="utf-8") == _NONE else path
