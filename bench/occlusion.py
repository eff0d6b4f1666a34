"""occlusion() in exact mode: render time and error against the sample count.

The shader (tests/shaders/occlusion.sl) shows 1 - occlusion(P, N, samples) on the
``occluder`` scene (a plane with a square above it), 96 px, 1 spp. occlusion() traces a
fixed k x k grid of hemisphere rays (k = ceil(sqrt(samples)); docs/design.md,
"Textures"), so Cycles matches the reference at the same sample count ray for ray; the
error that matters is against the converged answer, here the reference at 1024 rays
(32 x 32). "x emission" is the render time over a constant emission() shader's at the
same settings (the cost of the camera rays alone). Physical mode has no occlusion()
counterpart yet (not measured).

    python bench/occlusion.py   # writes bench/results/occlusion.{json,md,png}
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from rsl_bridge.api import Options, translate_file  # noqa: E402
from rsl_bridge.blender.client import render_subprocess  # noqa: E402
from rsl_bridge.compare import compare, metrics  # noqa: E402
from rsl_bridge.reference.images import evaluate_image, scene_info  # noqa: E402
from rsl_bridge.scenes import get_scene, shade_scene  # noqa: E402

SHADER = ROOT / "tests" / "shaders" / "occlusion.sl"
SAMPLES = [1, 4, 16, 64, 256]
TRUTH = 1024
SCENE, SIZE = "occluder", 96
EMISSION = 'shader constant(output closure color Cout = 0) { Cout = color(0.5) * emission(); }\n'
OUT = ROOT / "bench" / "results"


def converged() -> np.ndarray:
    tr = translate_file(SHADER, Options(params={"samples": float(TRUTH)}))
    sc = get_scene(SCENE)
    img = evaluate_image(tr.shader, [], shade_scene(sc, SIZE, SIZE),
                         scene=scene_info(sc, SIZE, SIZE), params={"samples": float(TRUTH)})
    return np.asarray(img["Ci"], np.float64)


def main() -> None:
    truth = converged()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        base = render_subprocess(EMISSION, SCENE, None, resolution=SIZE, samples=1,
                                 out_dir=work / "emission", passes=False)["seconds"]
        for n in SAMPLES:
            cmp = compare(SHADER, SCENE, "exact", 1, SIZE, out_dir=work / str(n),
                          options=Options(params={"samples": float(n)}))
            hit = truth.max(axis=-1) > 0
            err = metrics(cmp.cycles, truth, hit)
            rows.append({"samples": n, "rays": int(np.ceil(np.sqrt(n))) ** 2,
                         "render_s": cmp.report["render_seconds"],
                         "vs_reference_same_samples": cmp.report["max_abs_error"],
                         "rmse_vs_converged": err["rmse"], "max_vs_converged": err["max_abs_error"]})
    for r in rows:
        r["x_emission"] = (r["render_s"] / base) if r["render_s"] else None
    OUT.mkdir(parents=True, exist_ok=True)
    result = {"scene": SCENE, "size": SIZE, "truth_rays": TRUTH, "emission_s": base, "rows": rows}
    (OUT / "occlusion.json").write_text(json.dumps(result, indent=2) + "\n")
    lines = ["| samples | rays | render s | x emission | RMSE vs converged | max vs converged "
             "| Cycles vs reference (same rays) |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        xe = f"{r['x_emission']:.2f}" if r["x_emission"] else "-"
        rs = f"{r['render_s']:.3f}" if r["render_s"] else "-"
        lines.append(f"| {r['samples']} | {r['rays']} | {rs} | {xe} | {r['rmse_vs_converged']:.2g} "
                     f"| {r['max_vs_converged']:.2g} | {r['vs_reference_same_samples']:.2g} |")
    (OUT / "occlusion.md").write_text("\n".join(lines) + "\n")
    plot(rows)
    print(json.dumps({r["samples"]: round(r["rmse_vs_converged"], 5) for r in rows}))


def plot(rows: list[dict]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3.5))
    ax.loglog([r["rays"] for r in rows], [r["rmse_vs_converged"] for r in rows], "o-",
              label="occlusion(), exact mode")
    ax.set_xlabel("rays per shading point")
    ax.set_ylabel(f"RMSE vs {TRUTH} rays")
    ax.set_title("occlusion(): error against sample count")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(OUT / "occlusion.png", dpi=100)


if __name__ == "__main__":
    main()
