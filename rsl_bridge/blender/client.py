"""Render OSL in a child Blender (bpy) process, from a process that must not import bpy
(tests, the compare tool, ``make demo``). This module imports neither bpy nor anything that
does; it reads the EXR back with the PyPI OpenImageIO (fine here: no bpy in this process).

    result = render_subprocess(osl_text, "plane", rig, resolution=32, samples=1,
                               out_dir="out/")
    result["combined"]          # (H, W, 4) float32, row 0 = top
    result["Position"], ...     # Normal, UV, Depth
    result["seconds"]           # the render itself; "wall_seconds": the whole child

The child is ``python -m rsl_bridge.blender.render_worker JOB.json`` run with
``sys.executable`` (or ``python=``), this checkout first on PYTHONPATH. A failure raises
:class:`RenderError` with the worker's message (oslc's errors for a compile failure).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from ..rig import Rig

PROJECT_ROOT = Path(__file__).resolve().parents[2]


class RenderError(RuntimeError):
    """The child render failed: ``kind`` is compile, job, render or crash."""

    def __init__(self, message: str, kind: str = "render", log: str = "") -> None:
        self.kind = kind
        self.log = log
        super().__init__(message)


def _rig_file(rig: Rig | str | Path | None, out_dir: Path) -> str | None:
    if rig is None:
        return None
    if isinstance(rig, Rig):
        path = out_dir / "rig.toml"
        path.write_text(rig.to_toml(), encoding="utf-8")
        return str(path)
    return str(Path(rig).resolve())


def _child_env() -> dict[str, str]:
    env = dict(os.environ)
    paths = [str(PROJECT_ROOT)] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p]
    env["PYTHONPATH"] = os.pathsep.join(paths)
    return env


def run_worker(job: dict[str, Any], out_dir: Path, python: str | None = None,
               timeout: float = 300.0) -> dict[str, Any]:
    """Write ``job`` to ``out_dir/job.json``, run the worker, return its result JSON."""
    job_path = out_dir / "job.json"
    job.setdefault("result", str(out_dir / "result.json"))
    job_path.write_text(json.dumps(job, indent=1), encoding="utf-8")
    cmd = [python or sys.executable, "-m", "rsl_bridge.blender.render_worker", str(job_path)]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout,
                              env=_child_env(), cwd=str(out_dir))
    except subprocess.TimeoutExpired as exc:
        raise RenderError(f"the render did not finish in {timeout:.0f} s", "crash") from exc
    log = (proc.stdout or "") + (proc.stderr or "")
    try:
        result = json.loads(Path(job["result"]).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        if "No module named 'bpy'" in log:
            raise RenderError("the bpy module is not installed in this Python", "crash",
                              log) from None
        raise RenderError(f"the render process failed (exit {proc.returncode}):\n"
                          f"{log[-3000:]}", "crash", log) from None
    if not result.get("ok"):
        raise RenderError(result.get("error", "unknown error"), result.get("kind", "render"),
                          log)
    result["log"] = log
    return result


def read_exr(path: str | Path) -> dict[str, Any]:
    """The passes of a Cycles multilayer EXR, read with the PyPI OpenImageIO."""
    import OpenImageIO

    from .exr import read_passes

    return read_passes(path, OpenImageIO)


def render_subprocess(
    osl_text: str,
    scene: str | Path,
    rig: Rig | str | Path | None = None,
    resolution: int = 64,
    samples: int = 1,
    out_dir: str | Path = ".",
    *,
    png: bool = False,
    passes: bool = True,
    shader_kind: str | None = None,
    python: str | None = None,
    timeout: float = 300.0,
    filter_width: float | None = None,
) -> dict[str, Any]:
    """Render ``osl_text`` on ``scene`` (a built-in scene name or a .blend) in a child
    process; files go to ``out_dir`` (shader.osl, job.json, render.exr, result.json and,
    with ``png``, render.png). ``filter_width``: Cycles' pixel filter width in pixels
    (Blackman-Harris; None keeps the exact-comparison 0.01). Returns {"combined", "Position", "Normal", "UV", "Depth",
    "seconds", "compile_seconds", "setup_seconds", "total_seconds", "wall_seconds",
    "exr", "png"}. Raises :class:`RenderError`."""
    start = time.perf_counter()
    out = Path(out_dir).resolve()
    out.mkdir(parents=True, exist_ok=True)
    osl_path = out / "shader.osl"
    osl_path.write_text(osl_text, encoding="utf-8")
    is_blend = str(scene).endswith(".blend")
    job: dict[str, Any] = {
        "osl": str(osl_path),
        "scene": str(Path(scene).resolve()) if is_blend else str(scene),
        "rig": _rig_file(rig, out),
        "resolution": int(resolution),
        "samples": int(samples),
        "output": str(out / "render.exr"),
        "png": str(out / "render.png") if png else None,
        "passes": passes,
        "kind": shader_kind,
        "filter_width": filter_width,
    }
    result = run_worker(job, out, python, timeout)
    layers = read_exr(result["exr"])
    images: dict[str, Any] = {"combined": layers["Combined"]}
    images.update({k: v for k, v in layers.items() if k != "Combined"})
    keys = ("seconds", "compile_seconds", "setup_seconds", "total_seconds", "exr", "png",
            "log", "camera")
    images.update({k: result.get(k) for k in keys})
    images["wall_seconds"] = time.perf_counter() - start
    return images
