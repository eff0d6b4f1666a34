"""Speed of the numpy reference evaluator: shading points per second, and against Cycles.

For each seed surface shader (tests/seed/*.sl), evaluate it on a 512 x 512 grid of
shading points (the sphere scene's hit points tiled to 512 * 512 = 262,144 lanes, so
every lane is a real surface point) under two lights, float64 (``--float32``), and
report the best of ``--repeat`` runs (of at least 9 on Cycles' points, as many as
Cycles' renders there). Two rigs of two lights each: ``default`` (the
default rig: pointlight "key" + ambientlight "fill") and ``direct`` (two lights that
both run in every illuminance loop: the pointlight "key" + a spotlight). The shading
points are computed once, outside the timing; the timing covers ``machine.evaluate``
(parameter setup, the shader, the lights, the outputs). The timings run in child
processes (:data:`TIMER`), ``--rounds`` of them per checkout; with ``--before DIR``
another checkout (e.g. main) is timed the same way on the same saved points, the
checkouts taking turns, and each row has its times next to this one's.

Each row also has the peak memory one evaluation allocates (tracemalloc, MiB per million
points). ``against_cycles`` times the reference on the very points Cycles shades (the
sphere's hit pixels at 512^2, default rig) against Cycles' render of the shader (exact
mode, 1 spp, the same size, bench/shading_cost.py's in-process renders): against the
whole render, against the render less an emission() shader's (the shading, with the
shader's per-render JIT in it), and against that less the per-render cost (the same
renders at 64^2; the shading per point alone).

Prints one JSON line: {"bench": "reference_speed", "points": ..., "machine": ...,
"results": {rig: {shader: {"seconds": s, "points_per_s": p, ...}}}, "against_cycles":
{...}, "target_plastic": 1e6}.
Run:  .venv/bin/python bench/reference_speed.py [--size 512] [--repeat 3] [--rounds 2]
      [--before DIR] [--float32] [--only STEM] [--no-cycles]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from rsl_bridge.api import translate_file  # noqa: E402
from rsl_bridge.reference.images import flatten  # noqa: E402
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


# Times the reference of the checkout on PYTHONPATH (this one, or --before's) in a child
# process: every job shader under every rig on every lane set, CPU and wall time of
# ``evaluate`` (best of ``repeat``), then the peak memory of one more evaluation
# (tracemalloc). Uses only what both checkouts have.
TIMER = r"""
import json, sys, time, tracemalloc
from pathlib import Path
import numpy as np
from rsl_bridge.api import translate_file
from rsl_bridge.diagnostics import Reporter
from rsl_bridge.pipeline import light_shaders
from rsl_bridge.reference.images import scene_info
from rsl_bridge.reference.machine import evaluate
from rsl_bridge.rig import Rig
from rsl_bridge.scenes import get_scene
job = json.loads(open(sys.argv[1]).read())
dtype = np.dtype(job["dtype"]).type
sets = {}
for name, spec in job["sets"].items():
    data = dict(np.load(spec["path"]))
    data = {k: (float(v) if v.ndim == 0 else v) for k, v in data.items()}
    sets[name] = (data, scene_info(get_scene("sphere"), spec["size"], spec["size"]))
out = {}
for rig_name, toml in job["rigs"].items():
    rig = Rig.from_toml(Path(toml))
    for path in job["shaders"]:
        tr = translate_file(Path(path), lights=rig)
        if tr.shader is None or tr.shader.kind != "surface":
            continue
        lights = light_shaders(rig, Reporter())
        for set_name in job["rig_sets"][rig_name]:
            inputs, scene = sets[set_name]
            best = best_cpu = float("inf")
            for _ in range(job["repeat"] if set_name == "tiled" else job["repeat_hits"]):
                t0, c0 = time.perf_counter(), time.process_time()
                evaluate(tr.shader, lights, inputs, dtype, scene=scene, reporter=Reporter())
                best = min(best, time.perf_counter() - t0)
                best_cpu = min(best_cpu, time.process_time() - c0)
            tracemalloc.start()
            base = tracemalloc.get_traced_memory()[0]
            evaluate(tr.shader, lights, inputs, dtype, scene=scene, reporter=Reporter())
            peak = tracemalloc.get_traced_memory()[1] - base
            tracemalloc.stop()
            out[f"{rig_name}/{set_name}/{Path(path).stem}"] = [best, best_cpu, peak]
print("RESULT " + json.dumps(out))
"""


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--rounds", type=int, default=2,
                    help="timing children per checkout, taking turns (best of all)")
    ap.add_argument("--float32", action="store_true")
    ap.add_argument("--only", action="append", default=[], help="shader file stem")
    ap.add_argument("--before", type=Path, default=None,
                    help="another checkout (e.g. main) timed the same way, taking turns")
    ap.add_argument("--no-cycles", action="store_true",
                    help="skip the per-shader Cycles renders (against_cycles)")
    args = ap.parse_args(argv)
    load_before = os.getloadavg()
    dtype = np.float32 if args.float32 else np.float64
    shaders = [p for p in sorted((ROOT / "tests" / "seed").glob("*.sl"))
               if not args.only or p.stem in args.only]
    with tempfile.TemporaryDirectory() as tmp:
        job = write_job(Path(tmp), shaders, args, dtype)
        codes = {"after": ROOT} | ({"before": args.before.resolve()} if args.before else {})
        times: dict[str, dict[str, list[float]]] = {name: {} for name in codes}
        for _ in range(args.rounds):
            for name, code in codes.items():
                for key, row in run_timer(code, job).items():
                    old = times[name].get(key, [float("inf")] * 3)
                    times[name][key] = [min(old[0], row[0]), min(old[1], row[1]), row[2]]
    n = args.size * args.size
    results = tables(times, n)
    out = {"bench": "reference_speed", "points": n, "lights": 2,
           "loadavg_before": [round(x, 2) for x in load_before],
           "dtype": np.dtype(dtype).name, "cpus": os.cpu_count(),
           "machine": platform.processor() or platform.machine(),
           "numpy": np.__version__, "before": str(args.before) if args.before else None,
           "rounds": args.rounds, "repeat": args.repeat, "results": results,
           "target_plastic": 1_000_000}
    if "plastic" in results["default"]:
        out["cycles"] = cycles_ratio(results["default"]["plastic"]["seconds"], args.size)
    if not args.no_cycles:
        out["against_cycles"] = against_cycles(times, args.size, max(args.repeat, 9))
    out["loadavg_after"] = [round(x, 2) for x in os.getloadavg()]
    (ROOT / "bench" / "results" / "reference_speed.json").write_text(
        json.dumps(out, indent=2) + "\n")
    print(json.dumps(out))
    return 0


def write_job(tmp: Path, shaders: list[Path], args: argparse.Namespace, dtype: type
              ) -> Path:
    """The timing children's job: the tiled lanes (both rigs) and the points Cycles
    shades at ``size``^2 (the sphere's hit pixels; default rig), saved once for both
    checkouts."""
    np.savez(tmp / "tiled.npz", **lanes(args.size))
    hits, _mask = flatten(shade_scene(get_scene("sphere"), args.size, args.size))
    hits.pop("triangle", None)
    np.savez(tmp / "hits.npz", **hits)
    # on Cycles' points as many runs as Cycles renders (against_cycles): the first
    # evaluation on a scene inverts its space matrices (LAPACK), after which numpy's
    # OpenBLAS worker thread spins on the other core for ~0.2 s, and process_time counts
    # it: disk, the first seed shader to read a named space, measured 2x its steady
    # CPU time over 3 runs (its wall time 1.3x)
    job = {"dtype": np.dtype(dtype).name, "repeat": args.repeat,
           "repeat_hits": max(args.repeat, 9),
           "shaders": [str(p) for p in shaders],
           "rigs": {name: str(save_rig(tmp / f"{name}.toml", rig))
                    for name, rig in rigs().items()},
           "sets": {"tiled": {"path": str(tmp / "tiled.npz"), "size": 256},
                    "hits": {"path": str(tmp / "hits.npz"), "size": args.size}},
           "rig_sets": {"default": ["tiled", "hits"], "direct": ["tiled"]}}
    (tmp / "job.json").write_text(json.dumps(job), encoding="utf-8")
    return tmp / "job.json"


def save_rig(path: Path, rig: Rig) -> Path:
    path.write_text(rig.to_toml(), encoding="utf-8")
    return path


def run_timer(code: Path, job: Path) -> dict[str, list[float]]:
    """:data:`TIMER` with the checkout ``code`` first on the path."""
    env = dict(os.environ, PYTHONPATH=str(code))
    proc = subprocess.run([sys.executable, "-c", TIMER, str(job)], env=env, cwd=str(code),
                          text=True, capture_output=True, timeout=3600)
    for line in proc.stdout.splitlines():
        if line.startswith("RESULT "):
            return json.loads(line[7:])
    raise RuntimeError(f"timing {code} failed (exit {proc.returncode}): {proc.stderr[-3000:]}")


def tables(times: dict[str, dict[str, list[float]]], n: int) -> dict:
    """{rig: {shader: row}} of the tiled lanes: this checkout's times and peak memory,
    and the other checkout's next to them (``before_...``, ``speedup`` of the CPU time)."""
    results: dict[str, dict[str, dict]] = {}
    for key, (wall, cpu, peak) in sorted(times["after"].items()):
        rig, lane_set, stem = key.split("/")
        if lane_set != "tiled":
            continue
        row = {"seconds": round(wall, 4), "points_per_s": round(n / wall),
               "cpu_seconds": round(cpu, 4),
               "peak_mib_per_million_points": round(peak / n * 1e6 / 2**20, 1)}
        before = times.get("before", {}).get(key)
        if before is not None:
            row |= {"before_seconds": round(before[0], 4),
                    "before_cpu_seconds": round(before[1], 4),
                    "before_peak_mib_per_million_points": round(before[2] / n * 1e6
                                                                / 2**20, 1),
                    "speedup_cpu": round(before[1] / cpu, 3)}
        results.setdefault(rig, {})[stem] = row
    return results


def against_cycles(times: dict, size: int, repeat: int) -> dict:
    """Each seed surface shader's reference CPU time on the very points Cycles shades
    (the sphere's hit pixels at ``size``^2, default rig, best of the runs) against the CPU
    time (every thread) of Cycles' render of it, exact mode, 1 spp, ``size``^2
    (bench/shading_cost.py's renders: one process, no file written, median of
    ``repeat``): CPU time, because other work on a shared machine inflates wall times far
    more. ``..._shading`` compares with Cycles' time less its time for a constant
    emission() shader (the rays and the render's fixed cost): the shading, with the
    shader's per-render cost (OSL's optimisation and JIT of the shader group) in it.
    ``..._per_point_shading`` also takes that cost away: the same renders at 64^2 (where
    the shading of the ~60^2 * 0.23 hit points is negligible) give it as their CPU time
    over the emission shader's (``cycles_fixed_s``)."""
    sys.path.insert(0, str(ROOT / "bench"))
    from shading_cost import EMISSION, SMALL, render_items  # noqa: I001

    hits = int(flatten(shade_scene(get_scene("sphere"), size, size))[1].sum())
    names = sorted({k.split("/")[2] for k in times["after"] if "/hits/" in k})
    items = []
    for name in ["emission"] + names:
        osl = EMISSION if name == "emission" else translate_file(
            ROOT / "tests" / "seed" / f"{name}.sl").osl
        for suffix, px in (("", size), ("@small", SMALL)):
            items.append({"name": name + suffix, "osl": osl, "spp": 1,
                          "filter_width": 0.01, "size": px})
    with tempfile.TemporaryDirectory() as tmp:
        got = render_items(items, default_rig().to_toml(), size, repeat, Path(tmp))
    med = {k: statistics.median(v) for k, v in got["cpu"].items()}
    rays, rays_small = med["emission"], med["emission@small"]
    rows = {name: cycles_row(name, med, rays, rays_small, times) for name in names}
    return {"hit_pixels": hits, "emission_cpu_s": round(rays, 4),
            "emission_small_cpu_s": round(rays_small, 4), "shaders": rows,
            **{f"worst_{k}": _worst(rows, f"reference_over_cycles_{k}")
               for k in ("render", "shading", "per_point_shading")}}


def cycles_row(name: str, med: dict, rays: float, rays_small: float, times: dict) -> dict:
    cyc = med[name]
    shading = cyc - rays
    fixed = med[name + "@small"] - rays_small
    ref = times["after"][f"default/hits/{name}"][1]
    row = {"cycles_cpu_s": round(cyc, 4), "cycles_shading_s": round(shading, 4),
           "cycles_fixed_s": round(fixed, 4),
           "cycles_per_point_shading_s": round(shading - fixed, 4),
           "reference_cpu_s": round(ref, 4),
           "reference_over_cycles_render": round(ref / cyc, 3),
           "reference_over_cycles_shading": _ratio(ref, shading),
           "reference_over_cycles_per_point_shading": _ratio(ref, shading - fixed)}
    before = times.get("before", {}).get(f"default/hits/{name}")
    if before is not None:
        row |= {"before_reference_cpu_s": round(before[1], 4),
                "before_over_cycles_shading": _ratio(before[1], shading)}
    return row


def _ratio(a: float, b: float) -> float | None:
    """a / b, or None where b is not positive (Cycles' difference lost in the noise)."""
    return round(a / b, 3) if b > 0 else None


def _worst(rows: dict, key: str) -> float | None:
    values = [r[key] for r in rows.values() if r[key] is not None]
    return max(values) if values else None


def cycles_ratio(reference_seconds: float, size: int) -> dict:
    """Cycles' own time for the same shader: plastic, exact mode, 1 spp, size x size
    pixels on the sphere (render time only, the child process's start excluded). The
    sphere covers part of the frame, so Cycles shades fewer points than the evaluator."""
    from rsl_bridge.blender.client import render_subprocess

    tr = translate_file(ROOT / "tests" / "seed" / "plastic.sl")
    best = float("inf")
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
