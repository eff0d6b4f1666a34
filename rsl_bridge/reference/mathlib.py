"""The pure-math RSL built-ins (RISpec 3.2 chapter 15) in numpy, one lane per point.

Values: a float is a Python float (uniform) or an ``(N,)`` array (varying); a triple is
``(3,)`` or ``(N, 3)``; a matrix ``(4, 4)`` or ``(N, 4, 4)``. Arguments broadcast.
Float-valued results that come out 0-d are returned as Python floats. Functions whose
RSL signature fixes which arguments are floats and which are triples (``refract``'s
``eta``, ``setxcomp``'s value, ...) line the float up with the triple's lanes
themselves; the type-generic ``mix`` and ``spline`` take ``triple=True`` for triples.
Matrices use RenderMan's (and OSL's) row-vector convention: ``p' = (p, 1) M``, the
translation in row 3.

Domain choices (``SEMANTICS`` holds these one-liners; the OSL prelude must implement
the same). They follow what Cycles 5.0's OSL computes, measured on this machine
(``tests/test_reference_mathlib.py`` renders them), except where RISpec 3.2 or the seed
shaders define the RSL function differently (marked *RSL*):

| name | semantics |
|---|---|
| ``div`` | ``a / b``, 0 where ``b == 0`` (OSL's safe division, floats and per component) |
| ``mod`` | ``a - b * floor(a / b)`` with that division, so ``mod(a, 0) = a`` |
| ``sqrt`` | 0 for ``x <= 0``; ``inversesqrt`` likewise 0 for ``x <= 0`` |
| ``log`` | ``ln(max(x, FLT_MIN))``: ``log(0) = log(-1) = -87.33655``; ``log(x, b) = log(x) / log(b)`` |
| ``exp`` | ``e^x`` clamped to ``[2^-126, 2^126]`` (Cycles' fast exp: ``exp(100) = 8.5e37``) |
| ``pow`` | ``pow(x, 0) = 1``; ``pow(0, y) = 0`` for any other ``y`` (also ``y < 0``); ``x < 0`` with non-integer ``y`` gives 0; ``x < 0`` with integer ``y`` keeps the sign of ``(-1)^y``; ``abs(result)`` clamped to ``[2^-126, 2^126]`` |
| ``acos``, ``asin`` | argument clamped to ``[-1, 1]`` |
| ``atan`` | ``atan(y)`` or ``atan(y, x)`` = ``atan2``; ``atan(0, 0) = 0`` |
| ``sign`` | -1, 0, 1 (``sign(0) = 0``) |
| ``round`` | half away from zero (C ``roundf``): ``round(-2.5) = -3`` |
| ``step`` | 0 if ``x < edge`` else 1 (``step(e, e) = 1``) |
| ``smoothstep`` | 0 if ``x < e0``, 1 if ``x >= e1``, else ``3t^2 - 2t^3`` with ``t = (x-e0)/(e1-e0)`` |
| ``clamp`` | ``max(min(x, hi), lo)``: ``lo`` wins when ``lo > hi`` (OSL's order) |
| ``mix`` | ``x (1 - a) + y a`` |
| ``normalize`` | ``v / length(v)``; the zero vector stays the zero vector |
| ``faceforward`` | *RSL* (the seed): ``sign(-I . Nref) * N``, so the ZERO vector where ``I . Nref == 0`` (OSL's built-in returns ``N`` there) |
| ``fresnel`` | stdosl.h's: ``Kr`` the unpolarised dielectric reflectance, ``Kt = (1 - Kr) eta^2`` (radiance scaling, not ``1 - Kr``); total internal reflection: ``Kr = 1, Kt = 0, T = 0`` |
| ``filterstep`` | box filter of full width ``w`` (the prelude's ``rsl_filterstep``); ``w = 0`` is ``step`` |
| ``xyz`` | CIE XYZ from linear Rec.709/sRGB primaries with a D65 white (``RGB_TO_XYZ``) |
| ``inverse`` | a singular matrix inverts to the identity (Imath, as OSL does) |

Cycles' OSL uses fast approximations for transcendental functions; measured against the
exact float64 values computed here: ``exp``/``pow`` within 5e-6 relative, ``acos``/
``asin`` within 5e-5 absolute (OIIO ``fast_acos``), ``log`` within 1e-7. These are below
the render-comparison tolerances (0.004) and are not emulated. Cycles'
``transformc("XYZ", c)`` follows Blender's OCIO config and differs from ``RGB_TO_XYZ`` by
up to 3e-4, so the OSL prelude applies this matrix explicitly (``rsl_ctransform``)
rather than calling transformc for "xyz"/"xyY"; rgb to hsv, hsl and YIQ agree with
transformc to float precision, and YIQ back to rgb uses the exact inverse matrix (as the
prelude does; OSL's 4-digit inverse differs by 1e-4). The prelude also writes
``faceforward`` itself (OSL's built-in differs at grazing); ``fresnel``, ``spline``,
``ptlined``, ``rotate`` and matrix division are OSL's own and agree with this module
(``osl_templates/rsl_prelude.osl.h``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .lanes import binary

Array = NDArray[np.float64]
Result = float | Array

FLT_MIN = float(np.finfo(np.float32).tiny)  # 2^-126
LOG_FLT_MIN = float(np.log(FLT_MIN))  # -87.33654475...
_EXP2_LIMIT = 126.0

SEMANTICS: dict[str, str] = {
    "div": "a / b, and 0 where b == 0 (floats and per component)",
    "mod": "a - b*floor(a/b) with the safe division, so mod(a, 0) = a",
    "sqrt": "sqrt(x); 0 for x <= 0",
    "inversesqrt": "1/sqrt(x); 0 for x <= 0",
    "log": "ln(max(x, FLT_MIN)): -87.33655 for x <= 0; log(x, b) = log(x)/log(b)",
    "exp": "e^x clamped to [2^-126, 2^126]",
    "pow": "pow(x,0)=1; pow(0,y)=0; x<0 with non-integer y -> 0; |result| in [2^-126, 2^126]",
    "acos": "acos(clamp(x, -1, 1))",
    "asin": "asin(clamp(x, -1, 1))",
    "atan": "atan(y) or atan2(y, x); atan(0, 0) = 0",
    "sign": "-1, 0 or 1; sign(0) = 0",
    "round": "round half away from zero: round(-2.5) = -3",
    "step": "0 if x < edge else 1; step(e, e) = 1",
    "smoothstep": "0 if x < e0, 1 if x >= e1, else 3t^2-2t^3 with t = (x-e0)/(e1-e0)",
    "clamp": "max(min(x, hi), lo): lo wins when lo > hi",
    "mix": "x*(1-a) + y*a",
    "filterstep": "fraction of a filter kernel of full width w (centred on s) above edge; "
                  "w = |s2-s1| or the given filter width, times 'width'; w = 0 is step; "
                  "box filter (the prelude's; triangle, catmull-rom, gaussian on request); "
                  "clamped to [0,1]",
    "spline": "OSL's spline: x clamped to [0,1]; bases catmull-rom (default), bezier, "
              "bspline (= b-spline), hermite, linear, constant, unknown = linear; "
              "nsegs = (nknots-4)/step + 1",
    "length": "sqrt(v.v)",
    "distance": "length(b - a)",
    "normalize": "v/length(v); the zero vector stays zero",
    "ptlined": "distance from Q to the segment P0-P1; P0 == P1 gives distance(Q, P0)",
    "faceforward": "sign(-I.Nref)*N with sign(0) = 0: the zero vector where I.Nref == 0",
    "reflect": "I - 2*(N.I)*N (no normalisation)",
    "refract": "eta*I - (eta*c + sqrt(k))*N, c = I.N, k = 1-eta^2(1-c^2); zero vector if k < 0",
    "fresnel": "stdosl.h's: Kr unpolarised dielectric, Kt = (1-Kr)*eta^2, R = reflect, "
               "T = refract; total internal reflection: Kr=1, Kt=0, T=0",
    "rotate": "rotate point Q by angle (radians) about the axis P1->P2, right-handed "
              "(stdosl.h's rotate)",
    "specularbrdf": "pow(max(0, N.normalize(L+V)), 1/roughness) with the pow and division "
                    "rules; roughness = 0 gives 1",
    "ctransform": "colour conversion through linear rgb: rgb, hsv, hsl, YIQ, xyz, xyY",
    "xyz": "CIE XYZ from linear Rec.709/sRGB primaries, D65 white (RGB_TO_XYZ)",
    "xyY": "x = X/(X+Y+Z), y = Y/(X+Y+Z) (0 when X+Y+Z < 1e-6); back: black when y == 0",
    "hsv": "Foley & van Dam; h in [0,1); s = delta/max (0 when max == 0); h mod 1 back",
    "hsl": "Foley & van Dam via hsv; s = 0 for achromatic colours",
    "YIQ": "NTSC matrix (OSL's): Y = .299R + .587G + .114B; back by its exact inverse",
    "inverse": "matrix inverse; a singular matrix gives the identity",
    "determinant": "4x4 determinant",
    "mdiv": "m1 / m2 = m1 * inverse(m2)",
    "translate": "translate(m, t) = T(t) * m (the translation applies first, as RiTranslate)",
    "rotate_matrix": "rotate(m, angle, axis) = R * m, R as in rotate() (radians)",
    "scale": "scale(m, s) = S(s) * m",
    "comp": "comp/setcomp: float index truncated, clamped to 0..2 (matrix 0..3); setcomp, "
            "setxcomp.. return the new value (RSL's output argument)",
}


def _sum3(x: Array, keepdims: bool = False) -> Array:
    """``np.sum(x, axis=-1)`` of triples, bit for bit (numpy adds the three in order to
    +0.0; the final ``+ 0.0`` makes a sum of three -0.0 +0.0 as numpy's is), without
    numpy's reduction loop over an axis of 3 (about 10x slower on (n, 3))."""
    if x.shape[-1:] != (3,):
        return np.sum(x, axis=-1, keepdims=keepdims)
    out = x[..., 0] + x[..., 1]
    out += x[..., 2]
    out += x.dtype.type(0.0)
    return out[..., None] if keepdims else out


def _a(x: ArrayLike) -> Array:
    return np.asarray(x, dtype=np.float64)


def _out(x: Array) -> Result:
    return float(x) if np.ndim(x) == 0 else x


def _fl(x: ArrayLike) -> Array:
    """A float argument lined up with triples: (N,) -> (N, 1); uniform stays 0-d."""
    a = _a(x)
    return a[..., None] if a.ndim else a


# -- scalar math ---------------------------------------------------------------------------


def div(a: ArrayLike, b: ArrayLike) -> Result:
    """Safe division: ``a / b``, 0 where ``b == 0``."""
    a_, b_ = np.broadcast_arrays(_a(a), _a(b))
    out = np.zeros(a_.shape)
    np.divide(a_, b_, out=out, where=b_ != 0)
    return _out(out)


def mod(a: ArrayLike, b: ArrayLike) -> Result:
    """RSL ``mod``: ``a - b * floor(a / b)``; ``mod(a, 0) = a``."""
    return _out(_a(a) - _a(b) * np.floor(_a(div(a, b))))


def sqrt(x: ArrayLike) -> Result:
    xa = _a(x)
    return _out(np.sqrt(np.maximum(xa, 0.0)))


def inversesqrt(x: ArrayLike) -> Result:
    xa = _a(x)
    return _out(np.where(xa > 0, 1.0 / np.sqrt(np.where(xa > 0, xa, 1.0)), 0.0))


def log(x: ArrayLike, base: ArrayLike | None = None) -> Result:
    """``ln(max(x, FLT_MIN))``; with ``base``: ``log(x) / log(base)`` (safe division)."""
    lx = np.log(np.maximum(_a(x), FLT_MIN))
    if base is None:
        return _out(lx)
    return div(lx, np.log(np.maximum(_a(base), FLT_MIN)))


def exp(x: ArrayLike) -> Result:
    lim = _EXP2_LIMIT * np.log(2.0)
    return _out(np.exp(np.clip(_a(x), -lim, lim)))


def pow(x: ArrayLike, y: ArrayLike) -> Result:
    """OSL's safe pow (see the module table)."""
    xa, ya = np.broadcast_arrays(_a(x), _a(y))
    ax = np.abs(xa)
    integer = ya == np.floor(ya)
    odd = integer & (np.mod(ya, 2.0) == 1.0)
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        e = np.clip(ya * np.log2(np.where(ax > 0, ax, 1.0)), -_EXP2_LIMIT, _EXP2_LIMIT)
        mag = np.exp2(e)
    r = np.where((xa < 0) & odd, -mag, mag)
    r = np.where((xa < 0) & ~integer, 0.0, r)
    r = np.where(ya == 1.0, xa, r)
    r = np.where(xa == 0, 0.0, r)
    r = np.where(ya == 0, 1.0, r)
    return _out(r)


def acos(x: ArrayLike) -> Result:
    return _out(np.arccos(np.clip(_a(x), -1.0, 1.0)))


def asin(x: ArrayLike) -> Result:
    return _out(np.arcsin(np.clip(_a(x), -1.0, 1.0)))


def atan(y: ArrayLike, x: ArrayLike | None = None) -> Result:
    return _out(np.arctan(_a(y)) if x is None else np.arctan2(_a(y), _a(x)))


def sign(x: ArrayLike) -> Result:
    return _out(np.sign(_a(x)) + 0.0)


def round(x: ArrayLike) -> Result:
    """Half away from zero, exactly (no ``floor(x + 0.5)`` rounding error)."""
    xa = _a(x)
    ax = np.abs(xa)
    r = np.floor(ax)
    r = r + (ax - r >= 0.5)
    return _out(np.copysign(r, xa) + 0.0)


def step(edge: ArrayLike, x: ArrayLike) -> Result:
    return _out(np.where(_a(x) < _a(edge), 0.0, 1.0))


def smoothstep(e0: ArrayLike, e1: ArrayLike, x: ArrayLike) -> Result:
    if isinstance(e0, float | int) and isinstance(e1, float | int):
        return _smoothstep_uniform(float(e0), float(e1), _a(x))
    e0a, e1a, xa = np.broadcast_arrays(_a(e0), _a(e1), _a(x))
    t = _a(div(xa - e0a, e1a - e0a))
    mid = (3.0 - 2.0 * t) * t * t
    return _out(np.where(xa < e0a, 0.0, np.where(xa >= e1a, 1.0, mid)))


def _smoothstep_uniform(e0: float, e1: float, x: Array) -> Result:
    """smoothstep with uniform edges: the same operations on the lanes of ``x`` alone
    (``div`` by a uniform non-zero width is a plain division; a zero width gives 0)."""
    width = e1 - e0
    t = (x - e0) / width if width != 0 else np.zeros(x.shape)
    mid = (3.0 - 2.0 * t) * t * t
    return _out(np.where(x < e0, 0.0, np.where(x >= e1, 1.0, mid)))


def clamp(x: ArrayLike, lo: ArrayLike, hi: ArrayLike) -> Result:
    return _out(np.maximum(np.minimum(_a(x), _a(hi)), _a(lo)))


def mix(x: ArrayLike, y: ArrayLike, a: ArrayLike, *, triple: bool = False) -> Result:
    """``x (1 - a) + y a``; ``triple=True``: x, y triples and ``a`` a float."""
    aa = _fl(a) if triple else _a(a)
    return _out(_a(x) * (1.0 - aa) + _a(y) * aa)


_FILTERS = ("box", "triangle", "catmull-rom", "gaussian")
_SQRT2 = np.sqrt(2.0)


def _erf(x: ArrayLike) -> Array:
    """erf, vectorised (Abramowitz & Stegun 7.1.26, |error| < 1.5e-7)."""
    xa = _a(x)
    ax = np.abs(xa)
    t = 1.0 / (1.0 + 0.3275911 * ax)
    poly = t * (0.254829592 + t * (-0.284496736 + t * (1.421413741
                + t * (-1.453152027 + t * 1.061405429))))
    return np.copysign(1.0 - poly * np.exp(-ax * ax), xa)


def _kernel_cdf(u: Array, filt: str) -> Array:
    """CDF of a filter kernel of unit full width centred on 0, at ``u``."""
    if filt == "box":
        return np.clip(u + 0.5, 0.0, 1.0)
    if filt == "triangle":
        v = np.clip(u, -0.5, 0.5)
        return np.where(v <= 0, 2.0 * (v + 0.5) ** 2, 1.0 - 2.0 * (0.5 - v) ** 2)
    if filt == "gaussian":
        # RenderMan's gaussian exp(-2 x^2) on its support x in [-1, 1] (x = 2u)
        v = 2.0 * np.clip(u, -0.5, 0.5)
        e1 = _erf(_SQRT2)
        return (_erf(_SQRT2 * v) + e1) / (2.0 * e1)
    # catmull-rom (Keys, a = -1/2) on its support x in [-2, 2] (x = 4u); integral is 1
    x = 4.0 * np.clip(u, -0.5, 0.5)
    ax = np.abs(x)

    def inner(t: Array) -> Array:  # integral_0^t of 1.5 t^3 - 2.5 t^2 + 1
        return 0.375 * t**4 - 2.5 / 3.0 * t**3 + t

    def outer(t: Array) -> Array:  # integral_0^t of -0.5 t^3 + 2.5 t^2 - 4 t + 2
        return -0.125 * t**4 + 2.5 / 3.0 * t**3 - 2.0 * t**2 + 2.0 * t

    half = np.where(ax < 1.0, inner(ax), inner(np.ones_like(ax)) + outer(ax) - outer(np.ones_like(ax)))
    return 0.5 + np.sign(x) * half


def filterstep(
    edge: ArrayLike,
    s1: ArrayLike,
    s2: ArrayLike | None = None,
    *,
    fwidth: ArrayLike = 0.0,
    filter: str = "box",
    width: ArrayLike = 1.0,
) -> Result:
    """RSL ``filterstep``: ``step(edge, s)`` filtered over a kernel of full width ``w``.

    Three-argument form (``s2`` given): the kernel spans ``[s1, s2]``. Two-argument form:
    centred on ``s1`` with ``w = fwidth`` (the evaluator's filter width of ``s1``, from
    its derivatives). ``width`` multiplies ``w`` (RSL's "width" parameter). The kernel's
    whole support is ``w`` for every filter (box, triangle, catmull-rom, gaussian, as
    RiPixelFilter's widths); ``w = 0`` gives ``step(edge, s1)``. The result is clamped
    to [0, 1] (catmull-rom's negative lobes would over- and undershoot by 1/24).
    The default is the box filter, the project's choice that the OSL prelude's
    ``rsl_filterstep`` implements (RISpec names catmull-rom as the default; the other
    kernels are here for comparison and are not in the prelude).
    """
    if filter not in _FILTERS:
        raise ValueError(f"unknown filter {filter!r}; expected one of {_FILTERS}")
    if s2 is None:
        centre, w = _a(s1), np.abs(_a(fwidth))
    else:
        centre, w = 0.5 * (_a(s1) + _a(s2)), np.abs(_a(s2) - _a(s1))
    w = w * _a(width)
    centre, w, e = np.broadcast_arrays(centre, w, _a(edge))
    u = _a(div(centre - e, w))
    filtered = np.clip(_kernel_cdf(u, filter), 0.0, 1.0)  # catmull-rom rings by 4%
    return _out(np.where(w > 0, filtered, np.where(centre < e, 0.0, 1.0)))


# -- splines -------------------------------------------------------------------------------

_BASES: dict[str, tuple[int, NDArray[np.float64]]] = {
    "catmull-rom": (1, np.array([[-1, 3, -3, 1], [2, -5, 4, -1], [-1, 0, 1, 0], [0, 2, 0, 0]]) / 2.0),
    "bezier": (3, np.array([[-1, 3, -3, 1], [3, -6, 3, 0], [-3, 3, 0, 0], [1, 0, 0, 0]], float)),
    "bspline": (1, np.array([[-1, 3, -3, 1], [3, -6, 3, 0], [-3, 0, 3, 0], [1, 4, 1, 0]]) / 6.0),
    "hermite": (2, np.array([[2, 1, -2, 1], [-3, -2, 3, -1], [0, 1, 0, 0], [1, 0, 0, 0]], float)),
    "linear": (1, np.array([[0, 0, 0, 0], [0, 0, 0, 0], [0, -1, 1, 0], [0, 1, 0, 0]], float)),
    "constant": (1, np.zeros((4, 4))),
}


def spline(
    x: ArrayLike,
    knots: Sequence[ArrayLike] | ArrayLike,
    basis: str = "catmull-rom",
    *,
    triple: bool = False,
) -> Result:
    """RSL/OSL ``spline(basis, x, knots)``; knots on axis 0 (a sequence or an array).

    As OSL's ``splineimpl.h``: ``x`` is clamped to [0, 1] and scaled by the number of
    segments ``(nknots - 4) / step + 1`` (step 1 for catmull-rom, bspline, linear,
    constant; 2 for hermite (knots P0 T0 P1 T1 ...); 3 for bezier); each segment uses 4
    knots from ``segment * step``. ``linear`` interpolates knots 1..n-2 (the first and
    last are ignored, as for catmull-rom); ``constant`` returns knot ``segment + 1``.
    RiBasis' name ``"b-spline"`` means ``"bspline"``; any other unknown name is
    ``"linear"``, as in OSL. ``triple=True``: each knot is a triple. Fewer than 4 knots
    raise ``ValueError``.
    """
    basis = "bspline" if basis == "b-spline" else basis
    if basis not in _BASES:  # OSL (and so the prelude's rsl_spline) falls back to linear
        basis = "linear"
    step_, mat = _BASES[basis]
    seq = [_a(k) for k in knots] if not isinstance(knots, np.ndarray) else list(_a(knots))
    nknots = len(seq)
    nsegs = (nknots - 4) // step_ + 1 if nknots >= 4 else 0
    if nsegs < 1:
        raise ValueError(f"the {basis} basis needs at least 4 knots, not {nknots}")
    xa = _a(x)
    kshape = np.broadcast_shapes(*(k.shape for k in seq))
    lanes = np.broadcast_shapes(xa.shape, kshape[:-1] if triple else kshape)
    full = lanes + ((3,) if triple else ())
    kn = np.stack([np.broadcast_to(k, full) for k in seq])  # (K, *lanes[, 3])
    xs = np.broadcast_to(np.clip(xa, 0.0, 1.0) * nsegs, lanes)
    seg = np.clip(np.floor(xs).astype(np.int64), 0, nsegs - 1)
    t = xs - seg

    def knot(i: NDArray[np.int64]) -> Array:
        idx = i[None, ..., None] if triple else i[None, ...]
        idx = np.broadcast_to(idx, (1,) + full)
        return np.take_along_axis(kn, idx, axis=0)[0]

    if basis == "constant":
        return _out(knot(seg + 1))
    p = [knot(seg * step_ + k) for k in range(4)]
    tk = [sum(mat[r, c] * p[c] for c in range(4)) for r in range(4)]
    tt = t[..., None] if triple else t
    return _out(((tk[0] * tt + tk[1]) * tt + tk[2]) * tt + tk[3])


# -- triples -------------------------------------------------------------------------------


def dot(a: ArrayLike, b: ArrayLike) -> Result:
    return _out(_sum3(_a(a) * _a(b)))


def cross(a: ArrayLike, b: ArrayLike) -> Array:
    return np.cross(_a(a), _a(b))


def length(v: ArrayLike) -> Result:
    return _out(np.sqrt(_sum3(_a(v) ** 2)))


def distance(a: ArrayLike, b: ArrayLike) -> Result:
    return length(binary(np.subtract, _a(b), _a(a)))


def normalize(v: ArrayLike) -> Array:
    va = _a(v)
    n = np.sqrt(_sum3(va * va, keepdims=True))
    return np.where(n > 0, va / np.where(n > 0, n, 1.0), 0.0)


def ptlined(p0: ArrayLike, p1: ArrayLike, q: ArrayLike) -> Result:
    """Distance from ``q`` to the segment ``p0``-``p1`` (RSL ``ptlined``)."""
    a, b, qa = _a(p0), _a(p1), _a(q)
    d = b - a
    dd = _sum3(d * d)
    t = np.clip(_a(div(_sum3(binary(np.multiply, binary(np.subtract, qa, a), d)), dd)),
                0.0, 1.0)
    return distance(qa, binary(np.add, a, binary(np.multiply, t[..., None], d)))


def faceforward(n: ArrayLike, i: ArrayLike, nref: ArrayLike) -> Array:
    """RSL (the seed): ``sign(-I . Nref) * N``; the zero vector where ``I . Nref == 0``."""
    return np.sign(-_sum3(_a(i) * _a(nref)))[..., None] * _a(n) + 0.0


def reflect(i: ArrayLike, n: ArrayLike) -> Array:
    ia, na = _a(i), _a(n)
    return ia - 2.0 * _sum3(na * ia, keepdims=True) * na


def refract(i: ArrayLike, n: ArrayLike, eta: ArrayLike) -> Array:
    ia, na, e = _a(i), _a(n), _fl(eta)
    c = _sum3(ia * na, keepdims=True)
    k = 1.0 - e * e * (1.0 - c * c)
    t = e * ia - (e * c + np.sqrt(np.maximum(k, 0.0))) * na
    return np.where(k < 0, 0.0, t)


def fresnel(
    i: ArrayLike, n: ArrayLike, eta: ArrayLike
) -> tuple[Result, Result, Array, Array]:
    """RSL ``fresnel(I, N, eta, Kr, Kt, R, T)``: returns ``(Kr, Kt, R, T)``.

    ``Kr`` as stdosl.h computes it (unpolarised dielectric Fresnel with ``c = |I.N|``,
    ``g^2 = 1/eta^2 - 1 + c^2``); ``Kt = (1 - Kr) eta^2`` (also stdosl.h's: the
    radiance compression across the interface); ``R = reflect(I, N)``;
    ``T = refract(I, N, eta)``. ``I`` and ``N`` are used as given (pass unit vectors).
    """
    ia, na = _a(i), _a(n)
    e = _a(eta)
    c = np.abs(_sum3(ia * na))
    c, e = np.broadcast_arrays(c, e)
    g2 = _a(div(1.0, e * e)) - 1.0 + c * c
    tir = g2 < 0
    g = np.sqrt(np.maximum(g2, 0.0))
    beta = g - c
    f = _a(div(c * (g + c) - 1.0, c * beta + 1.0))
    f = 0.5 * (1.0 + f * f) * _a(div(beta, g + c)) ** 2
    kr = np.where(tir, 1.0, f)
    kt = (1.0 - kr) * e * e
    t = refract(ia, na, e)
    t = np.where(tir[..., None], 0.0, t)
    return _out(kr), _out(kt), reflect(ia, na), t


def _rotation(angle: ArrayLike, axis: ArrayLike) -> Array:
    """3x3 rotation (row vectors) by ``angle`` about the unit ``axis``, as stdosl.h."""
    ax = normalize(axis)
    x, y, z = ax[..., 0], ax[..., 1], ax[..., 2]
    ang = _a(angle)
    c, s = np.cos(ang), np.sin(ang)
    c1 = 1.0 - c
    rows = [
        [x * x + (1.0 - x * x) * c, x * y * c1 + z * s, x * z * c1 - y * s],
        [x * y * c1 - z * s, y * y + (1.0 - y * y) * c, y * z * c1 + x * s],
        [x * z * c1 + y * s, y * z * c1 - x * s, z * z + (1.0 - z * z) * c],
    ]
    shape = np.broadcast_shapes(*(np.shape(e) for row in rows for e in row))
    return np.stack([np.stack([np.broadcast_to(e, shape) for e in row], -1) for row in rows], -2)


def rotate(q: ArrayLike, angle: ArrayLike, p1: ArrayLike, p2: ArrayLike) -> Array:
    """Rotate point ``q`` by ``angle`` radians about the axis from ``p1`` to ``p2``."""
    a = _a(p1)
    r = _rotation(angle, _a(p2) - a)
    return np.einsum("...i,...ij->...j", _a(q) - a, r) + a


def specularbrdf(
    light: ArrayLike, n: ArrayLike, v: ArrayLike, roughness: ArrayLike
) -> Result:
    """The seed's ``specularbrdf``: ``pow(max(0, N . normalize(L + V)), 1 / roughness)``.

    Colour-valued in RSL with three equal channels; returned as a float per point.
    """
    h = normalize(_a(light) + _a(v))
    return pow(np.maximum(0.0, _sum3(_a(n) * h)), div(1.0, roughness))


def _index(i: ArrayLike, n: int) -> NDArray[np.int64]:
    """RSL float indices: truncated, then clamped to [0, n) (as the OSL prelude does)."""
    return np.clip(np.trunc(_a(i)), 0, n - 1).astype(np.int64)


def _get(flat: Array, idx: NDArray[np.int64]) -> Result:
    """``flat[..., idx]`` per lane (``flat`` has the components on its last axis)."""
    shape = np.broadcast_shapes(flat.shape[:-1], idx.shape)
    src = np.broadcast_to(flat, shape + flat.shape[-1:])
    return _out(np.take_along_axis(src, np.broadcast_to(idx, shape)[..., None], -1)[..., 0])


def _set(flat: Array, idx: NDArray[np.int64], x: ArrayLike) -> Array:
    xa = _a(x)
    shape = np.broadcast_shapes(flat.shape[:-1], idx.shape, xa.shape)
    out = np.array(np.broadcast_to(flat, shape + flat.shape[-1:]))
    np.put_along_axis(out, np.broadcast_to(idx, shape)[..., None],
                      np.broadcast_to(xa, shape)[..., None], -1)
    return out


def comp(v: ArrayLike, index: ArrayLike) -> Result:
    """RSL ``comp(v, i)``: ``i`` (float, may vary) truncated and clamped to 0..2."""
    return _get(_a(v), _index(index, 3))


def xcomp(v: ArrayLike) -> Result:
    return comp(v, 0)


def ycomp(v: ArrayLike) -> Result:
    return comp(v, 1)


def zcomp(v: ArrayLike) -> Result:
    return comp(v, 2)


def setcomp(v: ArrayLike, index: ArrayLike, x: ArrayLike) -> Array:
    """A copy of triple ``v`` with component ``index`` (as ``comp``) set to float ``x``."""
    return _set(_a(v), _index(index, 3), x)


def setxcomp(v: ArrayLike, x: ArrayLike) -> Array:
    return setcomp(v, 0, x)


def setycomp(v: ArrayLike, x: ArrayLike) -> Array:
    return setcomp(v, 1, x)


def setzcomp(v: ArrayLike, x: ArrayLike) -> Array:
    return setcomp(v, 2, x)


# -- colour --------------------------------------------------------------------------------


def _primaries_to_xyz(prim: Sequence[tuple[float, float]], white: tuple[float, float]) -> Array:
    def xyz(xy: tuple[float, float]) -> Array:
        return np.array([xy[0] / xy[1], 1.0, (1.0 - xy[0] - xy[1]) / xy[1]])

    m = np.stack([xyz(p) for p in prim], axis=1)  # columns: the primaries' XYZ
    s = np.linalg.solve(m, xyz(white))
    return m * s[None, :]


#: Linear Rec.709/sRGB RGB -> CIE XYZ (D65 white, Y of white = 1), column vectors:
#: ``XYZ = RGB_TO_XYZ @ rgb``; first row 0.41239 0.35758 0.18048.
RGB_TO_XYZ: Array = _primaries_to_xyz(((0.64, 0.33), (0.30, 0.60), (0.15, 0.06)),
                                      (0.3127, 0.3290))
XYZ_TO_RGB: Array = np.linalg.inv(RGB_TO_XYZ)
_RGB_TO_YIQ = np.array([[0.299, 0.587, 0.114], [0.596, -0.275, -0.321], [0.212, -0.523, 0.311]])
_YIQ_TO_RGB = np.linalg.inv(_RGB_TO_YIQ)  # exact inverse (OSL's own is rounded to 4 digits)


def _apply(m: Array, c: ArrayLike) -> Array:
    return np.einsum("ij,...j->...i", m, _a(c))


def rgb_to_xyz(c: ArrayLike) -> Array:
    return _apply(RGB_TO_XYZ, c)


def xyz_to_rgb(c: ArrayLike) -> Array:
    return _apply(XYZ_TO_RGB, c)


def rgb_to_yiq(c: ArrayLike) -> Array:
    return _apply(_RGB_TO_YIQ, c)


def yiq_to_rgb(c: ArrayLike) -> Array:
    return _apply(_YIQ_TO_RGB, c)


def xyz_to_xyy(c: ArrayLike) -> Array:
    ca = _a(c)
    n = _sum3(ca)
    inv = np.where(n >= 1e-6, 1.0 / np.where(n >= 1e-6, n, 1.0), 0.0)
    return np.stack([ca[..., 0] * inv, ca[..., 1] * inv, ca[..., 1]], -1)


def xyy_to_xyz(c: ArrayLike) -> Array:
    ca = _a(c)
    x, y, big_y = ca[..., 0], ca[..., 1], ca[..., 2]
    ok = y != 0
    yy = np.where(ok, big_y / np.where(ok, y, 1.0), 0.0)
    return np.stack([yy * x, np.where(ok, big_y, 0.0), yy * (1.0 - x - y)], -1)


def rgb_to_hsv(c: ArrayLike) -> Array:
    ca = _a(c)
    r, g, b = ca[..., 0], ca[..., 1], ca[..., 2]
    mx, mn = np.max(ca, axis=-1), np.min(ca, axis=-1)
    delta = mx - mn
    s = np.where(mx != 0, delta / np.where(mx != 0, mx, 1.0), 0.0)
    sd = 6.0 * np.where(s > 0, delta, 1.0)
    h = np.where(r >= mx, (g - b) / sd,
                 np.where(g >= mx, 2.0 / 6.0 + (b - r) / sd, 4.0 / 6.0 + (r - g) / sd))
    h = np.where(h < 0, h + 1.0, h)
    return np.stack([np.where(s > 0, h, 0.0), s, mx], -1)


def hsv_to_rgb(c: ArrayLike) -> Array:
    ca = _a(c)
    h, s, v = ca[..., 0], ca[..., 1], ca[..., 2]
    h6 = 6.0 * (h - np.floor(h))
    hi = np.floor(h6)
    f = h6 - hi
    p, q, t = v * (1.0 - s), v * (1.0 - s * f), v * (1.0 - s * (1.0 - f))
    cases = [hi == k for k in range(5)]
    r = np.select(cases, [v, q, p, p, t], v)
    g = np.select(cases, [t, v, v, q, p], p)
    b = np.select(cases, [p, p, t, v, v], q)
    grey = s < 0.0001
    return np.stack([np.where(grey, v, r), np.where(grey, v, g), np.where(grey, v, b)], -1)


def rgb_to_hsl(c: ArrayLike) -> Array:
    ca = _a(c)
    mn = np.min(ca, axis=-1)
    hsv = rgb_to_hsv(ca)
    mx = hsv[..., 2]
    lum = 0.5 * (mn + mx)
    divisor = np.where(lum <= 0.5, mx + mn, 2.0 - mx - mn)
    s = np.where(mn == mx, 0.0, _a(div(mx - mn, divisor)))
    return np.stack([hsv[..., 0], s, lum], -1)


def hsl_to_rgb(c: ArrayLike) -> Array:
    ca = _a(c)
    h, s, lum = ca[..., 0], ca[..., 1], ca[..., 2]
    v = np.where(lum <= 0.5, lum * (1.0 + s), lum * (1.0 - s) + s)
    safe_v = np.where(v > 0, v, 1.0)
    rgb = hsv_to_rgb(np.stack([h, (v - (2.0 * lum - v)) / safe_v, v], -1))
    return np.where((v <= 0)[..., None], 0.0, rgb)


_TO_RGB = {"rgb": lambda c: _a(c), "hsv": hsv_to_rgb, "hsl": hsl_to_rgb, "yiq": yiq_to_rgb,
           "xyz": xyz_to_rgb, "xyy": lambda c: xyz_to_rgb(xyy_to_xyz(c))}
_FROM_RGB = {"rgb": lambda c: _a(c), "hsv": rgb_to_hsv, "hsl": rgb_to_hsl, "yiq": rgb_to_yiq,
             "xyz": rgb_to_xyz, "xyy": lambda c: xyz_to_xyy(rgb_to_xyz(c))}


def _space(name: str) -> str:
    key = name.lower()
    if key not in _TO_RGB:
        raise ValueError(f"unknown colour space {name!r}; expected rgb, hsv, hsl, YIQ, xyz, xyY")
    return key


def ctransform(fromspace: str, tospace: str, c: ArrayLike) -> Array:
    """RSL ``ctransform(from, to, c)`` (and ``color "space" (..)`` with ``to="rgb"``)."""
    return _FROM_RGB[_space(tospace)](_TO_RGB[_space(fromspace)](c))


# -- matrices ------------------------------------------------------------------------------

IDENTITY: Array = np.eye(4)


def determinant(m: ArrayLike) -> Result:
    return _out(np.linalg.det(_a(m)))


def inverse(m: ArrayLike) -> Array:
    """Matrix inverse; singular (or non-finite) matrices give the identity."""
    ma = _a(m)
    det = np.linalg.det(ma)
    ok = np.isfinite(det) & (det != 0)
    safe = np.where(ok[..., None, None], ma, IDENTITY)
    try:
        inv = np.linalg.inv(safe)
    except np.linalg.LinAlgError:  # numerically singular despite det != 0
        return np.where(ok[..., None, None], np.linalg.pinv(safe), IDENTITY)
    return np.where(ok[..., None, None], inv, IDENTITY)


def matmul(a: ArrayLike, b: ArrayLike) -> Array:
    return np.matmul(_a(a), _a(b))


def mdiv(a: ArrayLike, b: ArrayLike) -> Array:
    """RSL ``m1 / m2 = m1 * inverse(m2)``."""
    return np.matmul(_a(a), inverse(b))


def _embed3(r: Array) -> Array:
    out = np.broadcast_to(IDENTITY, r.shape[:-2] + (4, 4)).copy()
    out[..., :3, :3] = r
    return out


def translate(m: ArrayLike, t: ArrayLike) -> Array:
    ta = _a(t)
    tm = np.broadcast_to(IDENTITY, ta.shape[:-1] + (4, 4)).copy()
    tm[..., 3, :3] = ta
    return np.matmul(tm, _a(m))


def rotate_matrix(m: ArrayLike, angle: ArrayLike, axis: ArrayLike) -> Array:
    """RSL ``rotate(m, angle, axis)`` (radians): ``R * m``."""
    return np.matmul(_embed3(_rotation(angle, axis)), _a(m))


def scale(m: ArrayLike, s: ArrayLike) -> Array:
    sa = _a(s)
    sm = np.broadcast_to(IDENTITY, sa.shape[:-1] + (4, 4)).copy()
    for k in range(3):
        sm[..., k, k] = sa[..., k]
    return np.matmul(sm, _a(m))


def transform_point(m: ArrayLike, p: ArrayLike) -> Array:
    """``(p, 1) M`` divided by w; w = 0 (a point on the eye plane into a projective space)
    gives the origin, as OSL's ``robust_multVecMatrix`` does (measured in Cycles)."""
    ma, pa = _a(m), _a(p)
    h = np.einsum("...i,...ij->...j", pa, ma[..., :3, :]) + ma[..., 3, :]
    w = h[..., 3:]
    return np.where(w != 0, h[..., :3] / np.where(w != 0, w, 1.0), 0.0)


def transform_vector(m: ArrayLike, v: ArrayLike) -> Array:
    return np.einsum("...i,...ij->...j", _a(v), _a(m)[..., :3, :3])


def transform_normal(m: ArrayLike, n: ArrayLike) -> Array:
    """Normals transform by the inverse transpose of ``m``."""
    inv = inverse(m)
    return np.einsum("...i,...ji->...j", _a(n), inv[..., :3, :3])


def mcomp(m: ArrayLike, row: ArrayLike, col: ArrayLike) -> Result:
    """RSL ``comp(m, row, column)``; indices truncated and clamped to 0..3."""
    ma = _a(m)
    return _get(ma.reshape(ma.shape[:-2] + (16,)), 4 * _index(row, 4) + _index(col, 4))


def setmcomp(m: ArrayLike, row: ArrayLike, col: ArrayLike, x: ArrayLike) -> Array:
    """A copy of ``m`` with element ``(row, column)`` (as ``mcomp``) set to ``x``."""
    ma = _a(m)
    out = _set(ma.reshape(ma.shape[:-2] + (16,)), 4 * _index(row, 4) + _index(col, 4), x)
    return out.reshape(out.shape[:-1] + (4, 4))
