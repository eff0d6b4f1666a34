"""Render one OSL shader in this (bpy) process from a job file; the child side of
``rsl_bridge.blender.client``.

    python -m rsl_bridge.blender.render_worker JOB.json

JOB.json::

    {"osl": "shader.osl",        # the OSL source file (required)
     "scene": "plane",           # a built-in scene name or a .blend path (required)
     "rig": "rig.toml",          # optional: the light rig (null: the scene's own lights)
     "resolution": 32, "samples": 1,            # optional (64, 1)
     "output": "render.exr",     # the multilayer EXR to write (required)
     "png": "render.png",        # optional: also an 8-bit sRGB PNG of Combined
     "passes": true,             # optional: Position, Normal, UV, Depth passes
     "kind": null,               # optional: surface | displacement (default: from the OSL)
     "filter_width": 1.5,        # optional: pixel filter width (default 0.01, exact)
     "max_bounces": 0,           # optional: Cycles' bounce limit (default: the scene's)
     "result": "result.json"}    # optional (default: OUTPUT + ".json")

The result JSON: ``{"ok": true, "exr", "png", "width", "height", "passes": [names],
"seconds" (render), "compile_seconds", "setup_seconds", "total_seconds"}`` or ``{"ok":
false, "error": message, "kind": "compile" | "job" | "render"}``. Exit status 0 on
success, 1 when the shader does not compile or the render fails, 2 for a bad job.

Persistent mode (``rsl_bridge.blender.client.Worker``, the batch engine)::

    python -m rsl_bridge.blender.render_worker --serve

renders many tasks in one process (see :mod:`rsl_bridge.blender.serve`): one JSON request
per line on stdin, one JSON reply per line on the original stdout (Blender's own output
goes to stderr) and ends at the end of its stdin. Both modes die with their parent
(Linux ``PR_SET_PDEATHSIG`` and a watch of the parent id).
"""

from __future__ import annotations

import json
import sys
import time
import traceback
from pathlib import Path
from typing import Any

EXIT_OK, EXIT_FAILED, EXIT_BAD_JOB = 0, 1, 2


class JobError(Exception):
    """The job file is missing, malformed or names files that cannot be read."""


def read_job(path: str | Path) -> dict[str, Any]:
    try:
        job = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise JobError(f"cannot read the job {path}: {exc}") from exc
    if not isinstance(job, dict):
        raise JobError("the job must be a JSON object")
    for key in ("osl", "scene", "output"):
        if not isinstance(job.get(key), str) or not job[key]:
            raise JobError(f"the job needs a string {key!r}")
    return job


def run_job(job: dict[str, Any]) -> dict[str, Any]:
    """Render ``job`` (see the module docstring); raises JobError or OSLCompileError."""
    start = time.perf_counter()
    from ..rig import Rig, RigError
    from .render import render_osl, save_png, setup_osl_path

    setup_osl_path()
    try:
        osl_text = Path(job["osl"]).read_text(encoding="utf-8")
        rig = Rig.from_toml(job["rig"]) if job.get("rig") else None
    except (OSError, RigError) as exc:
        raise JobError(str(exc)) from exc
    out = Path(job["output"])
    out.parent.mkdir(parents=True, exist_ok=True)
    result = render_osl(
        osl_text,
        job["scene"],
        rig,
        resolution=int(job.get("resolution", 64)),
        samples=int(job.get("samples", 1)),
        out_path=out,
        passes=bool(job.get("passes", True)),
        shader_kind=job.get("kind"),
        filter_width=job.get("filter_width"),
        volume=job.get("volume"),
        interior=job.get("interior"),
        max_bounces=job.get("max_bounces"),
    )
    png = job.get("png")
    if png:
        save_png(png, result["combined"])
    height, width = result["combined"].shape[:2]
    return {
        "ok": True,
        "exr": str(out.resolve()),
        "png": str(Path(png).resolve()) if png else None,
        "width": width,
        "height": height,
        "passes": ["Combined"] + [k for k in ("Position", "Normal", "UV", "Depth") if k in result],
        "seconds": result["seconds"],
        "compile_seconds": result["compile_seconds"],
        "setup_seconds": result["setup_seconds"],
        "total_seconds": time.perf_counter() - start,
        "camera": result.get("camera"),
        "coordsys": result.get("coordsys"),
    }


def main(argv: list[str]) -> int:
    if argv == ["--serve"]:
        from .serve import serve

        return serve()
    from .serve import die_with_parent

    die_with_parent()
    if len(argv) != 1:
        print("usage: python -m rsl_bridge.blender.render_worker JOB.json | --serve", file=sys.stderr)
        return EXIT_BAD_JOB
    job: dict[str, Any] = {}
    try:
        job = read_job(argv[0])
        result, status = run_job(job), EXIT_OK
    except JobError as exc:
        result, status = {"ok": False, "kind": "job", "error": str(exc)}, EXIT_BAD_JOB
    except Exception as exc:  # headless runs end with a non-zero exit on any exception
        from .coordsys import CoordSysError
        from .render import OSLCompileError

        kind = ("compile" if isinstance(exc, OSLCompileError) else
                "coordsys" if isinstance(exc, CoordSysError) else "render")
        if kind == "render":
            traceback.print_exc()
        result, status = {"ok": False, "kind": kind, "error": str(exc)}, EXIT_FAILED
    target = job.get("result") or (job["output"] + ".json" if job.get("output") else None)
    if target:
        try:
            Path(target).write_text(json.dumps(result, indent=1) + "\n", encoding="utf-8")
        except OSError as exc:
            print(f"render_worker: cannot write {target}: {exc}", file=sys.stderr)
            status = status or EXIT_FAILED
    if not result["ok"]:
        print(f"render_worker: error: {result['error']}", file=sys.stderr)
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
