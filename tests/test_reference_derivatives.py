"""Derivatives in the reference evaluator (reference/derivs.py) against their definitions
and against Cycles: the seeds are Cycles' compact cone differential (scenes.py), Du, Dv,
Deriv, area, calculatenormal and the two-value filterstep follow the OSL prelude, and two
shaders written from the RenderMan Interface Specification's descriptions (an
antialiased stripe pattern, a calculatenormal bump) render the same in Cycles."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from rsl_bridge.api import translate_text
from rsl_bridge.reference.images import evaluate_image, flatten
from rsl_bridge.reference.machine import Machine
from rsl_bridge.scenes import shade_points

SHADERS = Path(__file__).parent / "shaders"
needs_bpy = pytest.mark.skipif(importlib.util.find_spec("bpy") is None,
                               reason="needs the bpy module")


def _run(body: str, scene: str = "plane", size: int = 24) -> tuple[np.ndarray, dict]:
    tr = translate_text(f"surface probe()\n{{\n{body}\n}}\n", "probe.sl")
    assert tr.shader is not None, [d.message for d in tr.diagnostics]
    pts = shade_points(scene, size)
    img = evaluate_image(tr.shader, [], pts)["Ci"]
    flat, hit = flatten(pts)
    return img[hit], flat


def test_seeds_are_cycles_compact_frame() -> None:
    g = shade_points("sphere", 32)
    hit = g["hit"]
    dx, dy, ng = g["DxP"][hit], g["DyP"][hit], g["Ng"][hit]
    lx, ly = np.linalg.norm(dx, axis=-1), np.linalg.norm(dy, axis=-1)
    assert np.allclose(lx, ly) and lx.min() > 0  # a disc: one radius for both
    assert np.abs(np.sum(dx * dy, -1)).max() < 1e-12 * lx.max() ** 2
    assert np.abs(np.sum(dx * ng, -1)).max() < 1e-12 and np.abs(np.sum(dy * ng, -1)).max() < 1e-12
    # the true footprint stretches at the silhouette; Cycles' disc does not
    true = np.linalg.norm(np.cross(g["dPdx"][hit], g["dPdy"][hit]), axis=-1)
    assert (true / lx ** 2).max() > 3
    # square on (the plane's centre), the disc's radius is the pixel's width
    p = shade_points("plane", 64)
    pixel = 2 * 5 * 0.36 / 64
    assert np.linalg.norm(p["DxP"][32, 32]) == pytest.approx(pixel, rel=2e-3)
    # Cycles' make_orthonormals frame on +z: the diagonal one measured in Cycles' raster
    assert np.allclose(p["DxP"][32, 32] / np.linalg.norm(p["DxP"][32, 32]),
                       np.array([1, -1, 0]) / np.sqrt(2))


def test_du_dv_deriv_on_the_plane() -> None:
    ci, flat = _run("Ci = color(Du(s * s), Dv(t), Deriv(s * s * s, s));")
    s = flat["s"]
    np.testing.assert_allclose(ci[:, 0], 2 * s, atol=1e-6)
    np.testing.assert_allclose(ci[:, 1], 1.0, atol=1e-6)
    np.testing.assert_allclose(ci[:, 2], 3 * s * s, atol=1e-5)


def test_area_calculatenormal_and_globals() -> None:
    ci, flat = _run("normal n = calculatenormal(P);\n"
                    "Ci = color(area(P), zcomp(n), du);", "sphere")
    dxp = flat["DxP"]
    np.testing.assert_allclose(ci[:, 0], np.sum(dxp * dxp, -1), rtol=1e-6)
    # calculatenormal(P) is the surface's own geometric normal
    ci2, _ = _run("vector d = calculatenormal(P) - Ng;\nCi = color(xcomp(d), ycomp(d), zcomp(d));", "sphere")
    assert np.abs(ci2).max() < 1e-6
    np.testing.assert_allclose(ci[:, 2], flat["du"], rtol=1e-6)


def test_two_value_filterstep_is_a_box_over_the_filter_width() -> None:
    ci, flat = _run("Ci = color(filterstep(0.52, s), filterstep(0.52, s, \"width\", 2), 0);",
                    size=64)
    s, w = flat["s"], flat["du"]  # on the plane filterwidth(s) = du
    want = np.clip((s + 0.5 * w - 0.52) / w, 0, 1)
    np.testing.assert_allclose(ci[:, 0], want, atol=1e-5)
    np.testing.assert_allclose(ci[:, 1], np.clip((s + w - 0.52) / (2 * w), 0, 1), atol=1e-5)
    assert ((ci[:, 0] > 0.05) & (ci[:, 0] < 0.95)).any(), "some pixels straddle the edge"


def test_derivatives_of_derivatives_are_zero() -> None:
    ci, _ = _run("float a = Du(s * s);\nCi = color(Du(a), Dv(area(P)), 0);")
    assert np.abs(ci).max() == 0.0


def test_only_shaders_that_take_derivatives_pay_for_the_lanes() -> None:
    plain = translate_text("surface a() { Ci = color(s); }", "a.sl").shader
    deriv = translate_text("surface b() { Ci = color(Du(s)); }", "b.sl").shader
    assert Machine(plain, [], 10).groups == 1
    m = Machine(deriv, [], 10)
    assert m.groups == 3 and m.n == 30


def test_without_seeds_the_derivatives_are_zero() -> None:
    """Shading points from Cycles' passes (a .blend) have no screen derivatives."""
    tr = translate_text("surface b() { Ci = color(Du(s), area(P), 1); }", "b.sl")
    pts = shade_points("plane", 16)
    for key in ("DxP", "DyP", "Dxuvst", "Dyuvst"):
        pts.pop(key)
    ci = evaluate_image(tr.shader, [], pts)["Ci"][pts["hit"]]
    assert np.abs(ci[:, :2]).max() == 0.0 and np.all(ci[:, 2] == 1.0)


def test_float32_requests_get_float32_outputs() -> None:
    tr = translate_text("surface b() { Ci = color(Du(s)); }", "b.sl")
    out = evaluate_image(tr.shader, [], shade_points("plane", 8), dtype=np.float32)
    assert out["Ci"].dtype == np.float32


# ------------------------------------------------------------------ against Cycles


@pytest.mark.bpy
@needs_bpy
def test_antialiased_stripes_agree_with_cycles(tmp_path: Path) -> None:
    from rsl_bridge.compare import compare

    cmp = compare(SHADERS / "aa_stripes.sl", "sphere", "exact", 1, 96, out_dir=tmp_path)
    r = cmp.report
    assert r["passes"], (r["max_abs_error"], r["fraction_over_tolerance"])
    assert r["max_abs_error"] < 2e-3
    # the filter is at work: pixels between the two colours, where the pulse's edge
    # covers part of the footprint (red channel: 0.9 stripe, <= 0.1 base)
    red = cmp.reference[..., 0][shade_points("sphere", 96)["hit"]]
    assert ((red > 0.2) & (red < 0.8)).sum() > 50


@pytest.mark.bpy
@needs_bpy
def test_calculatenormal_bump_agrees_with_cycles(tmp_path: Path) -> None:
    from rsl_bridge.compare import compare
    from rsl_bridge.reference.images import evaluate_scene

    cmp = compare(SHADERS / "ripple_bump.sl", "sphere", "exact", 1, 96, out_dir=tmp_path)
    r = cmp.report
    assert r["passes"], (r["max_abs_error"], r["fraction_over_tolerance"])
    flat = evaluate_scene(SHADERS / "ripple_bump.sl", "sphere", 96, params={"Km": 0.0})["Ci"]
    assert np.abs(flat - cmp.reference).max() > 0.1, "the bump must change the picture"


def test_uniform_arguments_and_colour_forms() -> None:
    ci, flat = _run("float k = 2;\n"
                    "vector a = Du(vector(k, 1, 2)) + Deriv(vector(k), s);\n"
                    "float b = Dv(k) + Deriv(s, k);\n"
                    "color e = Du(color(s, t, 1)) + Dv(color(1, s * t, 0));\n"
                    "Ci = color(xcomp(a) + ycomp(a) + zcomp(a) + b, 0, 0) + e;")
    # constants have no derivatives; Du(s) = 1, Dv(s t) = s on the plane
    np.testing.assert_allclose(ci, np.stack([np.ones_like(flat["s"]), flat["s"],
                                             np.zeros_like(flat["s"])], -1), atol=1e-6)
