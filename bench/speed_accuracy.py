"""The speed/accuracy trade: render time against error with respect to the reference
evaluator, per mode and sample count, for the seed shaders on the sphere scene.

- exact mode at 1 spp (it is deterministic: more samples only average the pixel
  footprint), physical mode at 1, 4, 16, 64, 256 spp;
- a constant emission() shader on the same scene and settings is the cost of the rays
  alone, so shading cost reads as a ratio against it;
- also translation time, OSL compile time and reference-evaluator time.

    python bench/speed_accuracy.py   # writes bench/results/speed_accuracy.{json,png,md}
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from rsl_bridge.api import compile_osl, translate_file  # noqa: E402
from rsl_bridge.blender.client import render_subprocess  # noqa: E402
from rsl_bridge.compare import compare  # noqa: E402

SHADERS = ["matte", "orennayar", "plastic", "band", "userlines"]
SPP = [1, 4, 16, 64, 256]
SCENE, SIZE = "sphere", 64
EMISSION = 'shader constant(output closure color Cout = 0) { Cout = color(0.5) * emission(); }\n'
OUT = ROOT / "bench" / "results"


def shader_path(name: str) -> Path:
    seed = ROOT / "tests" / "seed" / f"{name}.sl"
    return seed if seed.exists() else ROOT / "tests" / "shaders" / f"{name}.sl"


def baseline(work: Path) -> dict:
    times = {}
    for spp in SPP:
        r = render_subprocess(EMISSION, SCENE, None, resolution=SIZE, samples=spp,
                              out_dir=work / "emission", passes=False)
        times[spp] = r["seconds"]
    return times


def run_shader(name: str, work: Path) -> list[dict]:
    path = shader_path(name)
    rows = []
    t0 = time.perf_counter()
    exact_tr = translate_file(path)
    translate_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    assert compile_osl(exact_tr).ok
    compile_s = time.perf_counter() - t0  # includes starting a bpy process
    exact = compare(path, SCENE, "exact", 1, SIZE, out_dir=work / name)
    rows.append(dict(exact.report, translate_s=translate_s, compile_s=compile_s))
    for spp in SPP:
        # each render against the reference filtered as it is (compare's own report):
        # measuring the filtered renders above 1 spp against the exact run's pixel-centre
        # reference was the "plateau" recorded before (the silhouette's filter difference,
        # about 0.026 at any spp)
        phys = compare(path, SCENE, "physical", spp, SIZE, out_dir=work / name)
        rows.append(dict(phys.report))
    for r in rows:
        r["shader"] = name
    return rows


def plot(rows: list[dict], base: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 5))
    for name in SHADERS:
        phys = [r for r in rows if r["shader"] == name and r["mode"] == "physical"]
        ex = [r for r in rows if r["shader"] == name and r["mode"] == "exact"]
        line, = ax.plot([r["render_seconds"] for r in phys], [max(r["rmse"], 1e-7) for r in phys],
                        "o-", label=f"{name} physical")
        for r in phys:
            ax.annotate(f"{r['spp']}", (r["render_seconds"], max(r["rmse"], 1e-7)),
                        fontsize=7, xytext=(3, 3), textcoords="offset points")
        ax.plot([r["render_seconds"] for r in ex], [max(r["rmse"], 1e-7) for r in ex], "s",
                color=line.get_color(), label=f"{name} exact (1 spp)")
    add_raytrace(ax)
    for t in base.values():
        ax.axvline(t, color="0.85", lw=0.8, zorder=0)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("Cycles render time, s (grey lines: emission-only baseline at 1..256 spp)")
    ax.set_ylabel("RMSE against the reference evaluator")
    ax.set_title(f"Speed against accuracy ({SCENE}, {SIZE}x{SIZE}, CPU)")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def add_raytrace(ax) -> None:
    """bench/occlusion.py's rows (same row format; occluder scene, 96 px, error against
    the reference at 1024 rays), when it has been run: one line per function and mode."""
    path = OUT / "occlusion.json"
    if not path.exists():
        return
    rows = json.loads(path.read_text())["rows"]
    for key in dict.fromkeys((r["function"], r["mode"]) for r in rows):
        got = [r for r in rows if (r["function"], r["mode"]) == key]
        ax.plot([r["render_seconds"] for r in got], [max(r["rmse"], 1e-7) for r in got],
                "^:" if key[1] == "exact" else "v:", ms=4, lw=0.8,
                label=f"{key[0]}() {key[1]} (occluder 96px)")


def replot() -> None:
    """Redraw the plot from the recorded JSON files (no rendering)."""
    got = json.loads((OUT / "speed_accuracy.json").read_text())
    base = {int(k): v for k, v in got["emission_baseline_seconds"].items()}
    plot(got["rows"], base, OUT / "speed_accuracy.png")


def table(rows: list[dict], base: dict) -> str:
    lines = ["| shader | mode | spp | render s | x emission | rmse | max error | reference s |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        ratio = r["render_seconds"] / base[r["spp"]] if base.get(r["spp"]) else float("nan")
        lines.append(f"| {r['shader']} | {r['mode']} | {r['spp']} | {r['render_seconds']:.3f} "
                     f"| {ratio:.2f} | {r['rmse']:.2g} | {r['max_abs_error']:.2g} | "
                     f"{r['reference_seconds']:.3f} |")
    return "\n".join(lines) + "\n"


def main() -> dict:
    OUT.mkdir(parents=True, exist_ok=True)
    rows: list[dict] = []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        base = baseline(work)
        for name in SHADERS:
            got = run_shader(name, work)
            rows.extend(got)
            print(json.dumps({"shader": name, "exact_rmse": got[0]["rmse"],
                              "physical_rmse": [round(r["rmse"], 5) for r in got[1:]]}),
                  flush=True)
    keep = ("shader", "mode", "spp", "render_seconds", "render_wall_seconds", "rmse",
            "max_abs_error", "psnr", "reference_seconds", "translate_s", "compile_s",
            "fraction_over_tolerance", "passes")
    slim = [{k: r.get(k) for k in keep if k in r} for r in rows]
    result = {"benchmark": "speed_accuracy", "scene": SCENE, "size": SIZE,
              "emission_baseline_seconds": base, "rows": slim}
    (OUT / "speed_accuracy.json").write_text(json.dumps(result, indent=2) + "\n")
    (OUT / "speed_accuracy.md").write_text(table(rows, base))
    plot(rows, base, OUT / "speed_accuracy.png")
    converge = {}
    for name in SHADERS:
        phys = [r["rmse"] for r in rows if r["shader"] == name and r["mode"] == "physical"]
        converge[name] = round(phys[0] / max(phys[-1], 1e-12), 1)
    return {"benchmark": "speed_accuracy", "rmse_1spp_over_256spp": converge}


if __name__ == "__main__":
    if sys.argv[1:] == ["--replot"]:  # python bench/speed_accuracy.py --replot
        replot()
    else:
        print(json.dumps(main()))
