"""The reference evaluator's built-in functions: one numpy kernel per RSL built-in name.

Contract
- A kernel ``fn(m, e, args)`` (``REFERENCE[name].kernel``): ``m`` is the running machine (``machine.Machine``: its
  lane count ``n``, ``dtype``, active ``mask``, globals, spaces, warnings), ``e`` the IR
  ``Call`` (its ``sig`` is the overload the type checker chose, from
  ``sema.builtins``), ``args`` the evaluated arguments (values as in ``values.py``).
  A kernel returns the call's value (None for void); output arguments are written with
  ``m.store(e.args[i], value)``. The machine casts results to its dtype.
- ``REFERENCE`` is the reference evaluator's ONE registry: every name of the builtin
  table (``sema/builtins.py``) maps to a :class:`RefImpl`, a kernel (with ``limit``
  naming the forms of the call it cannot run) or the reason it is not evaluated; the
  built-ins lowering replaces (``lowered`` in the table) map to ``LOWERED``. The check
  at the end of this module raises when a table name is missing or an entry is not in
  the table (docs/design.md, "Adding a built-in").
- :func:`unsupported` tells, before anything runs, why a call cannot be evaluated (the
  machine reports E5002 then): ``bump``, ``trace``, message passing and co-shaders
  (attribute(), option() and rendererinfo() are ``reference/messages.py``,
  resizable arrays ``reference/arrays.py``, textures ``reference/textures.py``).
- Semantics are those of ``mathlib`` (its ``SEMANTICS`` table) and of the OSL prelude
  (``osl_templates/rsl_prelude.osl.h``), which agree: safe division (0), clamped
  domains, ``faceforward = sign(-I.Nref) N``, the seed's ``specularbrdf``, box
  ``filterstep``, OSL's noise (``noise.py``), ``random() = hashnoise(P, ++seq)``.
  Runtime faults are warnings with the RSL line: W5001 division by zero (``mod``),
  W5002 a domain error (``sqrt``/``inversesqrt`` of x < 0, ``log`` of x <= 0,
  ``acos``/``asin`` outside [-1, 1] by more than 1e-6, ``pow`` of x < 0 to a
  non-integer), W5004 an unknown coordinate system (identity used).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..sema import builtins as B
from . import arrays as RA
from . import mathlib as ml
from . import messages as RM
from . import noise as nz
from . import textures
from .lanes import binary, dot3
from .spaces import UnknownSpace
from .values import fl, to_triple

Kernel = Callable[[Any, Any, list], Any]


@dataclass(frozen=True)
class RefImpl:
    """How the reference does one built-in: ``kernel``, or None with ``reason`` (E5002);
    ``limit(call)`` names a form of the call the kernel cannot run (else None)."""

    kernel: Kernel | None = None
    reason: str = ""
    limit: Callable[[Any], str | None] | None = None


LOWERED = RefImpl(reason="lowered to its RSL definition (ir/stdlib.sl) before evaluation")
REFERENCE: dict[str, RefImpl] = {}


def kernel(*names: str, limit: Callable[[Any], str | None] | None = None
           ) -> Callable[[Kernel], Kernel]:
    def add(fn: Kernel) -> Kernel:
        for n in names:
            REFERENCE[n] = RefImpl(fn, limit=limit)
        return fn

    return add


def not_here(reason: str, *names: str) -> None:
    for n in names:
        REFERENCE[n] = RefImpl(reason=reason)


def unsupported(e: Any) -> str | None:
    """Why the built-in call ``e`` cannot be evaluated, or None when it can."""
    impl = REFERENCE[e.name]
    if impl.kernel is None:
        return f"{e.name}() ({impl.reason})"
    return impl.limit(e) if impl.limit is not None else None


def _shadername_limit(e: Any) -> str | None:
    return "shadername(shadertype)" if e.args else None


def _arr(x: Any) -> np.ndarray:
    return np.asarray(x)


def _any_active(m: Any, bad: Any) -> bool:
    """Whether ``bad`` (bool or bool array) holds on an active lane."""
    if isinstance(bad, np.ndarray) and bad.ndim >= 1:
        if m.mask is not None:
            lane = bad if bad.ndim == 1 else bad.any(axis=tuple(range(1, bad.ndim)))
            return bool((lane & m.mask).any())
        return bool(bad.any())
    return bool(bad)


def domain(m: Any, name: str, bad: Any) -> None:
    if _any_active(m, bad):
        m.warn("W5002", name=name)


# -- fast triple helpers (also used by the machine) ---------------------------------------


def dot(a: np.ndarray, b: np.ndarray) -> Any:
    """Per-lane dot product of triples; a Python float when both are uniform."""
    if a.ndim == 2 and b.ndim == 2:
        return dot3(a, b)
    if a.ndim == 1 and b.ndim == 1:
        return float(a @ b)
    return (a * b).sum(axis=-1)


def length(v: np.ndarray) -> Any:
    if v.ndim == 1:
        return math.sqrt(float(v @ v))
    return np.sqrt(dot3(v, v))


_FLT_MIN = float(np.finfo(np.float32).tiny)


def normalize(v: np.ndarray) -> np.ndarray:
    """``v / length(v)``; the zero vector stays zero (mathlib.normalize, faster).

    Below float32's normal range (``v . v < 2^-126``, ``|v| < 1.1e-19``) this is computed
    in float32, as Cycles' OSL does (``v / sqrt(x*x + y*y + z*z)``, measured): the zero
    vector once the squares round to 0 (``|v| < ~2.6e-23``), a few % off unit length
    in the denormal range between."""
    if v.ndim == 1:
        n2 = float(v @ v)
        if n2 < _FLT_MIN:
            return _normalize32(v)
        return v / math.sqrt(n2)
    n2 = dot3(v, v)
    inv = np.sqrt(n2)
    np.divide(1.0, inv, out=inv)
    out = binary(np.multiply, v, inv[:, None])
    odd = ~(n2 >= _FLT_MIN)  # below float32's normal range, or NaN
    if odd.any():
        tiny = n2 < _FLT_MIN
        out[odd & ~tiny] = v[odd & ~tiny] * 0.0  # NaN: 0 * v, as 1 / |v| were 0
        out[tiny] = _normalize32(v[tiny])
    return out


def _normalize32(v: np.ndarray) -> np.ndarray:
    w = np.asarray(v, np.float32)
    x, y, z = w[..., 0], w[..., 1], w[..., 2]
    d = x * x + y * y + z * z
    with np.errstate(all="ignore"):
        r = np.where((d > 0)[..., None], w / np.sqrt(d)[..., None], np.float32(0.0))
    return r.astype(v.dtype)


def pow_(x: Any, y: Any) -> Any:
    """mathlib.pow with a fast path for a uniform exponent and a non-negative base."""
    if isinstance(y, float | int) and isinstance(x, np.ndarray) and x.ndim >= 1:
        y = float(y)
        if y == 0.0:
            return np.ones_like(x)
        if y == 1.0:
            return x
        if x.size and x.min() >= 0.0:
            with np.errstate(all="ignore"):
                e = np.clip(y * np.log2(x), -126.0, 126.0)
            return np.where(x == 0.0, 0.0, np.exp2(e)).astype(x.dtype, copy=False)
    return ml.pow(x, y)


def sdiv(a: Any, b: Any) -> Any:
    """Safe division (0 where ``b == 0``), broadcasting as numpy does."""
    if isinstance(b, float | int):
        return a / b if b != 0 else a * 0.0
    with np.errstate(all="ignore"):
        q = binary(np.divide, a, b)
    if isinstance(q, np.ndarray) and q.ndim:
        zero = b == 0
        if np.any(zero):  # q is new: set in place (skipped where no b is 0)
            np.copyto(q, 0.0, where=zero)
        return q
    return np.where(b == 0, 0.0, q).astype(q.dtype, copy=False)


# -- 15.1 mathematics ----------------------------------------------------------------------

_DEG = math.pi / 180.0


@kernel("radians")
def _radians(m, e, a):
    return a[0] * _DEG


@kernel("degrees")
def _degrees(m, e, a):
    return a[0] / _DEG


def _np1(fn: Callable) -> Kernel:
    return lambda m, e, a: fn(a[0])


for _n, _f in (("sin", np.sin), ("cos", np.cos), ("tan", np.tan), ("floor", np.floor),
               ("ceil", np.ceil), ("abs", np.abs), ("exp", ml.exp), ("sign", ml.sign),
               ("round", ml.round)):
    REFERENCE[_n] = RefImpl(_np1(_f))


@kernel("asin", "acos")
def _arc(m, e, a):
    x = a[0]
    domain(m, e.name, np.abs(_arr(x)) > 1.0 + 1e-6)
    return ml.asin(x) if e.name == "asin" else ml.acos(x)


@kernel("atan")
def _atan(m, e, a):
    return ml.atan(a[0]) if len(a) == 1 else ml.atan(a[0], a[1])


@kernel("pow")
def _pow(m, e, a):
    x, y = a
    xa, ya = _arr(x), _arr(y)
    if not (isinstance(y, float) and y == math.floor(y)):
        domain(m, "pow", (xa < 0) & (ya != np.floor(ya)))
    return pow_(x, y)


@kernel("sqrt")
def _sqrt(m, e, a):
    domain(m, "sqrt", _arr(a[0]) < -1e-9)
    return ml.sqrt(a[0])


@kernel("inversesqrt")
def _isqrt(m, e, a):
    domain(m, "inversesqrt", _arr(a[0]) < -1e-9)
    return ml.inversesqrt(a[0])


@kernel("log")
def _log(m, e, a):
    domain(m, "log", _arr(a[0]) <= 0)
    if len(a) == 2:
        domain(m, "log", _arr(a[1]) <= 0)
        return ml.log(a[0], a[1])
    return ml.log(a[0])


@kernel("mod")
def _mod(m, e, a):
    if _any_active(m, _arr(a[1]) == 0):
        m.warn("W5001")
    return ml.mod(a[0], a[1])


@kernel("min", "max")
def _minmax(m, e, a):
    fn = np.minimum if e.name == "min" else np.maximum
    out = a[0]
    for x in a[1:]:
        out = fn(out, x)
    return out


@kernel("clamp")
def _clamp(m, e, a):
    return np.maximum(np.minimum(a[0], a[2]), a[1])


@kernel("mix")
def _mix(m, e, a):
    x, y, t = a
    if e.ty.is_triple:
        t = fl(t)
    out = binary(np.multiply, x, 1.0 - t)
    yt = binary(np.multiply, y, t)
    if isinstance(out, np.ndarray) and out.shape == np.broadcast_shapes(out.shape, np.shape(yt)):
        out += yt  # out is new and has the result's shape: add in place
        return out
    return out + yt


@kernel("step")
def _step(m, e, a):
    return ml.step(a[0], a[1])


@kernel("smoothstep")
def _smoothstep(m, e, a):
    return ml.smoothstep(a[0], a[1], a[2])


@kernel("filterstep")
def _filterstep(m, e, a):
    """The three-value form, box filter (the prelude's rsl_filterstep[_width])."""
    edge, s1, s2 = a[0], a[1], a[2]
    width = 1.0
    rest = a[3:]
    for i in range(0, len(rest) - 1, 2):
        if rest[i] == "width":
            width = rest[i + 1]
    return ml.filterstep(edge, s1, s2, width=width)


@kernel("spline")
def _spline(m, e, a):
    params = e.sig.params
    basis = "catmull-rom"
    i = 0
    if params[0].type.base == "string":
        basis, i = a[0], 1
    x = a[i]
    rest = a[i + 1:]
    knots = rest[0] if params[i + 1].type.is_array else rest
    if len(knots) < 4:
        m.warn("W5002", name="spline")
        return to_triple(0.0) if e.ty.is_triple else 0.0
    return ml.spline(x, list(knots), basis, triple=e.ty.is_triple)


def _coords(args: list, params: tuple) -> list:
    out: list = []
    for v, p in zip(args, params, strict=True):
        if p.type.base == "float":
            out.append(v)
        else:
            out.extend(nz.coords_of(v))
    return out


@kernel("noise", "cellnoise")
def _noise(m, e, a):
    coords = _coords(a, e.sig.params)
    fn = nz.noise if e.name == "noise" else nz.cellnoise
    return fn(*coords, vector=e.ty.is_triple)


@kernel("pnoise")
def _pnoise(m, e, a):
    half = len(a) // 2
    coords = _coords(a[:half], e.sig.params[:half])
    periods = _coords(a[half:], e.sig.params[half:])
    return nz.pnoise(coords, periods, vector=e.ty.is_triple)


@kernel("random")
def _random(m, e, a):
    seq = m.next_seq()
    p = m.global_value("P")
    coords = (*nz.coords_of(p), seq)
    return nz.hashnoise(*coords, vector=e.ty.is_triple)


# -- 15.2 geometry -------------------------------------------------------------------------


@kernel("xcomp", "ycomp", "zcomp")
def _xyzcomp(m, e, a):
    v = a[0]
    k = "xyz".index(e.name[0])
    return float(v[k]) if v.ndim == 1 else v[:, k]


@kernel("setxcomp", "setycomp", "setzcomp")
def _setxyz(m, e, a):
    k = "xyz".index(e.name[3])
    m.store(e.args[0], ml.setcomp(a[0], k, a[1]))


@kernel("length")
def _length(m, e, a):
    return length(a[0])


@kernel("normalize")
def _normalize(m, e, a):
    return m.memo.get("normalize", normalize, a[0])


@kernel("distance")
def _distance(m, e, a):
    return length(binary(np.subtract, a[1], a[0]))


@kernel("ptlined")
def _ptlined(m, e, a):
    return ml.ptlined(a[0], a[1], a[2])


@kernel("rotate")
def _rotate(m, e, a):
    if e.ty.base == "matrix":
        return ml.rotate_matrix(a[0], a[1], a[2])
    return ml.rotate(a[0], a[1], a[2], a[3])


@kernel("faceforward")
def _faceforward(m, e, a):
    nref = a[2] if len(a) == 3 else m.global_value("Ng")
    s = np.sign(-dot(a[1], nref))
    out = binary(np.multiply, fl(s), a[0])
    if isinstance(out, np.ndarray) and out.ndim and out is not a[0]:
        out += 0.0  # out is new: in place (-0.0 to +0.0, as "+ 0.0" does)
        return out
    return out + 0.0


@kernel("reflect")
def _reflect(m, e, a):
    i, n = a
    return i - 2.0 * fl(dot(n, i)) * n


@kernel("refract")
def _refract(m, e, a):
    return ml.refract(a[0], a[1], a[2])


@kernel("fresnel")
def _fresnel(m, e, a):
    kr, kt, r, t = ml.fresnel(a[0], a[1], a[2])
    m.store(e.args[3], kr)
    m.store(e.args[4], kt)
    if len(a) > 5:
        m.store(e.args[5], r)
        m.store(e.args[6], t)


def _space_args(m, e, a) -> tuple[str | None, str | None, Any, Any]:
    """(fromspace, tospace, matrix, value) of a transform-family call."""
    types = [p.type.base for p in e.sig.params]
    if types[0] == "matrix":
        return None, None, a[0], a[1]
    if len(types) == 3 and types[1] == "matrix":
        return a[0], None, a[1], a[2]
    if len(types) == 3:
        return a[0], a[1], None, a[2]
    return "current", a[0], None, a[1]


def apply_space(m: Any, kind: str, src: str, dst: str, v: Any) -> Any:
    """``v`` (point/vector/normal/matrix) from RSL space ``src`` to ``dst``."""
    if src == dst:
        return v
    try:
        sp = m.spaces
        if kind == "point" and {src, dst} & {"raster", "NDC"}:
            # the prelude's order: RSL's y flip, OSL's transform (which divides by w, and
            # gives the origin for w = 0), the flip back; one matrix would flip the origin
            v = ml.transform_point(sp.flip(src), v)
            v = ml.transform_point(sp.cycles_matrix(src, dst), v)
            return ml.transform_point(sp.flip(dst), v)
        if kind == "point":
            return ml.transform_point(sp.matrix(src, dst), v)
        if kind == "vector":
            return v @ sp.vector_matrix(src, dst)
        if kind == "normal":
            return v @ sp.normal_matrix(src, dst)
        return np.matmul(sp.matrix(src, dst), v)
    except UnknownSpace as exc:
        m.warn("W5004", space=str(exc))
        return v


def _through(kind: str, mat: Any, v: Any) -> Any:
    if kind == "point":
        return ml.transform_point(mat, v)
    if kind == "vector":
        return ml.transform_vector(mat, v)
    return ml.transform_normal(mat, v)


@kernel("transform", "vtransform", "ntransform")
def _transform(m, e, a):
    kind = {"transform": "point", "vtransform": "vector", "ntransform": "normal"}[e.name]
    src, dst, mat, v = _space_args(m, e, a)
    if mat is None:
        return apply_space(m, kind, src, dst, v)
    if src is not None:
        v = apply_space(m, kind, src, "current", v)
    return _through(kind, mat, v)


@kernel("depth")
def _depth(m, e, a):
    pc = apply_space(m, "point", "current", "camera", a[0])
    near, far = m.spaces.depth_planes()
    z = pc[..., 2]
    return (z - near) / (far - near) if z.ndim else (float(z) - near) / (far - near)


# -- 15.3 / 15.4 colours and matrices ------------------------------------------------------


@kernel("comp")
def _comp(m, e, a):
    if e.args[0].ty.base == "matrix":
        return ml.mcomp(a[0], a[1], a[2])
    return ml.comp(a[0], a[1])


@kernel("setcomp")
def _setcomp(m, e, a):
    if e.args[0].ty.base == "matrix":
        m.store(e.args[0], ml.setmcomp(a[0], a[1], a[2], a[3]))
    else:
        m.store(e.args[0], ml.setcomp(a[0], a[1], a[2]))


def color_to_rgb(space: str, c: Any) -> Any:
    """The prelude's rsl_color_to_rgb: an unknown space name leaves ``c`` unchanged."""
    try:
        return ml.ctransform(space, "rgb", c)
    except ValueError:
        return c


def color_from_rgb(space: str, c: Any) -> Any:
    try:
        return ml.ctransform("rgb", space, c)
    except ValueError:
        return c


@kernel("ctransform")
def _ctransform(m, e, a):
    if len(a) == 2:
        return color_from_rgb(a[0], a[1])
    if a[0] == a[1]:
        return a[2]
    return color_from_rgb(a[1], color_to_rgb(a[0], a[2]))


@kernel("determinant")
def _determinant(m, e, a):
    return ml.determinant(a[0])


@kernel("mtransform")
def _mtransform(m, e, a):
    # Aqsis' mtransform([fromspace,] tospace, m): the space matrix times m, as the
    # `matrix "space" m` cast composes (rsl_bridge.osl.calls.mtransform)
    src, dst = (a[0], a[1]) if len(a) == 3 else ("current", a[0])
    return apply_space(m, "matrix", src, dst, a[-1])


@kernel("translate")
def _translate(m, e, a):
    return ml.translate(a[0], a[1])


@kernel("scale")
def _scale(m, e, a):
    return ml.scale(a[0], a[1])


# -- 15.5 strings --------------------------------------------------------------------------


@kernel("printf")
def _printf(m, e, a):
    return None  # accepted and ignored: per-point output is not useful here


@kernel("format")
def _format(m, e, a):
    return format_string(a[0], a[1:])


def _c_format(fmt: str, x: float) -> str:
    return fmt % (int(x) if fmt[-1] in "di" else x)


def format_string(pattern: str, args: list) -> str:
    """RSL ``format``: %f %d %s (and %p %c %v %n for triples) with uniform arguments."""
    out: list[str] = []
    it = iter(args)
    pos = 0
    for mt in re.finditer(r"%[-+ 0-9.]*([a-zA-Z%])", pattern):
        out.append(pattern[pos:mt.start()])
        pos = mt.end()
        conv = mt.group(1)
        if conv == "%":
            out.append("%")
            continue
        value = next(it, "")
        spec = mt.group(0)[:-1]  # flags, width, precision: applied as C's printf does
        if isinstance(value, np.ndarray) and value.ndim == 1:
            # a triple (or matrix) prints every component, as OSL's %g does
            fmt = spec + ("g" if conv in "cpvnm" else conv)
            out.append(" ".join(_c_format(fmt, float(x)) for x in value))
        elif isinstance(value, np.ndarray):
            raise TypeError("format() of a varying value")
        elif conv in "dieEfFgG" and not isinstance(value, str):
            out.append(_c_format(spec + conv, float(value)))
        else:
            out.append(str(value))
    out.append(pattern[pos:])
    return "".join(out)


@kernel("concat")
def _concat(m, e, a):
    return "".join(a)


@kernel("match")
def _match(m, e, a):
    try:
        return 1.0 if re.search(a[0], a[1]) else 0.0
    except re.error:
        return 0.0


# -- 15.6 / 15.8 / RSL 2.0 -----------------------------------------------------------------


@kernel("ambient")
def _ambient(m, e, a):
    return m.ambient()


@kernel("specularbrdf")
def _specularbrdf(m, e, a):
    lv, n, v, rough = a
    h = normalize(lv + v)
    val = pow_(np.maximum(0.0, dot(n, h)), sdiv(1.0, rough))
    if isinstance(val, np.ndarray) and val.ndim == 1:
        return np.repeat(val[:, None], 3, axis=1)
    return to_triple(val)


@kernel("lightsource")
def _lightsource(m, e, a):
    return m.lightsource(a[0], e.args[1])


@kernel("shadername", limit=_shadername_limit)
def _shadername(m, e, a):
    return m.shader_name


@kernel("arraylength")
def _arraylength(m, e, a):
    return float(len(a[0]))


# -- not evaluated here (E5002 with the reason) ---------------------------------------------

not_here("texture maps", "bump")
not_here("point clouds", "bake3d", "texture3d")
not_here("photon maps", "photonmap", "caustic")
not_here("irradiance caches", "irradiancecache")
not_here("bake files", "bake")
not_here("subsurface scattering", "subsurface")
not_here("area-light shadows", "areashadow")
not_here("BMRT's ray queries", "fulltrace", "rayhittest", "isshadowray")
not_here("ray labels", "raylabel")
not_here("Pixie's colour maps and lighting cache", "colormap", "clearlighting")


# -- ray tracing (tracing.py; imported on first use: it imports this module) ------------


def _maxdist(a: list, start: int) -> float:
    """The value of a trailing "maxdist" option (0: none); other options are ignored."""
    for i in range(start, len(a) - 1, 2):
        if a[i] == "maxdist":
            return float(np.max(a[i + 1]))
    return 0.0


def _limit_name(e: Any) -> str | None:
    from ..ir import nodes as N

    return None if isinstance(e.args[0], N.Const) else f"{e.name}() with a computed name"


@kernel("trace")
def _trace(m, e, a):
    from . import tracing

    return tracing.trace(m, a[0], a[1], _maxdist(a, 2))


@kernel("transmission")
def _transmission(m, e, a):
    from . import tracing

    return tracing.transmission(m, a[0], a[1])


@kernel("visibility")
def _visibility(m, e, a):
    from . import tracing

    return tracing.transmission(m, a[0], a[1])[:, 0]


@kernel("indirectdiffuse")
def _indirectdiffuse(m, e, a):
    from . import tracing

    return tracing.indirectdiffuse(m, a[0], a[1], float(np.max(a[2])), _maxdist(a, 3))


@kernel("rayinfo", limit=_limit_name)
def _rayinfo(m, e, a):
    from . import tracing

    got = tracing.RAYINFO.get(e.args[0].value)
    if got is None or str(e.args[1].ty) != got[0]:
        return 0.0
    m.store(e.args[1], got[1])
    return 1.0


@kernel("raydepth", "raylevel")
def _raydepth(m, e, a):
    return 0.0
kernel("textureinfo", limit=textures.textureinfo_limit)(textures.textureinfo)
kernel("texture")(textures.texture)
kernel("environment")(textures.environment)


def _shadow_limit(e: Any) -> str | None:
    return "shadow() over four points" if len(e.sig.params) != 2 else None


@kernel("occlusion")
def _occlusion(m, e, a):
    """PRMan's occlusion(P, N, samples, ["maxdist", d]) (lighting.py ``occlusion``)."""
    maxdist = 0.0
    for i in range(3, len(a) - 1, 2):
        if a[i] == "maxdist":
            maxdist = float(np.max(a[i + 1]))
    return m.occlusion(a[0], a[1], float(np.max(a[2])), maxdist)


@kernel("shadow", limit=_shadow_limit)
def _shadow(m, e, a):
    """A traced ray toward the light being run (lighting.py ``shadow``)."""
    if not m.in_light or m.emitting is None:
        from .machine import EvalError

        d = m.rep.report("E5002", construct="shadow() outside a light shader's "
                         "illuminate or solar")
        m.locate(d)
        raise EvalError([d])
    v = m.shadow(a[1])
    return m.tri(v) if e.ty.base == "color" else v
kernel("attribute", limit=RM.limit)(RM.query)
kernel("option", limit=RM.limit)(RM.query)
kernel("rendererinfo", limit=RM.limit)(RM.query)
not_here("shading contexts", "isshadingcontext")
not_here("output queries", "isoutput")
kernel("resize")(RA.resize)
kernel("reserve")(RA.reserve)
kernel("push")(RA.push)
kernel("pop")(RA.pop)
not_here("replaced by the handle's value when lowered (ir/coshaders.py)", "getshader",
         "getshaders", "getlights", "getvar", "hasvar", "hasmethod")
not_here("message passing from a light shader (a surface's and a volume's are answered "
         "before the evaluator: ir/passing.py)", "atmosphere", "displacement",
         "incident", "opposite")
kernel("surface", limit=RM.surface_limit)(RM.surface)
for _name in B.all_names():
    if B.overloads(_name)[0].lowered:
        REFERENCE[_name] = LOWERED


# the derivative built-ins (Du, Dv, Deriv, area, calculatenormal, two-value filterstep)
# are kernels of derivs.py, which registers them here (it imports this module's helpers)
from . import derivs as _derivs  # noqa: E402,F401


def _check_registry() -> None:
    names = set(B.all_names())
    missing, extra = sorted(names - set(REFERENCE)), sorted(set(REFERENCE) - names)
    if missing or extra:
        raise RuntimeError(f"the reference registry and sema/builtins.py disagree: missing "
                           f"{missing or 'none'}, not in the table {extra or 'none'}")


_check_registry()
