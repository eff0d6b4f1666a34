"""Area lights (the rig's ``arealight``, Blender's AREA light) in both modes, with real
Cycles renders judged by the reference evaluator:

- exact mode samples the light at K stratified points; its render equals the reference's
  K-point answer, and converges to the reference's converged answer (K = 1024) as K
  grows; K is read from the ``area_samples`` socket at render time;
- physical mode (Cycles' own area light, power = pi^2 intensity) converges to the same
  answer with spp: the two modes agree at high K / spp within a measured bound;
- soft shadows: one shadow ray per point in exact mode; the penumbra is there and
  matches the reference and physical mode.

Comparisons use the pixel-centre filter (0.01 px) in every mode, so only the light's
integration differs. Measured bounds (32x32, this machine): see each test.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from rsl_bridge.api import Options, translate_file
from rsl_bridge.compare import compare, metrics
from rsl_bridge.ir.lights import sample_grid
from rsl_bridge.rig import Rig, blender_light_settings, from_blender_area
from rsl_bridge.scenes import area_rig

MATTE = Path(__file__).parent / "shaders" / "matte.sl"
SIZE = 32
CENTRE = 0.01  # Cycles' filter width: every sample at the pixel centre


def _exact(rig: Rig, scene: str, out: Path):
    return compare(MATTE, scene, "exact", 1, SIZE, lights=rig, out_dir=out)


def test_sample_grid_and_rig_round_trip() -> None:
    assert [sample_grid(k) for k in (0, 1, 2, 3, 16, 17)] == [
        (1, 1), (1, 1), (2, 1), (2, 2), (4, 4), (5, 4)]
    rig = area_rig(9, shadows=True)
    assert Rig.from_toml_text(rig.to_toml()) == rig
    settings = blender_light_settings(rig.lights[0])
    assert settings is not None and settings.kind == "AREA"
    assert settings.energy == pytest.approx(2.5 * np.pi ** 2)
    assert settings.size == (1.6, 0.8)
    back = from_blender_area(settings.energy, settings.color, settings.location, "area",
                             settings.direction, settings.xaxis, settings.size, 9.0)
    assert back.params["intensity"] == pytest.approx(2.5)


def test_samples_is_a_socket_and_the_sample_index_is_not() -> None:
    tr = translate_file(MATTE, Options(mode="exact"), lights=area_rig(16))
    assert tr.ok and tr.osl is not None
    assert re.search(r"float area_samples = 16\.0", tr.osl)
    assert "area___sample" not in tr.osl  # the loop passes the point's index itself


@pytest.mark.bpy
def test_exact_mode_converges_to_the_reference_as_K_grows(tmp_path: Path) -> None:
    converged = _exact(area_rig(1024), "plane", tmp_path / "converged")
    assert converged.report["passes"]
    assert converged.reference.max() > 0.3, "the light must reach the plane"
    errors = []
    for k in (1, 4, 16, 64):
        cmp = _exact(area_rig(k), "plane", tmp_path / f"k{k}")
        assert cmp.report["passes"], k  # Cycles' K points are the reference's K points
        errors.append(metrics(cmp.cycles, converged.reference)["rmse"])
    # measured: 0.017, 0.0037, 0.00088, 0.00021 (about 1/K)
    assert all(a > 1.5 * b for a, b in zip(errors, errors[1:], strict=False)), errors
    assert errors[-1] < 0.001, errors


@pytest.mark.bpy
def test_the_sample_count_socket_is_read_at_render_time(tmp_path: Path) -> None:
    """The OSL written for 1024 points, its socket default edited to 4, renders what the
    OSL written for 4 points renders: K is the user's knob, not baked into the code."""
    from rsl_bridge.blender.client import render_subprocess

    four = translate_file(MATTE, Options(mode="exact"), lights=area_rig(4))
    many = translate_file(MATTE, Options(mode="exact"), lights=area_rig(1024))
    assert four.osl is not None and many.osl is not None
    edited = many.osl.replace("float area_samples = 1024.0", "float area_samples = 4.0")
    assert edited != many.osl
    pics = [np.asarray(render_subprocess(osl, "plane", area_rig(4), resolution=SIZE,
                                         out_dir=tmp_path / str(i), passes=False)
                       ["combined"])[..., :3] for i, osl in enumerate((four.osl, edited))]
    assert pics[0].max() > 0.3
    assert np.abs(pics[0] - pics[1]).max() < 1e-5


@pytest.mark.bpy
def test_physical_mode_converges_to_the_same_answer(tmp_path: Path) -> None:
    converged = _exact(area_rig(1024), "plane", tmp_path / "converged")
    phys = compare(MATTE, "plane", "physical", 256, SIZE, lights=area_rig(1024),
                   out_dir=tmp_path / "physical", filter_width=CENTRE)
    exact = _exact(area_rig(256), "plane", tmp_path / "k256")
    # measured: physical 256 spp 8e-5 from the converged reference (ratio of sums
    # 0.99995); exact K = 256 4.2e-5; the light units agree (power = pi^2 intensity)
    assert phys.report["rmse"] < 0.0005, phys.report["rmse"]
    assert abs(phys.cycles.sum() / converged.reference.sum() - 1) < 0.002
    assert metrics(exact.cycles, phys.cycles)["rmse"] < 0.0005


@pytest.mark.bpy
def test_soft_shadow_of_an_area_light(tmp_path: Path) -> None:
    lit = _exact(area_rig(64, shadows=False), "occluder", tmp_path / "lit")
    soft = _exact(area_rig(64, shadows=True), "occluder", tmp_path / "soft")
    assert soft.report["passes"]  # K shadow rays, the reference traces the same
    lum, unlit = soft.cycles.mean(axis=-1), lit.cycles.mean(axis=-1)
    seen = unlit > 0.05
    fraction = np.where(seen, lum / np.maximum(unlit, 1e-9), 1.0)
    umbra = (fraction < 0.02).sum()
    penumbra = ((fraction > 0.1) & (fraction < 0.9)).sum()
    assert umbra > 5 and penumbra > umbra, (umbra, penumbra)  # soft, not hard
    one = _exact(area_rig(1, shadows=True), "occluder", tmp_path / "hard")
    one_lit = _exact(area_rig(1, shadows=False), "occluder", tmp_path / "hard_lit")
    one_unlit = one_lit.cycles.mean(axis=-1)
    hard = np.where(seen, one.cycles.mean(axis=-1) / np.maximum(one_unlit, 1e-9), 1.0)
    assert ((hard > 0.1) & (hard < 0.9)).sum() < penumbra / 3  # one point: a hard edge
    converged = _exact(area_rig(1024, shadows=True), "occluder", tmp_path / "converged")
    # physical mode: direct light only, as the reference (the lit plane also lights the
    # square's underside, and Cycles' global illumination brings that light back)
    phys = compare(MATTE, "occluder", "physical", 256, SIZE,
                   lights=area_rig(1024, shadows=True), out_dir=tmp_path / "physical",
                   filter_width=CENTRE, max_bounces=0)
    # measured: exact K = 64 at 0.0016 from the converged answer, physical 256 spp 4e-4
    assert metrics(soft.cycles, converged.reference)["rmse"] < 0.004
    assert phys.report["rmse"] < 0.0015, phys.report["rmse"]


LIGHTS = Path(__file__).parent / "shaders" / "lights"


def test_a_light_over_its_own_geometry_is_named() -> None:
    """RenderMan's area light shaders run over the light's own points P: a rig light has
    no geometry, so the shader is not sampled, and W4010 says so."""
    from rsl_bridge.diagnostics import Reporter
    from rsl_bridge.pipeline import light_shaders
    from rsl_bridge.rig import Light

    rep = Reporter()
    used = light_shaders(Rig([Light("geo", str(LIGHTS / "geometrylight.sl"))]), rep)
    assert [u.sampled for u in used] == [False]
    assert [d.code for d in rep.items] == ["W4010"]
    rep = Reporter()
    used = light_shaders(Rig([Light("strip", str(LIGHTS / "stripelight.sl"))]), rep)
    assert [u.sampled for u in used] == [True] and not rep.items


@pytest.mark.bpy
def test_a_user_written_sampled_light(tmp_path: Path) -> None:
    """A light shader file with ``samples`` and ``__sample`` parameters is sampled like
    arealight: Cycles' exact render is the reference's, and more points change it."""
    from rsl_bridge.rig import Light

    def rig(k: float) -> Rig:
        return Rig([Light("strip", str(LIGHTS / "stripelight.sl"), {
            "intensity": 1.5, "from": (-1.5, -0.5, 1.0), "to": (1.5, 0.5, 1.0),
            "samples": k})])

    few = _exact(rig(1), "plane", tmp_path / "few")
    many = _exact(rig(16), "plane", tmp_path / "many")
    assert few.report["passes"] and many.report["passes"]
    assert many.reference.max() > 0.2
    assert np.abs(few.cycles - many.cycles).max() > 0.05  # one point is not sixteen


@pytest.mark.bpy
def test_a_sampled_light_between_others_keeps_each_light_its_own(tmp_path: Path) -> None:
    """The loop over (light, point) pairs picks the right light and point for each
    iteration: a point light, the area light and another point light, in that order."""
    from rsl_bridge.rig import Light

    area = area_rig(9).lights[0]
    rig = Rig([Light("left", "pointlight", {"intensity": 2.0, "from": (-1.5, 0.0, 1.0)}),
               area,
               Light("right", "pointlight", {"intensity": 2.0, "from": (1.5, 0.0, 1.0)})])
    cmp = _exact(rig, "plane", tmp_path)
    assert cmp.report["passes"], cmp.report["max_abs_error"]
    alone = _exact(Rig([area]), "plane", tmp_path / "alone")
    assert cmp.reference.sum() > 1.5 * alone.reference.sum()  # the point lights add
