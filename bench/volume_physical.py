"""An atmosphere in both modes: RISpec's fog over the matte plane (64 px), its error
against the reference (the RSL fog, exact semantics) over the plane's pixels, and the
render time. Exact mode runs the fog inside the surface's OSL; physical mode renders the
homogeneous Cycles medium that rsl_bridge/ir/fogmap.py maps it to (absorption
1/distance, emission background/distance, camera rays only) at 1 and 16 samples. "x
exact" is the render time over exact mode's at 1 sample, measured in the same run.
Errors are over the plane's interior pixels (2 px from its edge): above 1 sample the
pixel filter is Cycles' own 1.5 px, and at the edge it blends the plane with the
background, which the Cycles medium fogs and the RSL atmosphere (surfaces only) does not.

    python bench/volume_physical.py   # writes bench/results/volume_physical.json
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from rsl_bridge.api import Options  # noqa: E402
from rsl_bridge.compare import compare  # noqa: E402
from rsl_bridge.scenes import get_scene, shade_scene  # noqa: E402

MATTE = ROOT / "tests" / "shaders" / "matte.sl"
FOG = ROOT / "tests" / "shaders" / "volume" / "fog.sl"
SIZE = 64
RUNS = [("exact", 1), ("physical", 1), ("physical", 16)]
DISTANCES = [6.0, 2.0]
OUT = ROOT / "bench" / "results"


def interior(hit: np.ndarray, k: int) -> np.ndarray:
    """The pixels of ``hit`` at least ``k`` pixels from a pixel outside it."""
    out = hit.copy()
    for dy in range(-k, k + 1):
        for dx in range(-k, k + 1):
            out &= np.roll(np.roll(hit, dy, 0), dx, 1)
    return out


def main() -> None:
    hit = interior(shade_scene(get_scene("plane"), SIZE, SIZE)["hit"], 2)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for distance in DISTANCES:
            params = {"fog_distance": distance, "fog_background": (0.3, 0.4, 0.5)}
            base = None
            for mode, spp in RUNS:
                cmp = compare(MATTE, "plane", mode, spp, SIZE, out_dir=Path(tmp) / f"{mode}{spp}",
                              options=Options(atmosphere=FOG, params=params))
                diff = np.abs(cmp.cycles - cmp.reference)[hit]
                seconds = float(cmp.report["render_seconds"])
                base = seconds if base is None else base
                rows.append({"fog_distance": distance, "mode": mode, "spp": spp,
                             "max_abs_error": float(diff.max()),
                             "rms_error": float(np.sqrt((diff ** 2).mean())),
                             "render_seconds": seconds, "x_exact": seconds / base})
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "volume_physical.json").write_text(json.dumps(rows, indent=1) + "\n")
    print(json.dumps({f"{r['mode']}@{r['spp']} d={r['fog_distance']:g}": round(r["max_abs_error"], 6)
                      for r in rows}))


if __name__ == "__main__":
    main()
