"""RSL math built-ins of the reference evaluator (rsl_bridge.reference.mathlib).

Hand-computed values for every function, the documented domain choices (the
``SEMANTICS`` table), shapes (uniform / varying), and a Cycles render that evaluates the
corresponding OSL built-ins on the same inputs (``@pytest.mark.bpy``).
"""

from __future__ import annotations

import importlib.util
import math
from collections.abc import Callable
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

from rsl_bridge.reference import mathlib as m

FLT_MIN = 2.0**-126
LN_FLT_MIN = math.log(FLT_MIN)


# -- domain choices ------------------------------------------------------------------------


def test_semantics_table_covers_the_public_functions() -> None:
    for name in ("div", "mod", "sqrt", "log", "exp", "pow", "acos", "asin", "sign", "round",
                 "step", "smoothstep", "clamp", "mix", "filterstep", "spline", "normalize",
                 "faceforward", "reflect", "refract", "fresnel", "rotate", "specularbrdf",
                 "ctransform", "xyz", "inverse", "mdiv", "translate", "scale", "ptlined"):
        assert name in m.SEMANTICS and m.SEMANTICS[name]
    spaces = {"xyz", "xyY", "hsv", "hsl", "YIQ", "comp"}
    for name in m.SEMANTICS:
        assert hasattr(m, name) or name in spaces, name


def test_division_and_mod() -> None:
    assert m.div(1.0, 0.0) == 0.0
    assert m.div(-3.0, 2.0) == -1.5
    np.testing.assert_array_equal(m.div([1.0, 2.0, 3.0], [0.0, 4.0, -1.0]), [0.0, 0.5, -3.0])
    assert m.mod(-5.5, 2.0) == 0.5
    assert m.mod(5.5, -2.0) == -0.5
    assert m.mod(7.0, 0.0) == 7.0  # a - 0 * floor(0)
    np.testing.assert_allclose(m.mod(np.array([0.25, 1.25, -0.75]), 1.0), [0.25, 0.25, 0.25])


def test_sqrt_log_exp_domains() -> None:
    assert m.sqrt(-4.0) == 0.0 and m.sqrt(0.0) == 0.0 and m.sqrt(2.25) == 1.5
    assert m.inversesqrt(0.0) == 0.0 and m.inversesqrt(-1.0) == 0.0
    assert m.inversesqrt(4.0) == 0.5
    assert m.log(0.0) == pytest.approx(-87.33654475) == LN_FLT_MIN
    assert m.log(-1.0) == LN_FLT_MIN
    assert m.log(math.e) == pytest.approx(1.0)
    assert m.log(8.0, 2.0) == pytest.approx(3.0)
    assert m.log(0.0, 10.0) == pytest.approx(-37.92977945)
    assert m.exp(0.0) == 1.0
    assert m.exp(1000.0) == pytest.approx(2.0**126)
    assert m.exp(-1000.0) == pytest.approx(FLT_MIN)


def test_pow_domain() -> None:
    assert m.pow(2.0, 10.0) == pytest.approx(1024.0)
    assert m.pow(5.0, 0.0) == 1.0 and m.pow(0.0, 0.0) == 1.0 and m.pow(-3.0, 0.0) == 1.0
    assert m.pow(0.0, -1.0) == 0.0 and m.pow(0.0, 2.5) == 0.0
    assert m.pow(-2.0, 0.5) == 0.0  # negative base, non-integer exponent
    assert m.pow(-2.0, 3.0) == pytest.approx(-8.0)
    assert m.pow(-2.0, -3.0) == pytest.approx(-0.125)
    assert m.pow(-2.0, 2.0) == pytest.approx(4.0)
    assert m.pow(10.0, 100.0) == pytest.approx(2.0**126)
    assert m.pow(0.5, 200.0) == pytest.approx(FLT_MIN)
    assert m.pow(-0.3, 1.0) == -0.3
    np.testing.assert_allclose(m.pow(np.array([4.0, 9.0]), 0.5), [2.0, 3.0])


def test_trig_domains() -> None:
    assert m.acos(2.0) == 0.0 and m.acos(-7.0) == pytest.approx(math.pi)
    assert m.asin(-3.0) == pytest.approx(-math.pi / 2)
    assert m.acos(0.5) == pytest.approx(math.pi / 3)
    assert m.atan(1.0) == pytest.approx(math.pi / 4)
    assert m.atan(1.0, -1.0) == pytest.approx(3 * math.pi / 4)
    assert m.atan(0.0, 0.0) == 0.0


def test_sign_round_step_smoothstep_clamp_mix() -> None:
    np.testing.assert_array_equal(m.sign(np.array([-2.0, 0.0, -0.0, 3.0])), [-1, 0, 0, 1])
    assert str(m.sign(-0.0)) == "0.0"
    np.testing.assert_array_equal(
        m.round(np.array([2.5, -2.5, 0.5, -0.5, 1.49, -1.51, 0.49999999999999994])),
        [3, -3, 1, -1, 1, -2, 0])
    assert m.step(1.0, 1.0) == 1.0 and m.step(1.0, 0.999) == 0.0
    assert m.smoothstep(0.0, 1.0, 0.5) == 0.5
    assert m.smoothstep(0.0, 2.0, 0.5) == pytest.approx(0.15625)  # t = 1/4: 3/16 - 2/64
    assert m.smoothstep(1.0, 1.0, 1.0) == 1.0 and m.smoothstep(1.0, 1.0, 0.5) == 0.0
    assert m.smoothstep(2.0, 1.0, 1.5) == 0.0  # x < e0
    assert m.clamp(5.0, 0.0, 1.0) == 1.0 and m.clamp(-5.0, 0.0, 1.0) == 0.0
    assert m.clamp(0.5, 1.0, 0.0) == 1.0  # lo wins, as OSL
    np.testing.assert_array_equal(m.clamp(np.array([[2.0, -1.0, 0.5]]), 0.0, 1.0), [[1, 0, 0.5]])
    assert m.mix(2.0, 4.0, 0.25) == 2.5
    c = m.mix(np.zeros((3, 3)), np.ones((3, 3)), np.array([0.0, 0.5, 1.0]), triple=True)
    np.testing.assert_array_equal(c, [[0, 0, 0], [0.5, 0.5, 0.5], [1, 1, 1]])
    # componentwise alpha with a uniform triple
    np.testing.assert_array_equal(m.mix([0, 0, 0], [2, 2, 2], [0.0, 0.5, 1.0]), [0, 1, 2])


def test_filterstep() -> None:
    s = np.linspace(-1.0, 2.0, 31)
    # zero width is step
    np.testing.assert_array_equal(m.filterstep(0.5, s), m.step(0.5, s))
    # box: a linear ramp over [edge - w/2, edge + w/2]
    np.testing.assert_allclose(m.filterstep(0.5, s, fwidth=0.4, filter="box"),
                               np.clip((s - 0.3) / 0.4, 0, 1), atol=1e-12)
    # three-argument form: the kernel spans [s1, s2]
    assert m.filterstep(0.5, 0.4, 0.8, filter="box") == pytest.approx(0.75)
    assert m.filterstep(0.5, 0.4, 0.2, filter="box") == 0.0
    # "width" overfilters
    assert m.filterstep(0.5, 0.6, fwidth=0.2, width=2.0, filter="box") == pytest.approx(0.75)
    for f in ("box", "triangle", "catmull-rom", "gaussian"):
        v = m.filterstep(0.5, s, fwidth=0.6, filter=f)
        assert np.all(np.diff(v) >= -1e-12) or f == "catmull-rom"
        assert np.all((v >= 0) & (v <= 1))
        assert m.filterstep(0.5, 0.5, fwidth=0.6, filter=f) == pytest.approx(0.5, abs=1e-7)
        assert m.filterstep(0.5, 0.81, fwidth=0.6, filter=f) == 1.0
    assert m.filterstep(0.0, 0.25, fwidth=1.0, filter="triangle") == pytest.approx(0.875)
    # the default is the box filter (the OSL prelude's rsl_filterstep)
    assert m.filterstep(0.0, 0.25, fwidth=1.0) == 0.75
    # catmull-rom's negative lobes are clamped away
    assert m.filterstep(0.5, 0.4, fwidth=0.4, filter="catmull-rom") == 0.0
    with pytest.raises(ValueError):
        m.filterstep(0.0, 0.1, fwidth=0.1, filter="sinc")


K6 = [0.0, 1.0, 4.0, 2.0, 5.0, 3.0]


def test_spline_by_hand() -> None:
    # catmull-rom, 6 knots = 3 segments; x = 0.5 -> segment 1 at t = 0.5: knots 1,4,2,5
    p0, p1, p2, p3, t = 1.0, 4.0, 2.0, 5.0, 0.5
    cr = 0.5 * (2 * p1 + (p2 - p0) * t + (2 * p0 - 5 * p1 + 4 * p2 - p3) * t**2
                + (3 * p1 - p0 - 3 * p2 + p3) * t**3)
    assert m.spline(0.5, K6) == pytest.approx(cr) == 3.0
    assert m.spline(0.0, K6) == 1.0 and m.spline(1.0, K6) == 5.0  # knots 1 .. n-2
    assert m.spline(-3.0, K6) == 1.0 and m.spline(7.0, K6) == 5.0  # x clamped
    # bezier: 4 knots, one segment; x = 0.5 -> (P0 + 3 P1 + 3 P2 + P3) / 8
    assert m.spline(0.5, [0.0, 1.0, 4.0, 2.0], "bezier") == pytest.approx(17 / 8)
    # bspline: (P0 + 4 P1 + P2) / 6 at t = 0
    assert m.spline(0.0, [0.0, 1.0, 4.0, 2.0], "bspline") == pytest.approx(8 / 6)
    # hermite: P0 T0 P1 T1
    assert m.spline(0.5, [1.0, 0.0, 3.0, 0.0], "hermite") == pytest.approx(2.0)
    assert m.spline(0.25, [9.0, 1.0, 3.0, 9.0], "linear") == pytest.approx(1.5)
    assert m.spline(0.6, K6, "constant") == 4.0  # segment 1 -> knot 2
    # values measured with Cycles' OSL spline() on these knots
    assert m.spline(0.3, K6) == pytest.approx(3.8935, abs=1e-6)
    assert m.spline(0.6, [*K6, 1.0], "bezier") == pytest.approx(3.24, abs=1e-6)
    assert m.spline(0.8, K6[:5], "bspline") == pytest.approx(2.9266667, abs=1e-6)
    assert m.spline(0.3, K6, "hermite") == pytest.approx(2.4, abs=1e-6)
    with pytest.raises(ValueError):
        m.spline(0.5, [1.0, 2.0, 3.0])
    assert m.spline(0.3, K6, "cubic") == m.spline(0.3, K6, "linear")  # OSL's fallback
    assert m.spline(0.3, K6, "b-spline") == m.spline(0.3, K6, "bspline")


def test_spline_varying_and_triples() -> None:
    x = np.linspace(-0.2, 1.2, 15)
    ref = np.array([m.spline(float(v), K6) for v in x])
    np.testing.assert_allclose(m.spline(x, K6), ref)
    varying_knots = [np.full(15, k) for k in K6]
    np.testing.assert_allclose(m.spline(x, varying_knots), ref)
    np.testing.assert_allclose(m.spline(x, np.array(K6)), ref)
    tk = [np.array([k, 2 * k, -k]) for k in K6]
    c = m.spline(x, tk, triple=True)
    assert c.shape == (15, 3)
    np.testing.assert_allclose(c, np.stack([ref, 2 * ref, -ref], -1))
    assert m.spline(0.3, tk, triple=True).shape == (3,)


def test_vectors() -> None:
    assert m.length([3.0, 4.0, 0.0]) == 5.0
    assert m.distance([1.0, 1.0, 1.0], [1.0, 4.0, 5.0]) == 5.0
    np.testing.assert_array_equal(m.normalize([0.0, 0.0, 0.0]), [0, 0, 0])
    np.testing.assert_allclose(m.normalize([[0, 3.0, 4.0], [0, 0, 0]]), [[0, 0.6, 0.8], [0, 0, 0]])
    assert m.dot([1, 2, 3], [4, 5, 6]) == 32.0
    np.testing.assert_array_equal(m.cross([1, 0, 0], [0, 1, 0]), [0, 0, 1])
    assert m.ptlined([0, 0, 0], [2, 0, 0], [1, 3, 0]) == 3.0
    assert m.ptlined([0, 0, 0], [2, 0, 0], [-3, 4, 0]) == 5.0  # beyond P0
    assert m.ptlined([1, 1, 1], [1, 1, 1], [1, 1, 3]) == 2.0  # degenerate segment
    assert m.xcomp([1, 2, 3]) == 1 and m.ycomp([1, 2, 3]) == 2 and m.zcomp([1, 2, 3]) == 3
    # float indices: truncated and clamped, per lane
    assert m.comp([1, 2, 3], 1.9) == 2 and m.comp([1, 2, 3], 7.0) == 3
    assert m.comp([1, 2, 3], -1.0) == 1
    np.testing.assert_array_equal(m.comp(np.array([[1, 2, 3], [4, 5, 6]]), np.array([0.0, 2.0])),
                                  [1, 6])
    np.testing.assert_array_equal(m.setcomp([1, 2, 3], np.array([0.0, 2.5]), 9.0),
                                  [[9, 2, 3], [1, 2, 9]])
    v = np.zeros((2, 3))
    np.testing.assert_array_equal(m.setycomp(v, np.array([5.0, 6.0])), [[0, 5, 0], [0, 6, 0]])
    np.testing.assert_array_equal(m.setzcomp([1, 2, 3], 9.0), [1, 2, 9])
    np.testing.assert_array_equal(m.setxcomp([1, 2, 3], np.array([7.0, 8.0])), [[7, 2, 3], [8, 2, 3]])
    assert v[0, 1] == 0  # no mutation


def test_faceforward_reflect_refract() -> None:
    n = np.array([0.0, 0.0, 1.0])
    np.testing.assert_array_equal(m.faceforward(n, [0, 0, -1], n), n)
    np.testing.assert_array_equal(m.faceforward(n, [0, 0, 1], n), -n)
    np.testing.assert_array_equal(m.faceforward(n, [1, 0, 0], n), [0, 0, 0])  # sign(0) = 0
    i = np.array([[0, 0, -1.0], [0, 0, 1.0]])
    np.testing.assert_array_equal(m.faceforward(n, i, n), [n, -n])
    np.testing.assert_allclose(m.reflect([1.0, 0.0, -1.0], n), [1, 0, 1])
    np.testing.assert_allclose(m.refract([0, 0, -1.0], n, 1 / 1.5), [0, 0, -1])
    s = math.sin(math.radians(30))
    t = m.refract([s, 0, -math.cos(math.radians(30))], n, 1 / 1.5)
    assert t[0] == pytest.approx(s / 1.5)  # Snell
    assert m.length(t) == pytest.approx(1.0)
    np.testing.assert_array_equal(m.refract(m.normalize([1, 0, -0.1]), n, 1.5), [0, 0, 0])
    etas = np.array([1 / 1.5, 1.5])
    out = m.refract(np.array([[s, 0, -0.866], [0.995, 0, -0.0995]]), n, etas)
    assert out.shape == (2, 3) and np.all(out[1] == 0)


def test_fresnel() -> None:
    n = np.array([0.0, 0.0, 1.0])
    kr, kt, r, t = m.fresnel([0, 0, -1.0], n, 1 / 1.5)
    assert kr == pytest.approx(0.04)  # ((1.5-1)/(1.5+1))^2
    assert kt == pytest.approx(0.96 / 1.5**2)  # stdosl.h's (1 - Kr) eta^2
    np.testing.assert_allclose(r, [0, 0, 1])
    np.testing.assert_allclose(t, [0, 0, -1])
    kr, kt, r, t = m.fresnel(m.normalize([1, 0, -0.1]), n, 1.5)  # total internal reflection
    assert (kr, kt) == (1.0, 0.0) and np.all(t == 0)
    # 45 degrees into glass, by the s/p formulas
    ci = math.cos(math.pi / 4)
    ct = math.sqrt(1 - (math.sin(math.pi / 4) / 1.5) ** 2)
    rs = ((ci - 1.5 * ct) / (ci + 1.5 * ct)) ** 2
    rp = ((ct - 1.5 * ci) / (ct + 1.5 * ci)) ** 2
    kr, kt, _, _ = m.fresnel([ci, 0, -ci], n, 1 / 1.5)
    assert kr == pytest.approx(0.5 * (rs + rp)) and kt == pytest.approx((1 - kr) / 1.5**2)
    kr_v, kt_v, r_v, t_v = m.fresnel(np.array([[0, 0, -1.0], [ci, 0, -ci]]), n, 1 / 1.5)
    assert kr_v.shape == (2,) and t_v.shape == (2, 3)


def test_rotate_and_specularbrdf() -> None:
    np.testing.assert_allclose(m.rotate([1, 0, 0], math.pi / 2, [0, 0, 0], [0, 0, 1]),
                               [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(m.rotate([2, 0, 5], math.pi, [1, 0, 0], [1, 0, 1]), [0, 0, 5],
                               atol=1e-15)
    pts = np.array([[1.0, 0, 0], [0, 1.0, 0]])
    np.testing.assert_allclose(m.rotate(pts, np.array([math.pi / 2, math.pi]), [0, 0, 0],
                                        [0, 0, 2]), [[0, 1, 0], [0, -1, 0]], atol=1e-15)
    n = [0.0, 0.0, 1.0]
    assert m.specularbrdf([0, 0, 1.0], n, [0, 0, 1.0], 0.1) == 1.0
    h = m.normalize([1.0, 0.0, 1.0])
    assert m.specularbrdf([1, 0, 0], n, [0, 0, 1], 0.5) == pytest.approx(h[2] ** 2)
    assert m.specularbrdf([0, 0, -1.0], n, [1, 0, 0], 0.1) == 0.0  # N.H < 0
    assert m.specularbrdf([1, 0, 0], n, [0, 0, 1], 0.0) == 1.0  # 1/0 = 0, pow(x, 0) = 1


def test_colour_spaces() -> None:
    c = np.array([0.2, 0.5, 0.9])
    # by hand: max 0.9 (blue), min 0.2, delta 0.7: h = 4/6 + (r-g)/(6 delta)
    np.testing.assert_allclose(m.rgb_to_hsv(c), [4 / 6 - 0.3 / 4.2, 0.7 / 0.9, 0.9])
    np.testing.assert_allclose(m.rgb_to_hsl(c), [4 / 6 - 0.3 / 4.2, 0.7 / 0.9, 0.55])
    np.testing.assert_allclose(m.rgb_to_yiq(c), [0.4559, -0.3072, 0.0608], atol=1e-12)
    np.testing.assert_allclose(m.hsv_to_rgb([0.7, 0.5, 0.9]), [0.54, 0.45, 0.9])
    np.testing.assert_allclose(m.hsl_to_rgb([0.7, 0.5, 0.6]), [0.48, 0.4, 0.8])
    np.testing.assert_array_equal(m.rgb_to_hsv([0.3, 0.3, 0.3]), [0, 0, 0.3])
    np.testing.assert_array_equal(m.hsl_to_rgb([0.3, 1.0, 0.0]), [0, 0, 0])
    rng = np.random.default_rng(3)
    cols = rng.uniform(0, 1, (500, 3))
    for space in ("hsv", "hsl", "YIQ", "xyz", "XYZ", "xyY", "rgb"):
        back = m.ctransform(space, "rgb", m.ctransform("rgb", space, cols))
        np.testing.assert_allclose(back, cols, atol=1e-9, err_msg=space)
    # the Rec.709/D65 matrix: white maps to the D65 white point with Y = 1
    np.testing.assert_allclose(m.rgb_to_xyz([1, 1, 1]), [0.3127 / 0.329, 1, 0.3583 / 0.329])
    np.testing.assert_allclose(m.RGB_TO_XYZ[1], [0.2126, 0.7152, 0.0722], atol=1e-4)
    xyy = m.ctransform("rgb", "xyY", [1.0, 1.0, 1.0])
    np.testing.assert_allclose(xyy, [0.3127, 0.329, 1.0])
    np.testing.assert_array_equal(m.xyz_to_xyy([0.0, 0.0, 0.0]), [0, 0, 0])
    np.testing.assert_array_equal(m.xyy_to_xyz([0.3, 0.0, 0.5]), [0, 0, 0])
    # YIQ back to rgb by the exact inverse (the prelude's 7-digit one), not OSL's 4 digits
    np.testing.assert_allclose(m.yiq_to_rgb([0.3, 0.4, 0.5]),
                               [0.3 + 0.9556881 * 0.4 + 0.6198581 * 0.5,
                                0.3 - 0.2715818 * 0.4 - 0.6468738 * 0.5,
                                0.3 - 1.1081773 * 0.4 + 1.7050646 * 0.5], atol=1e-7)
    with pytest.raises(ValueError):
        m.ctransform("rgb", "lab", cols)


def test_matrices() -> None:
    rng = np.random.default_rng(5)
    mats = rng.normal(size=(50, 4, 4))
    np.testing.assert_allclose(m.matmul(mats, m.inverse(mats)), np.broadcast_to(np.eye(4),
                               (50, 4, 4)), atol=1e-9)
    np.testing.assert_allclose(m.determinant(mats), np.linalg.det(mats))
    np.testing.assert_allclose(m.mdiv(mats, mats), np.broadcast_to(np.eye(4), (50, 4, 4)),
                               atol=1e-9)
    sing = np.zeros((4, 4))
    np.testing.assert_array_equal(m.inverse(sing), np.eye(4))
    both = m.inverse(np.stack([sing, 2 * np.eye(4)]))
    np.testing.assert_array_equal(both, [np.eye(4), 0.5 * np.eye(4)])
    assert m.determinant(np.diag([1.0, 2.0, 3.0, 4.0])) == pytest.approx(24.0)
    t = m.translate(m.IDENTITY, [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(m.transform_point(t, [1.0, 1.0, 1.0]), [2, 3, 4])
    np.testing.assert_array_equal(m.transform_vector(t, [1.0, 1.0, 1.0]), [1, 1, 1])
    # translate(scale(I, 2), t): the translation applies first, then the scale
    ts = m.translate(m.scale(m.IDENTITY, [2.0, 2.0, 2.0]), [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(m.transform_point(ts, [0.0, 0.0, 0.0]), [2, 4, 6])
    r = m.rotate_matrix(m.IDENTITY, math.pi / 2, [0, 0, 1])
    np.testing.assert_allclose(m.transform_point(r, [1.0, 0, 0]), [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(m.transform_point(r, [1.0, 0, 0]),
                               m.rotate([1.0, 0, 0], math.pi / 2, [0, 0, 0], [0, 0, 1]))
    sc = m.scale(m.IDENTITY, [1.0, 2.0, 4.0])
    np.testing.assert_allclose(m.transform_normal(sc, [0, 1.0, 1.0]), [0, 0.5, 0.25])
    assert m.mcomp(t, 3, 1) == 2.0 and m.mcomp(t, 3.7, 9.0) == 1.0
    np.testing.assert_array_equal(m.setmcomp(m.IDENTITY, 0, 3, 5.0)[0], [1, 0, 0, 5])
    both = m.setmcomp(m.IDENTITY, np.array([0.0, 1.0]), 3, np.array([5.0, 6.0]))
    assert both.shape == (2, 4, 4) and both[0, 0, 3] == 5 and both[1, 1, 3] == 6
    assert both[0, 1, 3] == 0 and m.IDENTITY[0, 3] == 0
    pts = rng.normal(size=(10, 3))
    per_point = m.translate(m.IDENTITY, pts)
    np.testing.assert_allclose(m.transform_point(per_point, np.zeros(3)), pts)


def test_uniform_results_are_python_floats() -> None:
    for v in (m.sqrt(2.0), m.pow(2.0, 3.0), m.mod(3.0, 2.0), m.smoothstep(0, 1, 0.3),
              m.length([1, 2, 3]), m.spline(0.4, K6), m.determinant(np.eye(4)),
              m.filterstep(0.5, 0.4, fwidth=0.3)):
        assert isinstance(v, float)
    assert m.sqrt(np.array([4.0, 9.0])).shape == (2,)


# -- against Cycles ------------------------------------------------------------------------


def _noise_tests_module() -> ModuleType:
    """The Cycles render harness lives in test_reference_noise.py; load it by path."""
    path = Path(__file__).with_name("test_reference_noise.py")
    spec = importlib.util.spec_from_file_location("_rsl_bridge_render_harness", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


XS = [-3.0, -1.5, -1.0, -0.5, -0.25, 0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 2.5, 3.25, -2.5, 0.1]
YS = [2.0, 0.5, -3.0, 0.0, 1.0, -0.5, 3.0, 0.0, 2.5, -1.0, 0.25, 0.0, -2.0, 1.5, 0.3, 1.0]
MATRIX = "matrix(x, y, 0, 0,  0, 1, y, 0,  0.5, 0, 2, 0,  x, y, 1, 1)"  # det = 2x + y^2/2

Ref = Callable[[np.ndarray, np.ndarray], np.ndarray]

# (OSL expression giving a color, reference of (x, y), tolerance): one image row each;
# the tolerance is absolute, relative for values beyond 1 in magnitude
ROWS: list[tuple[str, Ref, float]] = []


def _row(osl: str, atol: float = 2e-6) -> Callable[[Ref], Ref]:
    def register(fn: Ref) -> Ref:
        ROWS.append((osl, fn, atol))
        return fn
    return register


def _c(*chans: object) -> np.ndarray:
    return np.stack(np.broadcast_arrays(*(np.asarray(c, dtype=np.float64) for c in chans)), -1)


def _ref_matrix(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    z, o = np.zeros_like(x), np.ones_like(x)
    rows = [[x, y, z, z], [z, o, y, z], [0.5 * o, z, 2 * o, z], [x, y, o, o]]
    return np.stack([np.stack(r, -1) for r in rows], -2)


_row("color(sqrt(x), inversesqrt(x), log(x))")(
    lambda x, y: _c(m.sqrt(x), m.inversesqrt(x), m.log(x)))
_row("color(acos(x * 0.4), asin(x * 0.4), atan2(x, y))", 6e-5)(
    lambda x, y: _c(m.acos(x * 0.4), m.asin(x * 0.4), m.atan(x, y)))
_row("color(pow(x, y), exp(x), log(x, 2.0))", 2e-5)(
    lambda x, y: _c(m.pow(x, y), m.exp(x), m.log(x, 2.0)))
_row("color(x / y, mod(x, y), sign(x))")(lambda x, y: _c(m.div(x, y), m.mod(x, y), m.sign(x)))
_row("color(round(x), step(y, x), smoothstep(-1.0, 1.5, x))")(
    lambda x, y: _c(m.round(x), m.step(y, x), m.smoothstep(-1.0, 1.5, x)))
_row("color(clamp(x, -1.0, 1.5), clamp(x, 1.0, -1.0), mix(x, y, 0.25))")(
    lambda x, y: _c(m.clamp(x, -1.0, 1.5), m.clamp(x, 1.0, -1.0), m.mix(x, y, 0.25)))
_row("color(smoothstep(y, y, x), mod(x, 0.0), 1.0 / x)")(
    lambda x, y: _c(m.smoothstep(y, y, x), m.mod(x, 0.0), m.div(1.0, x)))
_row("color(normalize(vector(x, y, 0)))")(
    lambda x, y: m.normalize(_c(x, y, 0 * x)))
_row("color(reflect(vector(x, y, 1), normalize(vector(y, 1, x))))")(
    lambda x, y: m.reflect(_c(x, y, 1 + 0 * x), m.normalize(_c(y, 1 + 0 * x, x))))
_row("color(refract(normalize(vector(x, y, -1)), vector(0, 0, 1), 0.5 + abs(y) * 0.4))")(
    lambda x, y: m.refract(m.normalize(_c(x, y, -1 + 0 * x)), [0, 0, 1], 0.5 + np.abs(y) * 0.4))
_row("color(Kr, Kt, T[2])")(lambda x, y: _c(*_fresnel_ref(x, y)))
_row("color(rotate(point(x, y, 1), x, point(0.5, 0, 0), point(1, y, 2)))")(
    lambda x, y: m.rotate(_c(x, y, 1 + 0 * x), x, [0.5, 0, 0], _c(1 + 0 * x, y, 2 + 0 * x)))
_row("color(distance(point(0, 0, 0), point(1, 2, 0), point(x, y, 0.5)),"
     " length(vector(x, y, 1)), dot(vector(x, y, 1), vector(y, 2, x)))")(
    lambda x, y: _c(m.ptlined([0, 0, 0], [1, 2, 0], _c(x, y, 0.5 + 0 * x)),
                    m.length(_c(x, y, 1 + 0 * x)), m.dot(_c(x, y, 1 + 0 * x), _c(y, 2 + 0 * x, x))))
_row('transformc("rgb", "hsv", color(abs(x) / 3.25, abs(y) / 3.0, 0.4))')(
    lambda x, y: m.rgb_to_hsv(_c(np.abs(x) / 3.25, np.abs(y) / 3.0, 0.4 + 0 * x)))
_row('transformc("rgb", "hsl", color(abs(x) / 3.25, abs(y) / 3.0, 0.4))')(
    lambda x, y: m.rgb_to_hsl(_c(np.abs(x) / 3.25, np.abs(y) / 3.0, 0.4 + 0 * x)))
_row('transformc("rgb", "YIQ", color(x, y, 0.4))')(lambda x, y: m.rgb_to_yiq(_c(x, y, 0.4 + 0 * x)))
_row('transformc("hsv", "rgb", color(x * 0.37, abs(y) / 3.0, 0.8))')(
    lambda x, y: m.hsv_to_rgb(_c(x * 0.37, np.abs(y) / 3.0, 0.8 + 0 * x)))
_row('transformc("hsl", "rgb", color(x * 0.37, abs(y) / 3.0, abs(x) / 3.25))')(
    lambda x, y: m.hsl_to_rgb(_c(x * 0.37, np.abs(y) / 3.0, np.abs(x) / 3.25)))
_row('color(spline("catmull-rom", (x + 3) / 6.25, k6), spline("bezier", (x + 3) / 6.25, k7),'
     ' spline("bspline", (x + 3) / 6.25, k5))')(
    lambda x, y: _c(m.spline((x + 3) / 6.25, K6), m.spline((x + 3) / 6.25, K6 + [1.0], "bezier"),
                    m.spline((x + 3) / 6.25, K6[:5], "bspline")))
_row('color(spline("hermite", (x + 3) / 6.25, k6), spline("linear", (x + 3) / 6.25, k5),'
     ' spline("constant", (x + 3) / 6.25, k6))')(
    lambda x, y: _c(m.spline((x + 3) / 6.25, K6, "hermite"),
                    m.spline((x + 3) / 6.25, K6[:5], "linear"),
                    m.spline((x + 3) / 6.25, K6, "constant")))
_row("color(p_inv)", 1e-5)(
    lambda x, y: m.transform_point(m.inverse(_ref_matrix(x, y)), [1.0, 2.0, 3.0]))
_row("color(determinant(M), p_div[0], p_rdiv[1])", 1e-5)(
    lambda x, y: _c(m.determinant(_ref_matrix(x, y)),
                    m.transform_point(m.mdiv(_ref_matrix(x, y), 2 * np.eye(4)), [1, 2, 3])[..., 0],
                    m.transform_point(m.mdiv(np.diag([1.0, 2.0, 1.0, 1.0]), _ref_matrix(x, y)),
                                      [1, 2, 3])[..., 1]))
XYZ_ROW = len(ROWS)
_row('transformc("rgb", "XYZ", color(abs(x) / 3.25, abs(y) / 3.0, 0.4))', 1e-3)(
    lambda x, y: m.rgb_to_xyz(_c(np.abs(x) / 3.25, np.abs(y) / 3.0, 0.4 + 0 * x)))


def _fresnel_ref(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, ...]:
    i = m.normalize(_c(x, y, -1 + 0 * x))
    eta = 0.5 + np.abs(y) * 0.4
    kr, kt, _, t = m.fresnel(i, [0, 0, 1], eta)
    return kr, kt, t[..., 2]


def _mathlib_shader(width: int, height: int) -> str:
    arr = ", ".join
    body = "\n".join(
        f"    {'if' if r == 0 else 'else if'} (row == {r}) c = {osl};"
        for r, (osl, _, _) in enumerate(ROWS))
    return f"""
shader math_probe(output closure color Cout = 0)
{{
    float xs[{len(XS)}] = {{{arr(map(str, XS))}}};
    float ys[{len(YS)}] = {{{arr(map(str, YS))}}};
    float k6[6] = {{{arr(map(str, K6))}}};
    float k7[7] = {{{arr(map(str, K6 + [1.0]))}}};
    float k5[5] = {{{arr(map(str, K6[:5]))}}};
    int col = (int) floor(P[0] + {width / 2});
    int row = (int) floor({height / 2} - P[1]);
    float x = xs[col];
    float y = ys[col];
    float Kr, Kt;
    vector R, T;
    float eta = 0.5 + abs(y) * 0.4;
    fresnel(normalize(vector(x, y, -1)), normal(0, 0, 1), eta, Kr, Kt, R, T);
    matrix M = {MATRIX};
    point p_inv = transform(1.0 / M, point(1, 2, 3));
    point p_div = transform(M / matrix(2), point(1, 2, 3));
    point p_rdiv = transform(matrix(1, 0, 0, 0, 0, 2, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1) / M,
                             point(1, 2, 3));
    color c = 0;
{body}
    Cout = emission() * c;
}}
"""


@pytest.mark.bpy
@pytest.mark.skipif(importlib.util.find_spec("bpy") is None, reason="needs the bpy module")
def test_math_agrees_with_cycles_osl(tmp_path: Path) -> None:
    harness = _noise_tests_module()
    width, height = len(XS), len(ROWS)
    img = harness.render_osl(_mathlib_shader(width, height), width, height, tmp_path)
    x = np.float32(XS).astype(np.float64)
    y = np.float32(YS).astype(np.float64)
    worst = []
    for r, (osl, ref_fn, atol) in enumerate(ROWS):
        ref = np.asarray(ref_fn(x, y), dtype=np.float64)
        got = img[r].astype(np.float64)
        err = np.abs(got - ref) / np.maximum(1.0, np.abs(ref))  # relative beyond |v| = 1
        worst.append(float(err.max()))
        assert err.max() <= atol, f"row {r} {osl}: max error {err.max():.3g}\n{got}\n{ref}"
    print("max error per row:", np.array2string(np.array(worst), precision=1))
    # Cycles' "XYZ" follows Blender's OCIO config, close to but not the Rec.709/D65 matrix
    assert worst[XYZ_ROW] > 1e-5


@pytest.mark.parametrize("shape", [(3,), (7, 3), (4, 5, 3), (6, 4)])
@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_sum3_is_numpys_sum_bit_for_bit(shape: tuple, dtype: type) -> None:
    # the fast sum of triples adds in numpy's order: the same bits, signed zeros
    # (three -0.0 sum to +0.0 in numpy), cancellation, inf and NaN included
    rng = np.random.default_rng(len(shape))
    x = (rng.standard_normal(shape) * 10.0 ** rng.integers(-8, 9, shape)).astype(dtype)
    x.reshape(-1, shape[-1])[0] = -0.0
    if shape[-1] == 3 and len(shape) > 1:
        x.reshape(-1, 3)[1:4] = [[1.0, 1e16, -1e16], [np.inf, 1.0, -np.inf], [np.nan, 0, 1]]
    with np.errstate(invalid="ignore"):
        want = np.sum(x, axis=-1)
        got = m._sum3(x)
        kept = m._sum3(x, keepdims=True)
        want_kept = np.sum(x, axis=-1, keepdims=True)
    assert got.dtype == want.dtype and got.shape == want.shape
    assert np.array_equal(got, want, equal_nan=True)
    assert np.array_equal(np.signbit(got), np.signbit(want))
    assert np.array_equal(kept, want_kept, equal_nan=True)


@pytest.mark.parametrize(("e0", "e1"), [(0.3, 0.7), (0.7, 0.3), (0.5, 0.5), (0.0, 1.0),
                                        (-math.inf, 1.0)])
def test_smoothstep_with_uniform_edges_is_the_general_formula(e0: float, e1: float) -> None:
    # the uniform-edge path gives the bits of the per-lane one (edges as arrays)
    x = np.random.default_rng(3).uniform(-1.0, 2.0, 200)
    x[:4] = [np.nan, np.inf, -np.inf, 0.5]
    with np.errstate(all="ignore"):
        fast = m.smoothstep(e0, e1, x)
        general = m.smoothstep(np.full_like(x, e0), np.full_like(x, e1), x)
    assert np.array_equal(fast, general, equal_nan=True)
