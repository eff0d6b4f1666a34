"""The end of a batch: a summary table (stdout), ``results.json``, ``results.csv`` and
``contact_sheet.png`` in the job's output folder, each written atomically.

results.json::

    {"tasks": N, "done": n, "failed": n, "seconds": wall time of the run,
     "output": folder, "results": [record, ...]}   # one record per task, in task order

A record (rsl_bridge.batch.run): id, shader, rel, scene, mode, rig, size, spp, frame,
image (relative to the folder), status (done | failed), stage and error when failed,
diagnostics (rendered text) and codes, translate_seconds, translation_cached,
render_seconds (Cycles), render_setup_seconds, render_compile_seconds,
render_total_seconds (inside the worker), task_seconds (as the engine saw it), mean;
with ``compare``: compared, rmse, max_abs_error, reference_passes (or compare_note).
results.csv has one row per task with :data:`CSV_COLUMNS`.

The contact sheet: one cell per task (at most :data:`SHEET_LIMIT`), the image scaled to
:data:`CELL` pixels, the shader's relative name and the task's axes under it, and its
status (a red cell with the failed stage for a failure). Images are read and written with
the PyPI OpenImageIO (no bpy in this process); without it the sheet is skipped with a
message. In a bpy process (scripts/batch_render.py --job) the OpenImageIO bundled with
bpy is used, which has no fonts: that sheet has no labels (stderr says so).
"""

from __future__ import annotations

import csv
import io
import os
import sys
from pathlib import Path
from typing import Any

from .store import temporary_beside, write_json_atomically

CSV_COLUMNS = ("id", "status", "stage", "rel", "scene", "mode", "size", "spp", "frame",
               "image", "codes", "translate_seconds", "translation_cached", "render_seconds",
               "render_total_seconds", "task_seconds", "compared", "rmse", "max_abs_error",
               "reference_passes", "error")
CELL = 128
LABEL = 30
SHEET_LIMIT = 400


def summary_table(records: list[dict[str, Any]]) -> str:
    """A plain-text table of the tasks (one line each) and the totals."""
    rows = [("status", "shader", "scene", "mode", "frame", "render s", "max err",
             "image / error")]
    for r in records:
        err = (r.get("error") or "").splitlines()
        what = r["image"] if r.get("status") == "done" else f"{r.get('stage')}: " + (
            err[0][:60] if err else "")
        sec, err_max = r.get("render_seconds"), r.get("max_abs_error")
        rows.append((r.get("status", "?"), r["rel"], Path(r["scene"]).stem, r["mode"],
                     "" if r.get("frame") is None else str(r["frame"]),
                     f"{sec:.3f}" if isinstance(sec, float) else "",
                     f"{err_max:.2g}" if isinstance(err_max, float) else "", what))
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]) - 1)]
    lines = ["  ".join(c.ljust(w) for c, w in zip(row, widths, strict=False)) + "  " + row[-1]
             for row in rows]
    done = sum(r.get("status") == "done" for r in records)
    lines.append(f"{len(records)} task(s): {done} done, {len(records) - done} failed")
    return "\n".join(lines)


def _csv_text(records: list[dict[str, Any]]) -> str:
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=CSV_COLUMNS, extrasaction="ignore")
    writer.writeheader()
    for r in records:
        row = dict(r)
        row["codes"] = " ".join(r.get("codes") or [])
        row["error"] = (r.get("error") or "").splitlines()[0] if r.get("error") else ""
        writer.writerow(row)
    return buf.getvalue()


def _write_text(path: Path, text: str) -> None:
    tmp = temporary_beside(path)
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


def write_report(job: Any, records: list[dict[str, Any]], seconds: float) -> None:
    """Write the table, results.json, results.csv and the contact sheet."""
    out = Path(job.output)
    done = sum(r.get("status") == "done" for r in records)
    write_json_atomically(out / "results.json", {
        "tasks": len(records), "done": done, "failed": len(records) - done,
        "seconds": round(seconds, 3), "output": str(out), "results": records})
    _write_text(out / "results.csv", _csv_text(records))
    print(summary_table(records))
    try:
        contact_sheet(out, records, out / "contact_sheet.png")
    except ImportError:
        print("batch: no contact sheet (the OpenImageIO module is not installed)",
              file=sys.stderr)
    print(f"batch: {done}/{len(records)} done in {seconds:.1f} s; results in "
          f"{out / 'results.json'}", file=sys.stderr)


class _Text:
    """Text on an image; an OpenImageIO built without FreeType (the one bundled with bpy)
    draws none: then the sheet has no labels and says so once."""

    def __init__(self, oiio: Any) -> None:
        self.oiio = oiio
        self.works = True

    def __call__(self, buf: Any, x: int, y: int, text: str, size: int,
                 colour: tuple[float, float, float]) -> None:
        if self.works and not self.oiio.ImageBufAlgo.render_text(buf, x, y, text, size, "",
                                                                 colour):
            self.works = False
            buf.geterror()
            print("batch: the contact sheet has no labels (this OpenImageIO has no fonts)",
                  file=sys.stderr)


def _cell(oiio: Any, out: Path, rec: dict[str, Any], text: _Text) -> Any:
    """One contact-sheet cell: the image (or red) above two lines of text."""
    spec = oiio.ImageSpec(CELL, CELL + LABEL, 3, oiio.FLOAT)
    cell = oiio.ImageBuf(spec)
    ok = rec.get("status") == "done"
    if ok:
        src = oiio.ImageBuf(str(out / rec["image"]))
        small = oiio.ImageBufAlgo.resize(src, roi=oiio.ROI(0, CELL, 0, CELL, 0, 1, 0, 3))
        oiio.ImageBufAlgo.paste(cell, 0, 0, 0, 0, small)
    else:
        oiio.ImageBufAlgo.fill(cell, (0.45, 0.05, 0.05), roi=oiio.ROI(0, CELL, 0, CELL))
        text(cell, 6, CELL // 2, f"FAILED: {rec.get('stage')}", 13, (1, 1, 1))
    frame = f" f{rec['frame']}" if rec.get("frame") is not None else ""
    name = rec["rel"] if len(rec["rel"]) <= 20 else "..." + rec["rel"][-17:]
    colour = (1, 1, 1) if ok else (1, 0.4, 0.4)
    text(cell, 3, CELL + 12, name, 12, colour)
    axes = f"{Path(rec['scene']).stem} {rec['mode']}{frame} {'ok' if ok else 'FAILED'}"
    text(cell, 3, CELL + 26, axes, 11, colour)
    return cell


def contact_sheet(out: Path, records: list[dict[str, Any]], path: Path) -> Path | None:
    """Write the contact sheet of ``records`` to ``path`` (see the module docstring)."""
    import OpenImageIO as oiio

    shown = records[:SHEET_LIMIT]
    if not shown:
        return None
    cols = min(8, len(shown))
    rows = (len(shown) + cols - 1) // cols
    pad = 4
    width, height = cols * (CELL + pad) + pad, rows * (CELL + LABEL + pad) + pad
    sheet = oiio.ImageBuf(oiio.ImageSpec(width, height, 3, oiio.FLOAT))
    oiio.ImageBufAlgo.fill(sheet, (0.12, 0.12, 0.12))
    text = _Text(oiio)
    for i, rec in enumerate(shown):
        x = pad + (i % cols) * (CELL + pad)
        y = pad + (i // cols) * (CELL + LABEL + pad)
        oiio.ImageBufAlgo.paste(sheet, x, y, 0, 0, _cell(oiio, out, rec, text))
    tmp = temporary_beside(path)
    sheet.set_write_format(oiio.UINT8)
    if not sheet.write(str(tmp)):
        tmp.unlink(missing_ok=True)
        raise OSError(f"cannot write {path}: {oiio.geterror()}")
    os.replace(tmp, path)
    return path
