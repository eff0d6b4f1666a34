"""Batch throughput: persistent bpy workers (rsl_bridge.batch, 1 and 2 local workers)
against one fresh bpy process per task (what ``rsl-bridge batch`` did before), and what
the translation cache saves on a second run of the same job.

Tasks: every seed shader (tests/seed/*.sl) on the sphere and plane scenes, 96x96, 1 spp,
exact mode. Per engine: wall time, tasks per second, the sum of Cycles' render times, and
the per-task overhead = wall time minus Cycles' render time, per task (for the serial
runs, over the whole run including start-up; and per task as the engine saw it, i.e. the
steady state). Two workers on a 2-core machine shared with other work: read the ratios.

    python bench/batch.py    # prints a JSON summary, writes bench/results/batch.json
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from rsl_bridge.api import Options, translate_file  # noqa: E402
from rsl_bridge.batch.job import make_job, tasks  # noqa: E402
from rsl_bridge.batch.run import run_job  # noqa: E402
from rsl_bridge.blender.client import render_subprocess  # noqa: E402

SIZE, SPP = 96, 1
SCENES = ["sphere", "plane"]
SHADERS = sorted((ROOT / "tests" / "seed").glob("*.sl"))


def one_process_per_task(work: Path) -> dict:
    """Translate and render each task in a fresh bpy child, one after another."""
    job = make_job({"shaders": [str(p) for p in SHADERS], "scenes": SCENES,
                    "sizes": [SIZE], "spp": [SPP], "output": str(work), "root": ROOT})
    start = time.perf_counter()
    renders, overheads = [], []
    for task in tasks(job):
        t0 = time.perf_counter()
        tr = translate_file(task.shader, Options())
        r = render_subprocess(tr.osl, task.scene, tr.rig, resolution=SIZE, samples=SPP,
                              out_dir=work / task.id, passes=False, png=True)
        renders.append(r["seconds"])
        overheads.append(time.perf_counter() - t0 - r["seconds"])
    wall = time.perf_counter() - start
    return _summary(wall, renders, overheads, 1)


def persistent(out: Path, jobs: int) -> dict:
    """One run of the batch engine with ``jobs`` workers into ``out``."""
    job = make_job({"shaders": [str(p) for p in SHADERS], "scenes": SCENES,
                    "sizes": [SIZE], "spp": [SPP], "output": str(out), "jobs": jobs,
                    "root": ROOT})
    sink = io.StringIO()
    start = time.perf_counter()
    with contextlib.redirect_stdout(sink), contextlib.redirect_stderr(sink):
        code = run_job(job)
    wall = time.perf_counter() - start
    if code != 0:
        raise RuntimeError(f"the batch failed:\n{sink.getvalue()[-3000:]}")
    recs = json.loads((out / "results.json").read_text())["results"]
    renders = [r["render_seconds"] for r in recs]
    overheads = [r["task_seconds"] - r["render_seconds"] for r in recs]
    out_sum = _summary(wall, renders, overheads, jobs)
    out_sum["translate_seconds_sum"] = round(sum(r["translate_seconds"] for r in recs
                                                 if not r["translation_cached"]), 3)
    out_sum["translations_from_cache"] = sum(bool(r["translation_cached"]) for r in recs)
    return out_sum


def _summary(wall: float, renders: list[float], overheads: list[float], jobs: int) -> dict:
    n = len(renders)
    return {
        "tasks": n, "workers": jobs, "wall_s": round(wall, 3),
        "tasks_per_s": round(n / wall, 3),
        "render_s_sum": round(sum(renders), 3),
        "overhead_per_task_s_whole_run": round((wall * jobs - sum(renders)) / n, 4),
        "overhead_per_task_s_median": round(statistics.median(overheads), 4),
    }


def main() -> int:
    with tempfile.TemporaryDirectory(prefix="rsl_bridge_bench_batch_") as tmp:
        work = Path(tmp)
        baseline = one_process_per_task(work / "baseline")
        one = persistent(work / "one", 1)
        one_again = persistent(work / "one", 1)  # the same folder: translations cached
        two = persistent(work / "two", 2)
    result = {
        "size": SIZE, "spp": SPP, "scenes": SCENES, "shaders": len(SHADERS),
        "load_average_at_end": os.getloadavg()[0],
        "one_process_per_task": baseline,
        "persistent_1_worker": one,
        "persistent_1_worker_second_run_cached": one_again,
        "persistent_2_workers": two,
        "speedup_1_worker": round(one["tasks_per_s"] / baseline["tasks_per_s"], 2),
        "speedup_2_workers": round(two["tasks_per_s"] / baseline["tasks_per_s"], 2),
        "translation_seconds_saved_by_cache": round(
            one["translate_seconds_sum"] - one_again["translate_seconds_sum"], 3),
    }
    out = ROOT / "bench" / "results" / "batch.json"
    out.write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps({k: result[k] for k in ("speedup_1_worker", "speedup_2_workers",
                                             "translation_seconds_saved_by_cache")}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
