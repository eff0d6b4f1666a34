"""The on-disk cache of the checked built-in definitions (``ir/stdlib.sl``, ``ir/stdlights.sl``).

Contract
- :func:`load_or_build` returns ``build()``'s value, from a pickle in :func:`cache_dir`
  when one was written for the same key, else built now and written there (atomically:
  a temporary file in the same folder, then ``os.replace``). The pipeline keeps the value
  in memory too (``pipeline.builtin_ir``), so one process reads the cache at most once.
- The key (:func:`cache_key`) is made of the content of the definition files, the
  package version, the Python version, the package's folder and a fingerprint (name,
  size, modification time) of the front-end code that makes the value (every module of
  the package outside ``blender/``, ``osl/``, ``reference/`` and ``batch/``): a changed
  definition file, a new version, another Python or an edited checker each give another
  key. The file is named
  by a CRC-32 of the key and holds the whole key, compared byte for byte when read (so a
  CRC collision is a miss, never a wrong value; zlib's CRC costs no start-up time, where
  hashlib's OpenSSL would); a file whose key or layout differs is not used.
- Where: ``$RSL_BRIDGE_CACHE`` when set (``off`` turns the cache off), else
  ``$XDG_CACHE_HOME/rsl_bridge``, else ``~/.cache/rsl_bridge``; no cache when there is
  no home folder to find.
- Failure never shows: an unreadable, corrupt or foreign file, a folder that cannot be
  made or written, or a value that does not pickle are logged at DEBUG level (logger
  ``rsl_bridge.cache``) and the value is built (and, where possible, written again).
  The cache only saves time: a hit returns what a build in this process would return.
- Like any pickle, the file is trusted: it lives in the user's own cache folder.
"""

from __future__ import annotations

import os
import pickle
import sys
import zlib
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from . import __version__

ENV = "RSL_BRIDGE_CACHE"
OFF = "off"
FORMAT = 1  # the layout of the pickled payload
PACKAGE_DIR = Path(__file__).parent
_NOT_FRONT_END = ("blender", "osl", "reference", "batch")
KEEP_FILES = 8  # entries of other keys kept beside the newest (other checkouts, Pythons)

#: what the last :func:`load_or_build` did: "hit", "built" (and written), "built-unsaved"
#: (the folder could not be written) or "off"
last_status = ""


def cache_dir() -> Path | None:
    """The cache folder (see the module docstring); None when the cache is off."""
    value = os.environ.get(ENV, "")
    if value.strip().lower() == OFF:
        return None
    if value:
        return Path(value).expanduser()
    xdg = os.environ.get("XDG_CACHE_HOME", "")
    base = Path(xdg) if xdg and Path(xdg).is_absolute() else Path.home() / ".cache"
    return base / "rsl_bridge"


def _code_fingerprint() -> list[str]:
    rows = []
    folders = [("", str(PACKAGE_DIR))]
    while folders:  # os.scandir: a pathlib walk would cost a few ms at every start
        rel, folder = folders.pop()
        with os.scandir(folder) as entries:
            for e in entries:
                if e.is_dir():
                    if e.name != "__pycache__" and (rel or e.name not in _NOT_FRONT_END):
                        folders.append((f"{rel}{e.name}/", e.path))
                elif e.name.endswith(".py"):
                    st = e.stat()
                    rows.append(f"{rel}{e.name}:{st.st_size}:{st.st_mtime_ns}")
    return sorted(rows)


def cache_key(sources: Sequence[Path]) -> bytes:
    """The key of a value built from ``sources`` by this package under this Python."""
    parts = [f"rsl_bridge-defcache-{FORMAT}", __version__, sys.version,
             sys.implementation.cache_tag or "", str(PACKAGE_DIR), *_code_fingerprint()]
    key = b"\0".join(p.encode() for p in parts)
    for src in sources:
        key += b"\0" + src.name.encode() + b"\0" + src.read_bytes()
    return key


def cache_file(folder: Path, key: bytes) -> Path:
    return folder / f"builtins-{zlib.crc32(key):08x}-{len(key):x}.pickle"


def _debug(message: str, *args: object) -> None:
    import logging  # only when there is something to say (it costs start-up time)

    logging.getLogger("rsl_bridge.cache").debug(message, *args)


def _read(path: Path, key: bytes) -> tuple[bool, Any]:
    """(True, value) from a cache file written for ``key``; (False, None) otherwise."""
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        return False, None
    except OSError as exc:
        _debug("cannot read %s: %s", path, exc)
        return False, None
    try:
        payload = pickle.loads(data)
    except Exception as exc:  # any damage: truncated, foreign, classes renamed since
        _debug("unusable cache file %s (%s: %s): rebuilding", path, type(exc).__name__, exc)
        return False, None
    if not (isinstance(payload, dict) and payload.get("format") == FORMAT
            and payload.get("key") == key and "value" in payload):
        _debug("cache file %s was written for another key: rebuilding", path)
        return False, None
    return True, payload["value"]


def _write(folder: Path, path: Path, key: bytes, value: Any) -> bool:
    """Write ``value`` to ``path`` atomically; False (logged) when it cannot be."""
    try:
        data = pickle.dumps({"format": FORMAT, "key": key, "value": value},
                            protocol=pickle.HIGHEST_PROTOCOL)
    except Exception as exc:  # a value that does not pickle: only the cache is lost
        _debug("cannot pickle the built-in definitions (%s: %s)", type(exc).__name__, exc)
        return False
    tmp = folder / f".{path.name}.{os.getpid()}.tmp"
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with open(tmp, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except OSError as exc:
        _debug("cannot write the cache file %s: %s", path, exc)
        try:
            tmp.unlink()
        except OSError:
            pass
        return False
    _prune(folder, path)
    return True


def _prune(folder: Path, keep: Path) -> None:
    """Remove all but the newest KEEP_FILES cache files (best effort)."""
    try:
        files = sorted(folder.glob("builtins-*.pickle"), key=lambda p: p.stat().st_mtime,
                       reverse=True)
        for old in [f for f in files if f != keep][KEEP_FILES:]:
            old.unlink()
    except OSError as exc:
        _debug("cannot prune %s: %s", folder, exc)


def load_or_build(build: Callable[[], Any], sources: Sequence[Path],
                  folder: Path | None = None, use_env: bool = True) -> Any:
    """``build()``'s value, cached on disk under :func:`cache_key` of ``sources`` in
    ``folder`` (default :func:`cache_dir`; ``use_env=False`` with ``folder=None``: no
    cache). Sets :data:`last_status`."""
    global last_status
    if folder is None and use_env:
        try:
            folder = cache_dir()
        except RuntimeError as exc:  # Path.home() or "~user" with no such user
            _debug("no cache folder: %s", exc)
    if folder is None:
        last_status = "off"
        return build()
    try:
        key = cache_key(sources)
    except OSError as exc:  # a definition file unreadable: the build will say why
        _debug("cannot key the cache: %s", exc)
        last_status = "built-unsaved"
        return build()
    path = cache_file(folder, key)
    found, value = _read(path, key)
    if found:
        last_status = "hit"
        return value
    value = build()
    last_status = "built" if _write(folder, path, key, value) else "built-unsaved"
    return value
