"""The output folder of a batch job: where each task's files go, and how a finished task
is committed so that an interrupted batch can resume without trusting half-written files.

Layout of ``OUT/`` (``OUT`` is the job's ``output``)::

    images/<shader's relative path>/<scene>.<mode>[.<size>px][.<spp>spp][.f<frame>].png
    records/<task id>.json      one record per task (status, times, diagnostics)
    events.jsonl                one line per committed render: {"event": "done", "id", "pid"}
    results.json, results.csv, contact_sheet.png     written at the end (rsl_bridge.batch.report)
    .cache/translate/           the translation cache (rsl_bridge.batch.cache)

Commit protocol (:func:`commit`), the same for local workers and Dask: the image is first
written under a temporary name beside its final name (``.NAME.PID.tmp.png``); then the
record is written atomically (temporary file, ``os.replace``); then the image is renamed
into place, which is the commit point; then the ``done`` event is appended. A task is
finished when its record says ``done`` AND its image exists (:func:`finished`), so a kill
at any moment leaves either a finished task or one that runs again; never a trusted
partial file. :func:`sweep_temporaries` removes temporaries a killed run left behind.

This module imports neither bpy nor OpenImageIO (the bpy worker imports it).
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

TMP_MARK = ".tmp"


def temporary_beside(final: str | Path) -> Path:
    """A temporary name in ``final``'s folder that keeps its extension (OpenImageIO picks
    the format from it): ``.NAME.PID.tmp.EXT``."""
    final = Path(final)
    return final.with_name(f".{final.stem}.{os.getpid()}{TMP_MARK}{final.suffix}")


def write_json_atomically(path: str | Path, data: Any) -> None:
    """``data`` as JSON at ``path`` via a temporary file and ``os.replace``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=TMP_MARK, dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            json.dump(data, fh, indent=1)
            fh.write("\n")
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def append_event(events: str | Path, event: dict[str, Any]) -> None:
    """One JSON line appended to ``events`` (a single ``write`` with O_APPEND: lines of
    concurrent writers do not interleave)."""
    line = (json.dumps(event, separators=(",", ":")) + "\n").encode("utf-8")
    fd = os.open(events, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
    try:
        os.write(fd, line)
    finally:
        os.close(fd)


def commit(record: dict[str, Any], record_path: str | Path, files: dict[str, str],
           events: str | Path | None) -> None:
    """Commit a rendered task: ``files`` maps each temporary file to its final name (the
    first one, the image, is renamed last: the commit point). See the module docstring."""
    write_json_atomically(record_path, record)
    items = list(files.items())
    for tmp, final in items[1:] + items[:1]:
        os.replace(tmp, final)
    if events:
        append_event(events, {"event": "done", "id": record.get("id"), "pid": os.getpid()})


def read_record(path: str | Path) -> dict[str, Any] | None:
    """The record at ``path``, or None when it is missing or unreadable."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def finished(record: dict[str, Any] | None, image: str | Path) -> bool:
    """Whether a task is finished: its record says done and its image (and the EXR the
    record names, relative to the image's folder) are in place."""
    if not record or record.get("status") != "done" or not Path(image).is_file():
        return False
    exr = record.get("exr")
    return not exr or (Path(image).parent / Path(exr).name).is_file()


def sweep_temporaries(folder: str | Path) -> int:
    """Remove the temporaries (``*.tmp*``) an interrupted run left under ``folder``;
    returns how many."""
    count = 0
    root = Path(folder)
    if not root.is_dir():
        return 0
    for path in root.rglob(f".*{TMP_MARK}*"):
        if path.is_file():
            path.unlink(missing_ok=True)
            count += 1
    return count


def read_events(events: str | Path) -> list[dict[str, Any]]:
    """The events of ``events`` (a torn last line from a kill is skipped)."""
    try:
        lines = Path(events).read_text(encoding="utf-8").splitlines()
    except OSError:
        return []
    out = []
    for line in lines:
        try:
            out.append(json.loads(line))
        except ValueError:
            continue
    return out
