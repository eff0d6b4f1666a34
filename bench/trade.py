"""The speed/accuracy trade where it matters: render time against error for every
(case, shader, mode, K or spp), against a converged reference, with the emission-only
baseline, and the fastest setting that reaches a given error in each case.

Cases (96x96, Cycles CPU, every sample within 0.005 px of the pixel centre (filter
0.01 px), so only the lighting's integration and model differ; the pixel filter is the
judge's business, bench/speed_accuracy.py). Render times are Cycles' own render seconds
in one persistent render worker, the fastest of REPEATS renders (the machine is shared):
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

    python bench/trade.py            # writes bench/results/trade.{json,md,png}
    python bench/trade.py --replot   # the table and plot again from trade.json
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
from rsl_bridge.blender.client import Worker, read_exr  # noqa: E402
from rsl_bridge.compare import metrics  # noqa: E402
from rsl_bridge.diagnostics import Reporter  # noqa: E402
from rsl_bridge.pipeline import light_shaders  # noqa: E402
from rsl_bridge.reference.images import evaluate_image, scene_info  # noqa: E402
from rsl_bridge.rig import Rig, default_rig  # noqa: E402
from rsl_bridge.scenes import area_rig, get_scene, shade_scene, wall_rig  # noqa: E402  # noqa: E402

SIZE = 96
REPEATS = 3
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


WORKER = Worker()


def render_osl(osl: str, scene: str, rig: Rig | None, spp: int, work: Path) -> tuple:
    """(Combined RGB, the fastest of REPEATS Cycles render times) in the worker."""
    work.mkdir(parents=True, exist_ok=True)
    exr, times = work / "render.exr", []
    for _ in range(REPEATS):
        reply = WORKER.request({"op": "render", "osl_text": osl, "scene": scene,
                                "rig": rig.to_toml() if rig is not None else None,
                                "resolution": SIZE, "samples": spp,
                                "png_tmp": str(work / "render.tmp.png"),
                                "png": str(work / "render.png"), "exr_tmp": str(exr),
                                "exr": str(exr)})
        if not reply.get("ok"):
            raise RuntimeError(f"render failed: {reply}")
        times.append(reply["seconds"])
    passes = read_exr(exr)
    combined = passes.get("Combined", passes.get("combined"))
    return np.asarray(combined, np.float64)[..., :3], min(times)


def render(path: Path, scene: str, mode: str, rig: Rig, spp: int, work: Path) -> tuple:
    tr = translate_file(path, Options(mode=mode), lights=rig)
    assert tr.ok and tr.osl is not None, [d.message for d in tr.diagnostics]
    return render_osl(tr.osl, scene, rig, spp, work)


def reference(path: Path, scene: str, rig: Rig) -> np.ndarray:
    """The reference evaluator's float64 picture at the pixel centres."""
    tr = translate_file(path, Options(mode="exact"), lights=rig)
    assert tr.shader is not None and tr.rig is not None
    rep = Reporter()
    sc = get_scene(scene)
    img = evaluate_image(tr.shader, light_shaders(tr.rig, rep), shade_scene(sc, SIZE, SIZE),
                         scene=scene_info(sc, SIZE, SIZE), reporter=rep)
    return np.asarray(img["Ci"], np.float64)


def run_case(case: str, scene: str, path: Path, rig_for, sampled: bool, work: Path
             ) -> list[dict]:
    t0 = time.perf_counter()
    ref = reference(path, scene, rig_for(CONVERGED_K))
    ref_s = time.perf_counter() - t0
    label = "direct-only reference" if case == "indirect" else "converged reference"
    base = dict(case=case, scene=scene, shader=path.stem, reference=label,
                reference_seconds=round(ref_s, 3))
    rows = []
    for k in STEPS if sampled else [1]:
        img, secs = render(path, scene, "exact", rig_for(k), 1, work / "e")
        m = metrics(img, ref)
        rows.append(dict(base, mode="exact", knob="K" if sampled else "-", value=k,
                         spp=1, render_seconds=secs, rmse=m["rmse"],
                         max_abs_error=m["max_abs_error"]))
    for spp in STEPS:
        img, secs = render(path, scene, "physical", rig_for(CONVERGED_K), spp, work / "p")
        m = metrics(img, ref)
        rows.append(dict(base, mode="physical", knob="spp", value=spp, spp=spp,
                         render_seconds=secs, rmse=m["rmse"],
                         max_abs_error=m["max_abs_error"]))
    return rows


def baselines(work: Path) -> dict[str, dict[int, float]]:
    return {scene: {spp: render_osl(EMISSION, scene, None, spp, work / "emission")[1]
                    for spp in STEPS} for scene in sorted({c[1] for c in CASES})}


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

    fig, ax = plt.subplots(figsize=(11, 6))
    pairs = list(dict.fromkeys((r["case"], r["shader"]) for r in rows))
    colours = {p: plt.get_cmap("tab10")(i % 10) for i, p in enumerate(pairs)}
    for key in dict.fromkeys((r["case"], r["shader"], r["mode"]) for r in rows):
        group = [r for r in rows if (r["case"], r["shader"], r["mode"]) == key]
        style = "s-" if key[2] == "exact" else "o--"
        label = f"{key[0]} / {key[1]} / {key[2]}"
        if key[0] == "indirect":
            label += " (vs direct-only reference)"
        xs = [r["render_seconds"] for r in group]
        ys = [max(r["rmse"], 1e-7) for r in group]
        line, = ax.plot(xs, ys, style, ms=4, label=label, color=colours[key[:2]])
        for r, x, y in zip(group, xs, ys, strict=True):
            if r["knob"] != "-":
                ax.annotate(str(r["value"]), (x, y), fontsize=6, xytext=(2, 2),
                            textcoords="offset points", color=line.get_color())
    if occlusion is not None:  # bench/occlusion.py: one line per function and mode
        o = occlusion["rows"]
        for key in dict.fromkeys((r["function"], r["mode"]) for r in o):
            got = [r for r in o if (r["function"], r["mode"]) == key]
            ax.plot([r["render_seconds"] for r in got], [max(r["rmse"], 1e-7) for r in got],
                    "^:" if key[1] == "exact" else "v:", ms=4, lw=0.8, color="0.3",
                    label=f"{key[0]}() / {key[1]} / rays or spp (occluder "
                          f"{occlusion['size']}px)")
    for t in {t for per in base.values() for t in per.values()}:
        ax.axvline(t, color="0.88", lw=0.7, zorder=0)
    for t in TARGETS:
        ax.axhline(t, color="0.6", lw=0.7, ls=":", zorder=0)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("Cycles render time, s (grey verticals: emission-only baseline)")
    ax.set_ylabel("RMSE against the converged reference")
    ax.set_title(f"Speed against accuracy where it matters ({SIZE}x{SIZE}, CPU; labels: K "
                 "or spp; squares exact, circles physical)", fontsize=10)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main() -> dict:
    OUT.mkdir(parents=True, exist_ok=True)
    rows: list[dict] = []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        try:
            base = baselines(work)
            for case in CASES:
                got = run_case(*case, work)
                rows.extend(got)
                print(json.dumps([(r["mode"], r["value"], round(r["rmse"], 5))
                                  for r in got]), flush=True)
        finally:
            WORKER.kill()
    occ_path = OUT / "occlusion.json"
    occlusion = json.loads(occ_path.read_text()) if occ_path.exists() else None
    result = {"benchmark": "trade", "size": SIZE, "repeats": REPEATS,
              "converged_K": CONVERGED_K,
              "emission_baseline_seconds": base, "targets": TARGETS, "rows": rows}
    (OUT / "trade.json").write_text(json.dumps(result, indent=2) + "\n")
    (OUT / "trade.md").write_text(tables(rows, base))
    plot(rows, base, occlusion, OUT / "trade.png")
    return {"benchmark": "trade", "rows": len(rows)}


def replot() -> None:
    """The table and the plot again from trade.json (``--replot``: no rendering)."""
    result = json.loads((OUT / "trade.json").read_text())
    base = {scene: {int(k): v for k, v in per.items()}
            for scene, per in result["emission_baseline_seconds"].items()}
    occ_path = OUT / "occlusion.json"
    occlusion = json.loads(occ_path.read_text()) if occ_path.exists() else None
    (OUT / "trade.md").write_text(tables(result["rows"], base))
    plot(result["rows"], base, occlusion, OUT / "trade.png")


if __name__ == "__main__":
    if "--replot" in sys.argv:
        replot()
    else:
        print(json.dumps(main()))
