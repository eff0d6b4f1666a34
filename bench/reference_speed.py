"""Speed of the numpy reference evaluator: shading points per second.

For each seed surface shader (tests/seed/*.sl), evaluate it on a 512 x 512 grid of
shading points (the sphere scene's hit points tiled to 512 * 512 = 262,144 lanes, so
every lane is a real surface point) under two lights, float64 (``--float32``), and
report the best of ``--repeat`` runs. Two rigs of two lights each: ``default`` (the
default rig: pointlight "key" + ambientlight "fill") and ``direct`` (two lights that
both run in every illuminance loop: the pointlight "key" + a spotlight). The shading
points are computed once, outside the timing; the timing covers ``machine.evaluate``
(parameter setup, the shader, the lights, the outputs).

Each row also has the peak memory one evaluation allocates (tracemalloc, MiB per million
points), and ``against_cycles`` puts each shader's CPU time (default rig) next to Cycles'
render of it (exact mode, 1 spp, the same size, bench/shading_cost.py's in-process
renders), also scaled to the number of points Cycles shades (the sphere's hit pixels).

Prints one JSON line: {"bench": "reference_speed", "points": ..., "machine": ...,
"results": {rig: {shader: {"seconds": s, "points_per_s": p, ...}}}, "against_cycles":
{...}, "target_plastic": 1e6}.
Run:  .venv/bin/python bench/reference_speed.py [--size 512] [--repeat 3] [--float32]
      [--no-cycles]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from rsl_bridge.api import translate_file  # noqa: E402
from rsl_bridge.diagnostics import Reporter  # noqa: E402
from rsl_bridge.pipeline import light_shaders  # noqa: E402
from rsl_bridge.reference.images import flatten, scene_info  # noqa: E402
from rsl_bridge.reference.machine import evaluate  # noqa: E402
from rsl_bridge.rig import Light, Rig, default_rig  # noqa: E402
from rsl_bridge.scenes import get_scene, shade_scene  # noqa: E402


def lanes(size: int) -> dict[str, np.ndarray]:
    """size*size shading points: the sphere's hit points at 256^2, tiled."""
    scene = get_scene("sphere")
    flat, _hit = flatten(shade_scene(scene, 256, 256))
    count = size * size
    out: dict[str, np.ndarray] = {}
    for key, value in flat.items():
        if key == "E" or value.ndim == 0:
            out[key] = value
            continue
        reps = -(-count // len(value))
        out[key] = np.concatenate([value] * reps)[:count]
    out.pop("triangle", None)
    return out


def rigs() -> dict[str, Rig]:
    key = default_rig().by_name("key")
    spot = Light("spot", "spotlight", {"intensity": 60.0, "from": (3.0, -3.0, 3.0),
                                       "to": (0.0, 0.0, 0.0), "coneangle": 0.5})
    return {"default": default_rig(), "direct": Rig([key, spot])}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--float32", action="store_true")
    ap.add_argument("--only", action="append", default=[], help="shader file stem")
    ap.add_argument("--no-cycles", action="store_true",
                    help="skip the per-shader Cycles renders (against_cycles)")
    args = ap.parse_args(argv)
    load_before = os.getloadavg()
    inputs = lanes(args.size)
    n = len(inputs["P"])
    scene = scene_info(get_scene("sphere"), 256, 256)
    dtype = np.float32 if args.float32 else np.float64
    results: dict[str, dict[str, dict[str, float]]] = {}
    for rig_name, rig in rigs().items():
        table = results.setdefault(rig_name, {})
        for path in sorted((ROOT / "tests" / "seed").glob("*.sl")):
            if args.only and path.stem not in args.only:
                continue
            tr = translate_file(path, lights=rig)
            if tr.shader is None or tr.shader.kind != "surface":
                continue
            lights = light_shaders(rig, Reporter())
            best = best_cpu = float("inf")
            for _ in range(args.repeat):
                t0, c0 = time.perf_counter(), time.process_time()
                evaluate(tr.shader, lights, inputs, dtype, scene=scene, reporter=Reporter())
                best = min(best, time.perf_counter() - t0)
                best_cpu = min(best_cpu, time.process_time() - c0)
            table[path.stem] = {"seconds": round(best, 4), "points_per_s": round(n / best),
                                "cpu_seconds": round(best_cpu, 4),
                                "peak_mib_per_million_points": round(
                                    peak_bytes(tr.shader, lights, inputs, dtype, scene)
                                    / n * 1e6 / 2**20, 1)}
    out = {"bench": "reference_speed", "points": n, "lights": 2,
           "loadavg_before": [round(x, 2) for x in load_before],
           "dtype": np.dtype(dtype).name, "cpus": os.cpu_count(),
           "machine": platform.processor() or platform.machine(),
           "numpy": np.__version__, "results": results, "target_plastic": 1_000_000,
           "cycles": cycles_ratio(results["default"]["plastic"]["seconds"], args.size)}
    if not args.no_cycles:
        out["against_cycles"] = against_cycles(results["default"], args.size,
                                               max(args.repeat, 9))
    out["loadavg_after"] = [round(x, 2) for x in os.getloadavg()]
    (ROOT / "bench" / "results" / "reference_speed.json").write_text(
        json.dumps(out, indent=2) + "\n")
    print(json.dumps(out))
    return 0


def peak_bytes(shader, lights, inputs, dtype, scene) -> int:
    """The peak of the memory numpy and Python allocate during one ``evaluate`` (the
    inputs, allocated before, not counted), by tracemalloc."""
    tracemalloc.start()
    try:
        tracemalloc.reset_peak()
        base = tracemalloc.get_traced_memory()[0]
        evaluate(shader, lights, inputs, dtype, scene=scene, reporter=Reporter())
        return tracemalloc.get_traced_memory()[1] - base
    finally:
        tracemalloc.stop()


def against_cycles(table: dict, size: int, repeat: int) -> dict:
    """Each seed surface shader's reference CPU time (default rig, best of the runs)
    against the CPU time (every thread) of Cycles' render of it, exact mode, 1 spp, size x
    size on the sphere (bench/shading_cost.py's renders: one process, no file written,
    median of ``repeat``): CPU time, because other work on a shared machine inflates wall
    times far more. Cycles shades only the pixels that
    hit the sphere, so ``reference_over_cycles_same_points`` scales the reference's time
    to that many points, and ``..._shading_same_points`` compares with Cycles' time less
    its time for a constant emission() shader (the rays and the render's fixed cost), the
    shading alone."""
    sys.path.insert(0, str(ROOT / "bench"))
    import tempfile

    from shading_cost import render_items  # noqa: I001

    hits = int(flatten(shade_scene(get_scene("sphere"), size, size))[1].sum())
    from shading_cost import EMISSION

    items = [{"name": "emission", "osl": EMISSION, "spp": 1, "filter_width": 0.01}]
    for name in table:
        tr = translate_file(ROOT / "tests" / "seed" / f"{name}.sl")
        items.append({"name": name, "osl": tr.osl, "spp": 1, "filter_width": 0.01})
    with tempfile.TemporaryDirectory() as tmp:
        got = render_items(items, default_rig().to_toml(), size, repeat, Path(tmp))
    rays = statistics.median(got["cpu"]["emission"])
    rows = {}
    for name, row in table.items():
        cyc = statistics.median(got["cpu"][name])
        same = row["cpu_seconds"] / (size * size) * hits
        rows[name] = {"cycles_cpu_s": round(cyc, 4), "reference_cpu_s": row["cpu_seconds"],
                      "reference_over_cycles": round(row["cpu_seconds"] / cyc, 3),
                      "reference_over_cycles_same_points": round(same / cyc, 3),
                      "reference_over_cycles_shading_same_points":
                          round(same / (cyc - rays), 3) if cyc > rays else None}
    worst = [r["reference_over_cycles_shading_same_points"] for r in rows.values()]
    return {"hit_pixels": hits, "emission_cpu_s": round(rays, 4), "shaders": rows,
            "worst_same_points": max(r["reference_over_cycles_same_points"]
                                     for r in rows.values()),
            "worst_shading_same_points": max((w for w in worst if w is not None),
                                             default=None)}


def cycles_ratio(reference_seconds: float, size: int) -> dict:
    """Cycles' own time for the same shader: plastic, exact mode, 1 spp, size x size
    pixels on the sphere (render time only, the child process's start excluded). The
    sphere covers part of the frame, so Cycles shades fewer points than the evaluator."""
    from rsl_bridge.blender.client import render_subprocess

    tr = translate_file(ROOT / "tests" / "seed" / "plastic.sl")
    best = float("inf")
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(3):
            r = render_subprocess(tr.osl, "sphere", tr.rig, resolution=size, samples=1,
                                  out_dir=tmp, passes=False)
            best = min(best, r["seconds"])
    return {"plastic_render_seconds": round(best, 4), "pixels": size * size,
            "reference_seconds": reference_seconds,
            "reference_over_cycles": round(reference_seconds / best, 3)}


if __name__ == "__main__":
    sys.exit(main())
