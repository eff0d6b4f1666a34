"""The speed/accuracy trade where it matters: render time against error for every
(case, shader, mode, K or spp), against a converged reference, with the emission-only
baseline, and the fastest setting that reaches a given error in each case.

Cases (64x64, Cycles CPU, every sample at the pixel centre, filter 0.01 px, so only the
lighting's integration and model differ; the pixel filter is the judge's business,
bench/speed_accuracy.py):
- ``point``: the default rig (a point light and an ambient fill) on the sphere: exact mode
  is exact; physical mode shows its closures' model error (osl/fits.py) at every spp;
- ``area``: an ``arealight`` (scenes.area_rig) on the plane: exact mode at K points,
  physical mode at N spp, both against the reference at K = 1024 (converged);
- ``soft shadow``: the same light past the occluder square (traced shadows);
- ``indirect``: a spot lighting only the wall of the ``wall`` scene; the floor is lit by
  light bounced off the wall, which only physical mode models: its row is its
  difference from the reference's DIRECT-ONLY answer, labelled so, not an error of
  either mode;
- the emission-only shader on each scene at each spp: the cost of the rays alone;
- bench/results/occlusion.json (bench/occlusion.py), when present, is drawn too.

    python bench/trade.py   # writes bench/results/trade.{json,md,png}
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from rsl_bridge.api import Options, translate_file  # noqa: E402
from rsl_bridge.blender.client import render_subprocess  # noqa: E402
from rsl_bridge.compare import compare, metrics  # noqa: E402
from rsl_bridge.rig import Rig, default_rig  # noqa: E402
from rsl_bridge.scenes import area_rig, wall_rig  # noqa: E402

SIZE = 64
STEPS = [1, 4, 16, 64, 256]  # K (exact, area lights) and spp (physical)
CONVERGED_K = 1024
TARGETS = [0.01, 0.002]  # "the fastest setting that reaches this RMSE"
EMISSION = 'shader constant(output closure color Cout = 0) { Cout = color(0.5) * emission(); }\n'
OUT = ROOT / "bench" / "results"
SEED, SHADERS = ROOT / "tests" / "seed", ROOT / "tests" / "shaders"
# (case, scene, shader file, rig for K points, sampled?)
CASES = [
    ("point", "sphere", SHADERS / "matte.sl", lambda k: default_rig(), False),
    ("point", "sphere", SEED / "plastic.sl", lambda k: default_rig(), False),
    ("point", "sphere", SEED / "orennayar.sl", lambda k: default_rig(), False),
    ("area", "plane", SHADERS / "matte.sl", lambda k: area_rig(k), True),
    ("area", "plane", SEED / "plastic.sl", lambda k: area_rig(k), True),
    ("soft shadow", "occluder", SHADERS / "matte.sl", lambda k: area_rig(k, True), True),
    ("indirect", "wall", SHADERS / "matte.sl", lambda k: wall_rig(), False),
]


def render(path: Path, scene: str, mode: str, rig: Rig, spp: int, work: Path) -> tuple:
    tr = translate_file(path, Options(mode=mode), lights=rig)
    assert tr.ok and tr.osl is not None, [d.message for d in tr.diagnostics]
    got = render_subprocess(tr.osl, scene, rig, resolution=SIZE, samples=spp, out_dir=work,
                            passes=False, filter_width=0.01)
    return np.asarray(got["combined"], np.float64)[..., :3], got["seconds"]


def run_case(case: str, scene: str, path: Path, rig_for, sampled: bool, work: Path
             ) -> list[dict]:
    t0 = time.perf_counter()
    ref = compare(path, scene, "exact", 1, SIZE, lights=rig_for(CONVERGED_K),
                  out_dir=work / "converged", filter_width=0.01)
    ref_s = time.perf_counter() - t0
    label = "direct-only reference" if case == "indirect" else "converged reference"
    base = dict(case=case, scene=scene, shader=path.stem, reference=label,
                reference_seconds=round(ref_s, 3))
    rows = []
    for k in STEPS if sampled else [1]:
        img, secs = render(path, scene, "exact", rig_for(k), 1, work / "e")
        m = metrics(img, ref.reference)
        rows.append(dict(base, mode="exact", knob="K" if sampled else "-", value=k,
                         spp=1, render_seconds=secs, rmse=m["rmse"],
                         max_abs_error=m["max_abs_error"]))
    for spp in STEPS:
        img, secs = render(path, scene, "physical", rig_for(CONVERGED_K), spp, work / "p")
        m = metrics(img, ref.reference)
        rows.append(dict(base, mode="physical", knob="spp", value=spp, spp=spp,
                         render_seconds=secs, rmse=m["rmse"],
                         max_abs_error=m["max_abs_error"]))
    return rows


def baselines(work: Path) -> dict[str, dict[int, float]]:
    out: dict[str, dict[int, float]] = {}
    for scene in sorted({c[1] for c in CASES}):
        out[scene] = {}
        for spp in STEPS:
            got = render_subprocess(EMISSION, scene, None, resolution=SIZE, samples=spp,
                                    out_dir=work / "emission", passes=False,
                                    filter_width=0.01)
            out[scene][spp] = got["seconds"]
    return out


def fastest(rows: list[dict], target: float) -> dict | None:
    ok = [r for r in rows if r["rmse"] <= target]
    return min(ok, key=lambda r: r["render_seconds"]) if ok else None


def setting(r: dict | None) -> str:
    if r is None:
        return "none reaches it"
    knob = "" if r["knob"] == "-" else f" {r['knob']}={r['value']}"
    return f"{r['mode']}{knob} ({r['render_seconds']:.3f} s)"


def tables(rows: list[dict], base: dict) -> str:
    lines = ["| case | shader | mode | K or spp | render s | x emission | RMSE | max | "
             "against |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        ratio = r["render_seconds"] / base[r["scene"]][r["spp"]]
        knob = "-" if r["knob"] == "-" else f"{r['knob']} {r['value']}"
        lines.append(f"| {r['case']} | {r['shader']} | {r['mode']} | {knob} | "
                     f"{r['render_seconds']:.3f} | {ratio:.2f} | {r['rmse']:.2g} | "
                     f"{r['max_abs_error']:.2g} | {r['reference']} |")
    lines += ["", "| case | shader | " + " | ".join(f"fastest to RMSE <= {t:g}"
                                                      for t in TARGETS) + " |",
              "|---|---|" + "---|" * len(TARGETS)]
    for key in dict.fromkeys((r["case"], r["shader"]) for r in rows):
        group = [r for r in rows if (r["case"], r["shader"]) == key]
        if group[0]["case"] == "indirect":
            cells = ["n/a: the reference is direct-only"] * len(TARGETS)
        else:
            cells = [setting(fastest(group, t)) for t in TARGETS]
        lines.append(f"| {key[0]} | {key[1]} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def plot(rows: list[dict], base: dict, occlusion: dict | None, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 6))
    for key in dict.fromkeys((r["case"], r["shader"], r["mode"]) for r in rows):
        group = [r for r in rows if (r["case"], r["shader"], r["mode"]) == key]
        style = "s-" if key[2] == "exact" else "o--"
        label = f"{key[0]} / {key[1]} / {key[2]}"
        if key[0] == "indirect":
            label += " (vs direct-only reference)"
        xs = [r["render_seconds"] for r in group]
        ys = [max(r["rmse"], 1e-7) for r in group]
        line, = ax.plot(xs, ys, style, ms=4, label=label)
        for r, x, y in zip(group, xs, ys, strict=True):
            if r["knob"] != "-":
                ax.annotate(str(r["value"]), (x, y), fontsize=6, xytext=(2, 2),
                            textcoords="offset points", color=line.get_color())
    if occlusion is not None:
        o = occlusion["rows"]
        ax.plot([r["render_s"] for r in o], [r["rmse_vs_converged"] for r in o], "^-",
                color="k", ms=4, label=f"occlusion() / exact / rays ({occlusion['size']}px)")
    for t in {t for per in base.values() for t in per.values()}:
        ax.axvline(t, color="0.88", lw=0.7, zorder=0)
    for t in TARGETS:
        ax.axhline(t, color="0.6", lw=0.7, ls=":", zorder=0)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("Cycles render time, s (grey verticals: emission-only baseline)")
    ax.set_ylabel("RMSE against the converged reference")
    ax.set_title(f"Speed against accuracy where it matters ({SIZE}x{SIZE}, CPU; labels: K "
                 "or spp)")
    ax.legend(fontsize=6, ncol=2, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main() -> dict:
    OUT.mkdir(parents=True, exist_ok=True)
    rows: list[dict] = []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        base = baselines(work)
        for case in CASES:
            got = run_case(*case, work)
            rows.extend(got)
            print(json.dumps([(r["mode"], r["value"], round(r["rmse"], 5)) for r in got]),
                  flush=True)
    occ_path = OUT / "occlusion.json"
    occlusion = json.loads(occ_path.read_text()) if occ_path.exists() else None
    result = {"benchmark": "trade", "size": SIZE, "converged_K": CONVERGED_K,
              "emission_baseline_seconds": base, "targets": TARGETS, "rows": rows}
    (OUT / "trade.json").write_text(json.dumps(result, indent=2) + "\n")
    (OUT / "trade.md").write_text(tables(rows, base))
    plot(rows, base, occlusion, OUT / "trade.png")
    return {"benchmark": "trade", "rows": len(rows)}


if __name__ == "__main__":
    print(json.dumps(main()))
