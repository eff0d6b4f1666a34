"""The standard lights under both modes: the RSL light rig evaluated in exact mode and the
equivalent Blender lights (docs/cycles.md unit conversions: point P watts ->
intensity P/(4 pi^2), sun S -> intensity S/pi) lighting Cycles' diffuse closure in physical
mode give the same matte picture within noise."""

from __future__ import annotations

import numpy as np
import pytest

from rsl_bridge.api import Options, translate_file
from rsl_bridge.rig import Light, Rig

pytestmark = pytest.mark.bpy
MATTE = str(__import__("pathlib").Path(__file__).parent / "shaders" / "matte.sl")
RES = 32


def render(mode: str, rig: Rig, scene: str, spp: int, out) -> np.ndarray:
    from rsl_bridge.blender.client import render_subprocess

    tr = translate_file(MATTE, Options(mode=mode), lights=rig)
    assert tr.ok, [d.message for d in tr.diagnostics]
    res = render_subprocess(tr.osl, scene, rig, resolution=RES, samples=spp, out_dir=out,
                            passes=False)
    return np.asarray(res["combined"])[..., :3]


RIGS = {
    "pointlight": Rig([Light("key", "pointlight", {"intensity": 30.0,
                                                   "from": (-3.0, -4.0, 5.0)})]),
    "distantlight": Rig([Light("sun", "distantlight", {"intensity": 0.8,
                                                       "from": (0.0, 0.0, 0.0),
                                                       "to": (0.4, 0.6, -1.0)})]),
    # Blender's spot blends its edge differently from RSL's smoothstep and has no
    # cos^beamdistribution falloff: with beamdistribution 0 and the sphere well inside
    # the cone's core the two agree (rig.py documents the conversion)
    "spotlight": Rig([Light("spot", "spotlight", {
        "intensity": 40.0, "from": (2.0, -3.0, 6.0), "to": (0.0, 0.0, 0.0),
        "coneangle": 0.6, "conedeltaangle": 0.05, "beamdistribution": 0.0})]),
    "two lights": Rig([
        Light("key", "pointlight", {"intensity": 20.0, "from": (3.0, -2.0, 4.0),
                                    "lightcolor": (1.0, 0.6, 0.3)}),
        Light("sun", "distantlight", {"intensity": 0.5, "to": (-0.5, 0.3, -1.0)}),
    ]),
}


@pytest.mark.parametrize("name", list(RIGS))
def test_rsl_rig_and_blender_lights_agree_on_matte(name: str, tmp_path) -> None:
    rig = RIGS[name]
    exact = render("exact", rig, "sphere", 1, tmp_path / "exact")
    physical = render("physical", rig, "sphere", 64, tmp_path / "physical")
    lit = exact.max(axis=-1) > 0.02
    assert lit.sum() > 100, "the light must reach a good part of the sphere"
    assert exact.max() < 2.0 and physical.max() < 2.0
    diff = np.abs(exact - physical)[lit]
    # point and sun lights are sampled exactly by Cycles (no noise from a delta light):
    # what remains is the smooth-vs-faceted shading normal at the sphere's silhouette
    assert np.median(diff) < 0.005, np.median(diff)
    assert np.mean(diff) < 0.01, np.mean(diff)
    ratio = physical[lit].sum() / exact[lit].sum()
    assert abs(ratio - 1.0) < 0.01, ratio
