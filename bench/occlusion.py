"""occlusion(), indirectdiffuse() and gather in exact mode, and Cycles' path-traced
equivalents in physical mode: render time and error against the sample count.

Scene: ``occluder`` (a plane with a square floating above it), 96 px. The error that
matters is against the converged answer: the reference evaluator at 1024 rays (32 x 32)
per shading point, over the shaded pixels.

- exact mode, 1 spp: the shaders tests/shaders/occlusion.sl (1 - occlusion()),
  indirect.sl (indirectdiffuse()) and gather_hits.sl (R = the fraction of gather's rays
  that hit) with ``samples`` = 1, 4, 16, 64, 256; each traces a fixed k x k grid (k =
  ceil(sqrt(samples))), so Cycles matches the reference at the same count ray for ray
  ("vs reference, same rays") and the error is the grid's bias against 1024 rays.
- physical mode, 1..256 spp: the equivalents Cycles computes by path tracing.
  ``1 - occlusion()``: tests/shaders/matte_white.sl (a white diffuse closure) under a
  white world, no lights, direct light only (max_bounces 0): its expected value is the
  cosine-weighted open fraction, 1 - occlusion(). ``indirectdiffuse()``: a raw OSL
  material that is diffuse for camera rays and emits 1 for every other ray, under a black
  world: its expected value is the cosine-weighted fraction of rays that hit geometry,
  which is indirectdiffuse() of the white scene (the translator does not emit this:
  physical mode keeps indirectdiffuse()'s traced estimate, W4006). gather has no light
  transport counterpart (it measures hits): exact mode only.
- "x emission": render time over a constant emission() shader's at the same spp.

Rows use bench/speed_accuracy.py's row format (shader, mode, spp, render_seconds, rmse,
max_abs_error, psnr), plus ``rays`` (per shading point; exact mode) and ``function``.

    python bench/occlusion.py   # writes bench/results/occlusion.{json,md,png}
"""

from __future__ import annotations

import json
import math
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from rsl_bridge.api import Options, translate_file  # noqa: E402
from rsl_bridge.blender.client import render_subprocess, save_scene_blend  # noqa: E402
from rsl_bridge.compare import compare, metrics  # noqa: E402
from rsl_bridge.reference.images import evaluate_image, scene_info  # noqa: E402
from rsl_bridge.rig import Light, Rig  # noqa: E402
from rsl_bridge.scenes import get_scene, shade_scene  # noqa: E402

SHADERS = ROOT / "tests" / "shaders"
#: function -> its exact-mode shader (and the channel compared)
EXACT = {"occlusion": "occlusion", "indirectdiffuse": "indirect", "gather": "gather_hits"}
SAMPLES = [1, 4, 16, 64, 256]
SPP = [1, 4, 16, 64, 256]
TRUTH = 1024
SCENE, SIZE = "occluder", 96
EMISSION = 'shader constant(output closure color Cout = 0) { Cout = color(0.5) * emission(); }\n'
SECONDARY_EMITS = ("shader indirect_equivalent(output closure color Cout = 0)\n"
                   "{\n    if (raytype(\"camera\")) Cout = diffuse(N);\n"
                   "    else Cout = emission();\n}\n")
OUT = ROOT / "bench" / "results"


def converged(name: str) -> np.ndarray:
    """The reference at TRUTH rays per shading point (channel R)."""
    params = {"samples": float(TRUTH)}
    tr = translate_file(SHADERS / f"{name}.sl", Options(params=params))
    sc = get_scene(SCENE)
    img = evaluate_image(tr.shader, [], shade_scene(sc, SIZE, SIZE),
                         scene=scene_info(sc, SIZE, SIZE), params=params)
    return np.asarray(img["Ci"], np.float64)[..., 0]


def _row(function: str, shader: str, mode: str, spp: int, seconds: float,
         image: np.ndarray, truth: np.ndarray, hit: np.ndarray, **extra) -> dict:
    m = metrics(np.asarray(image, np.float64)[..., 0], truth, hit)
    return {"function": function, "shader": shader, "mode": mode, "spp": spp,
            "render_seconds": seconds, "rmse": m["rmse"],
            "max_abs_error": m["max_abs_error"], "psnr": m["psnr"], **extra}


def exact_rows(function: str, truth: np.ndarray, hit: np.ndarray, work: Path) -> list[dict]:
    name, rows = EXACT[function], []
    for n in SAMPLES:
        cmp = compare(SHADERS / f"{name}.sl", SCENE, "exact", 1, SIZE,
                      out_dir=work / f"{name}{n}", options=Options(params={"samples": float(n)}))
        rows.append(_row(function, name, "exact", 1, cmp.report["render_seconds"],
                         cmp.cycles, truth, hit, rays=math.ceil(math.sqrt(n)) ** 2,
                         samples=n, vs_reference_same_rays=cmp.report["max_abs_error"]))
    return rows


def physical_rows(function: str, truth: np.ndarray, hit: np.ndarray, work: Path) -> list[dict]:
    if function == "occlusion":
        sky = Rig([Light(name="sky", shader="ambientlight",
                         params={"intensity": 1.0, "lightcolor": (1.0, 1.0, 1.0)})])
        blend = save_scene_blend(SCENE, work / "white_world.blend", sky, max_bounces=0)
        osl, shader = translate_file(SHADERS / "matte_white.sl",
                                     Options(mode="physical")).osl, "matte_white"
    else:
        blend = save_scene_blend(SCENE, work / "black_world.blend", Rig([]))
        osl, shader = SECONDARY_EMITS, "indirect_equivalent (raw OSL)"
    rows = []
    for spp in SPP:
        got = render_subprocess(osl, str(blend), None, resolution=SIZE, samples=spp,
                                out_dir=work / f"{function}_phys{spp}", passes=False)
        rows.append(_row(function, shader, "physical", spp, got["seconds"],
                         got["combined"][..., :3], truth, hit))
    return rows


def main() -> dict:
    rows: list[dict] = []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        base = {spp: render_subprocess(EMISSION, SCENE, None, resolution=SIZE, samples=spp,
                                       out_dir=work / "emission", passes=False)["seconds"]
                for spp in SPP}
        hit = shade_scene(get_scene(SCENE), SIZE, SIZE)["hit"]
        for function in EXACT:
            truth = converged(EXACT[function])
            rows += exact_rows(function, truth, hit, work)
            if function != "gather":
                rows += physical_rows(function, truth, hit, work)
    for r in rows:
        r["x_emission"] = r["render_seconds"] / base[r["spp"]] if base[r["spp"]] else None
    OUT.mkdir(parents=True, exist_ok=True)
    result = {"benchmark": "occlusion", "scene": SCENE, "size": SIZE, "truth_rays": TRUTH,
              "emission_baseline_seconds": base, "rows": rows}
    (OUT / "occlusion.json").write_text(json.dumps(result, indent=2) + "\n")
    (OUT / "occlusion.md").write_text(table(rows))
    plot(rows, OUT / "occlusion.png")
    return {f"{r['function']} {r['mode']} {r.get('rays', r['spp'])}": round(r["rmse"], 4)
            for r in rows}


def table(rows: list[dict]) -> str:
    lines = ["| function | mode | rays (exact) / spp (physical) | render s | x emission "
             "| RMSE vs 1024 rays | max vs 1024 rays | Cycles vs reference, same rays |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        n = r["rays"] if r["mode"] == "exact" else r["spp"]
        same = f"{r['vs_reference_same_rays']:.2g}" if "vs_reference_same_rays" in r else "-"
        lines.append(f"| {r['function']} | {r['mode']} | {n} | {r['render_seconds']:.3f} | "
                     f"{r['x_emission']:.2f} | {r['rmse']:.3g} | {r['max_abs_error']:.3g} | "
                     f"{same} |")
    return "\n".join(lines) + "\n"


def plot(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    for function in EXACT:
        for mode, style in (("exact", "o-"), ("physical", "s--")):
            got = [r for r in rows if r["function"] == function and r["mode"] == mode]
            if got:
                ax.loglog([r["rays"] if mode == "exact" else r["spp"] for r in got],
                          [max(r["rmse"], 1e-6) for r in got], style,
                          label=f"{function}, {mode}")
    ax.set_xlabel("rays per shading point (exact) / samples per pixel (physical)")
    ax.set_ylabel(f"RMSE vs the reference at {TRUTH} rays")
    ax.set_title("Ray-traced built-ins: error against sample count (occluder, 96 px)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=100)


if __name__ == "__main__":
    print(json.dumps(main()))
