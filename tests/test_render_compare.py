"""Cycles against the reference evaluator: every seed surface shader, exact mode, 1 spp, on
two sample scenes, within OSL's test-suite tolerance (more than 0.02% of the pixel values
off by over 0.004, or any by over 0.01, fails)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rsl_bridge.compare import FAIL_FRACTION, FAIL_THRESHOLD, HARD_THRESHOLD, compare, metrics

pytestmark = pytest.mark.bpy
TESTS = Path(__file__).parent
SHADERS = sorted((TESTS / "seed").glob("*.sl")) + [TESTS / "shaders" / "matte.sl"]
# (shader, scene) pairs that differ for a known reason, as strict xfails: none today.
KNOWN: dict[tuple[str, str], str] = {}


def _params():
    for path in SHADERS:
        for scene in ("plane", "sphere"):
            marks = []
            if (path.stem, scene) in KNOWN:
                marks.append(pytest.mark.xfail(reason=KNOWN[path.stem, scene], strict=True))
            yield pytest.param(path, scene, id=f"{path.stem}-{scene}", marks=marks)


@pytest.mark.parametrize(("path", "scene"), list(_params()))
def test_exact_mode_matches_the_reference(path: Path, scene: str, tmp_path: Path) -> None:
    cmp = compare(path, scene, "exact", 1, 48, out_dir=tmp_path)
    r = cmp.report
    assert r["hit_pixels"] > 200
    assert np.ptp(cmp.reference) > 0.05, "a blank picture passes nothing"
    assert r["passes"], (f"max {r['max_abs_error']:.3g}, "
                         f"{100 * r['fraction_over_tolerance']:.3f}% over {FAIL_THRESHOLD}")


def test_patch_with_its_st_override_except_one_silhouette_pixel(tmp_path: Path) -> None:
    """On the patch, at 48 px, one pixel centre lies on the patch's edge: Cycles counts it
    as a hit and the ray caster does not. No tolerance survives a silhouette, so the test
    checks that only silhouette pixels differ, and the rest within tolerance."""
    cmp = compare(TESTS / "seed" / "band.sl", "patch", "exact", 1, 48, out_dir=tmp_path)
    cyc_hit = cmp.cycles.max(axis=-1) > 0
    ref_hit = cmp.reference.max(axis=-1) > 0
    both = cyc_hit & ref_hit
    assert (cyc_hit ^ ref_hit).sum() <= 2
    inner = metrics(cmp.cycles, cmp.reference, both)
    assert inner["passes"], inner
    assert inner["max_abs_error"] < 1e-3


def test_metrics_fail_as_the_osl_testsuite_does() -> None:
    a = np.zeros((100, 100, 3))
    b = a.copy()
    b[0, 0, 0] = HARD_THRESHOLD * 1.5
    assert not metrics(a, b)["passes"]  # any value over 0.01 fails
    b = a.copy()
    n = int(FAIL_FRACTION * b.size) + 5
    b.reshape(-1)[:n] = FAIL_THRESHOLD * 1.5
    assert not metrics(a, b)["passes"]  # too many over 0.004
    b = a.copy()
    b.reshape(-1)[:2] = FAIL_THRESHOLD * 1.5
    assert metrics(a, b)["passes"]  # a few over 0.004 is within tolerance


def test_control_flow_and_matrix_spaces(tmp_path: Path) -> None:
    """A for loop with an assignment step and a return from inside it, matrix spaces."""
    cmp = compare(TESTS / "shaders" / "control.sl", "plane", "exact", 1, 24, out_dir=tmp_path)
    assert cmp.report["passes"], cmp.report
    hit = cmp.reference.max(axis=-1) > 0
    assert hit.sum() > 50
    assert np.allclose(cmp.reference[hit], 0.3, atol=1e-9)  # returned on the 3rd pass


def test_compare_on_a_blend_file_uses_cycles_passes(tmp_path: Path) -> None:
    """On a .blend the reference runs on the shading points of Cycles' own passes."""
    blend = TESTS.parent / "sample_blends" / "sphere.blend"
    cmp = compare(TESTS / "seed" / "plastic.sl", str(blend), "exact", 1, 40, out_dir=tmp_path)
    assert cmp.report["passes"], cmp.report
    assert cmp.report["hit_pixels"] > 200 and np.ptp(cmp.reference) > 0.1


@pytest.mark.parametrize("shader", ["Methods", "nested"])
def test_methods_and_nested_functions_see_their_enclosing_variables(shader: str,
                                                                    tmp_path: Path) -> None:
    """A class method reading a class parameter and updating a member; a nested function
    changing its enclosing variable through extern (the writer passes them in)."""
    cmp = compare(TESTS / "shaders" / "methods.sl", "sphere", "exact", 1, 32,
                  out_dir=tmp_path, shader=shader)
    assert cmp.report["passes"], cmp.report
    hit = cmp.reference.max(axis=-1) > 0
    if shader == "nested":
        assert np.allclose(cmp.reference[hit][:, 0], 0.8, atol=1e-9)  # 0.5 + 0.1 + 0.2
    else:
        assert cmp.reference.max() > 0.5  # count = 2 after two calls: not black


_OCCLUDER = r"""
import sys
import bpy
bpy.ops.wm.open_mainfile(filepath=sys.argv[1])
bpy.ops.mesh.primitive_cube_add(size=0.5, location=(0.0, 0.0, 1.0))
bpy.ops.wm.save_as_mainfile(filepath=sys.argv[2])
"""


def test_rig_shadows_are_traced(tmp_path: Path) -> None:
    """A cube between a point light and the plane: with the rig's `shadows = true` the
    exact-mode loop traces a ray to the light and the cube's shadow appears; without,
    the plane is lit straight through it."""
    import subprocess
    import sys

    from rsl_bridge.api import translate_file
    from rsl_bridge.blender.client import render_subprocess
    from rsl_bridge.rig import Light, Rig

    blend = tmp_path / "occluded.blend"
    proc = subprocess.run([sys.executable, "-c", _OCCLUDER,
                           str(TESTS.parent / "sample_blends" / "plane.blend"), str(blend)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    pictures = {}
    for shadows in (False, True):
        rig = Rig([Light("key", "pointlight", {"intensity": 6.0, "from": (0.0, 0.0, 3.0)},
                         shadows=shadows)])
        tr = translate_file(TESTS / "shaders" / "matte.sl", lights=rig)
        assert tr.ok
        got = render_subprocess(tr.osl, str(blend), rig, resolution=96, samples=1,
                                out_dir=tmp_path / str(shadows), passes=False)
        pictures[shadows] = np.asarray(got["combined"])[..., :3]
    lit, shadowed = pictures[False], pictures[True]
    # the cube hides the plane's centre from the camera; the shadow falls around it
    ring = (np.abs(lit - shadowed).max(axis=-1) > 0.05)
    assert ring.sum() > 20, "the cube casts no shadow"
    assert (shadowed <= lit + 1e-6).all()  # shadows only take light away
    far = np.ones(lit.shape[:2], bool)
    far[30:66, 30:66] = False  # the cube and its shadow stay inside this box
    far &= lit.max(axis=-1) > 0
    assert far.sum() > 500
    # away from the shadow nothing changes: no shadow ray hits the surface it starts on
    assert np.abs(lit[far] - shadowed[far]).max() < 1e-6


def test_a_light_shader_on_its_own_shows_its_light(tmp_path: Path) -> None:
    """rsl2osl on a light shader: the surface shows the light arriving at each point."""
    from rsl_bridge.api import Options, compile_osl, translate_file
    from rsl_bridge.blender.client import render_subprocess

    stdlights = TESTS.parent / "rsl_bridge" / "ir" / "stdlights.sl"
    params = {"from": (0.0, 0.0, 3.0), "to": (0.0, 0.0, 0.0), "intensity": 9.0,
              "coneangle": 0.15, "conedeltaangle": 0.02}
    tr = translate_file(stdlights, Options(params=params), shader="spotlight")
    assert tr.ok and compile_osl(tr).ok
    got = render_subprocess(tr.osl, "plane", None, resolution=64, samples=1,
                            out_dir=tmp_path, passes=False)
    img = np.asarray(got["combined"])[..., 0]
    assert img[32, 32] == pytest.approx(1.0, abs=0.01)  # 9 / 3^2 on the axis
    assert img[32, 20] == 0.0 and img[20, 32] == 0.0  # outside the cone
    assert (img > 0.5).sum() > 20  # the lit disc


def test_defaults_that_are_not_constants(tmp_path: Path) -> None:
    cmp = compare(TESTS / "shaders" / "defaults.sl", "plane", "exact", 1, 24, out_dir=tmp_path)
    assert cmp.report["passes"], cmp.report
    hit = cmp.reference.max(axis=-1) > 0
    # a = 0.2, b = 0.4, c = time = 0.5 (Cycles' still): (0.2, 0.4, 1) * 1.0 * 0.8
    assert np.allclose(cmp.reference[hit], [0.16, 0.32, 0.8], atol=1e-6)


def test_lightsource_in_an_expression(tmp_path: Path) -> None:
    cmp = compare(TESTS / "shaders" / "lightsource.sl", "sphere", "exact", 1, 32,
                  out_dir=tmp_path)
    assert cmp.report["passes"], cmp.report
    hit = cmp.reference.max(axis=-1) > 0
    values = {tuple(np.round(v, 6)) for v in cmp.reference[hit]}
    # lit by "key" (intensity 50): found; elsewhere no light reaches; never the missing one
    assert values == {(0.5, 0.25, 0.0), (0.0, 0.25, 0.0)}


def test_matte_error_falls_with_samples(tmp_path: Path) -> None:
    """With Cycles' pixel filter on both sides (Blackman-Harris, width 1.5) the error of
    a small sphere's matte picture falls at every step from 1 to 64 spp (at 1 spp Cycles
    has one sample at the pixel centre, the reference the filtered pixel)."""
    errors = []
    for spp in (1, 4, 16, 64):
        cmp = compare(TESTS / "shaders" / "matte.sl", "sphere", "exact", spp, 32,
                      out_dir=tmp_path / str(spp), filter_width=1.5)
        assert cmp.report["filter_width"] == 1.5 and cmp.report["reference_supersample"] > 1
        errors.append(cmp.report["rmse"])
    assert all(b < 0.8 * a for a, b in zip(errors, errors[1:], strict=False)), errors
    assert errors[-1] < 0.006, errors


def test_report_counts_edge_pixels_and_describes_derivatives(tmp_path: Path) -> None:
    """A threshold that each pixel's rounding decides (step(s, (s * 3) / 3)): the pixels
    where the float32 or rounded-input reference flips are edge pixels, counted in
    report.json and drawn cyan in compare.png; ``derivatives`` names what ran."""
    import json

    from rsl_bridge.commands import rsl_bridge_main

    out = tmp_path / "out"
    assert rsl_bridge_main(["compare", str(TESTS / "shaders" / "rounding_edge.sl"),
                            "--size", "48", "-o", str(out)]) == 0
    r = json.loads((out / "report.json").read_text())
    assert r["edge_pixels"] > 20 and 0 <= r["edge_pixels_unmatched"] <= r["edge_pixels"]
    assert r["float64_only"]["fraction_over_tolerance"] >= r["fraction_over_tolerance"]
    assert r["derivatives"]["used"] is False and r["float32_overflow_pixels"] == 0
    import OpenImageIO as oiio

    png = oiio.ImageBuf(str(out / "compare.png")).get_pixels(oiio.FLOAT)
    cyan = (png[..., 0] < 0.02) & (png[..., 1] > 0.85) & (png[..., 2] > 0.9)  # sRGB
    assert cyan.sum() >= r["edge_pixels"]
    cmp = compare(TESTS / "shaders" / "aa_stripes.sl", "plane", "exact", 1, 32,
                  out_dir=tmp_path / "d")
    assert cmp.report["derivatives"]["used"] and "Du" in cmp.report["derivatives"]["calls"]
    assert "compact" in cmp.report["derivatives"]["seeds"]


def test_wire_mesh_screen_shows_both_sides_of_the_sphere(tmp_path: Path) -> None:
    """A wire-mesh Oi shader (Oi = 0 between the wires): Cycles' eye ray goes through the
    holes to the sphere's far side; the reference composites both layers."""
    from rsl_bridge.reference.images import evaluate_scene

    path = TESTS / "shaders" / "wire_screen.sl"
    cmp = compare(path, "sphere", "exact", 1, 96, out_dir=tmp_path)
    r = cmp.report
    assert r["layers"] == 2
    assert r["passes"] and r["float64_only"]["passes"], r
    first_only = evaluate_scene(path, "sphere", 96, layers=1)["Ci"]
    np.testing.assert_allclose(evaluate_scene(path, "sphere", 96)["Ci"], cmp.reference,
                               atol=1e-12)  # the reference command composites too
    seen_through = (cmp.reference - first_only).max(axis=-1) > 0.05
    assert seen_through.sum() > 300, "the far side must show through the holes"
    assert np.abs(cmp.cycles - first_only)[seen_through].max() > 0.05
