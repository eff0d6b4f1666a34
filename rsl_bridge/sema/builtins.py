"""THE builtin table: every RSL built-in function, constant and global variable, as data.

Contract
- input: nothing (import-time data). Read by the type checker (overload resolution,
  uniform/varying, shader-kind checks), lowering, and both back ends. The table holds
  only what does not depend on a back end; HOW a built-in is done is each back end's
  own registry (``osl/builtins.py``, ``reference/builtins_np.py``), and both are checked
  against this table's names when they are imported (docs/design.md, "Adding a
  built-in").
- ``BUILTINS`` is a tuple of ``Signature`` in overload-priority order, as oslc's
  ``builtin_func_args[]``: when argument costs and the expected return type leave a tie,
  the earlier signature wins (so ``float`` variants come first: RSL's default for
  ``noise``/``texture``/``random`` in an ambiguous context is float). The prototypes
  are parsed when first needed (a name's on its first lookup, all on the first read of
  ``BUILTINS``): a malformed one raises ValueError then (tests/test_builtins_table.py
  reads them all).
- sources: RenderMan Interface Specification 3.2 chapter 15 (section numbers in
  ``Signature.section``), chapter 12 tables 12.1-12.5 for the globals, the seed course
  notes; RSL 2.0 (PRMan 13.5+) extras are marked ``section="rsl2"``, functions of later
  renderers that real shader libraries call ``section="prman"`` (PRMan, Pixie).
- non-goals: no resolution logic here (the type checker ranks candidates with
  ``types.conversion_cost``); statements (``illuminance``, ``illuminate``, ``solar``,
  ``gather``) are not functions and are not in the table.

Conventions
- A prototype string in RSL syntax builds each signature, e.g.
  ``"void fresnel(vector I; normal N; float eta; output float Kr, Kt)"``.
- ``variadic``: ``None``; ``"repeat"`` = more arguments of the last fixed parameter's type
  (``min(a, b, ...)``, spline knots, ``concat``); ``"args"`` = any further arguments of any
  type (``printf``, ``format``); ``"pairs"`` = trailing ``"name", value`` pairs (texture
  and filter options, ``getlights("category", c)``).
- ``channel``: the first (string) parameter may be written ``name[channel]`` (RISpec
  15.7.1); the parser's index-on-a-string node is accepted there and nowhere else.
- ``varying``: ``"args"`` = varying iff any argument is varying; ``"varying"`` = always
  varying (derivatives, lighting, texture filtering, random); ``"uniform"`` = always
  uniform (attribute/option queries, shader handles).
- ``contexts``: shader kinds allowed to call it (``None`` = any). For an RSL 2.0 class
  shader the kind is that of the method being checked (``surface()``, ``displacement()``,
  ``light()``...; other methods count as ``surface``). ``only_in`` names the enclosing
  statement required: ``"illuminance"``, or ``"illuminate"`` (= inside illuminate or solar).
- ``reads``: the RSL globals the built-in reads without being given them
  (``faceforward(N, I)`` reads ``Ng``; ``ambient()`` and the lighting functions read
  ``P``); functions that call it need those globals, so lowering counts them as read.
- ``pure``: the value depends only on the arguments (and ``reads``), and the call has
  no effect: a back end may compute it once when its arguments do not change.
  ``random()``, ``printf()``, lighting and message passing are not pure.
- ``resizes``: the call changes the length of its resizable-array argument.
- ``lowered``: lowering replaces the call with the RSL definition of the built-in in
  ``ir/stdlib.sl`` (``diffuse``, ``specular``, ``phong``): back ends never see it.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from typing import Literal

from ..records import record
from .types import BY_NAME, COLOR, FLOAT, NORMAL, POINT, SHADER, VECTOR, Type

Varying = Literal["args", "varying", "uniform"]
Variadic = Literal["repeat", "args", "pairs"] | None

ILLUMINANCE = "illuminance"
ILLUMINATE = "illuminate"  # inside an illuminate or a solar statement
VARYING_RULES = ("args", "varying", "uniform")
VARIADIC_KINDS = (None, "repeat", "args", "pairs")


@record(frozen=True, slots=True)
class Param:
    name: str
    type: Type
    output: bool = False

    def __str__(self) -> str:
        return f"{'output ' if self.output else ''}{self.type} {self.name}"


@record(frozen=True, slots=True)
class Signature:
    name: str
    ret: Type
    params: tuple[Param, ...]
    variadic: Variadic = None
    varying: Varying = "args"
    needs_derivs: bool = False
    needs_lights: bool = False
    contexts: tuple[str, ...] | None = None
    only_in: str | None = None
    channel: bool = False
    reads: frozenset[str] = frozenset()
    pure: bool = True
    resizes: bool = False
    lowered: bool = False
    doc: str = ""
    section: str = ""  # RISpec 3.2 section ("15.1", ...), "rsl2" or "prman"

    @property
    def arity(self) -> int:
        """Number of fixed parameters."""
        return len(self.params)

    def accepts_count(self, n: int) -> bool:
        """Whether a call with ``n`` arguments can match (before looking at types)."""
        if self.variadic is None:
            return n == self.arity
        if self.variadic == "pairs":
            return n >= self.arity and (n - self.arity) % 2 == 0
        return n >= self.arity

    @property
    def key(self) -> tuple:
        """Identity for duplicate detection: name, return type, parameter types, variadic."""
        return (self.name, self.ret, tuple((p.type, p.output) for p in self.params), self.variadic)

    def __str__(self) -> str:
        params = [str(p) for p in self.params]
        if self.variadic:
            params.append("..." if self.variadic == "repeat" else f"...{self.variadic}")
        return f"{self.ret} {self.name}({', '.join(params)})"


@record(frozen=True, slots=True)
class GlobalVar:
    type: Type
    varying: bool
    writable: bool = False
    only_in: str | None = None  # ILLUMINANCE / ILLUMINATE, else anywhere in the shader
    doc: str = ""


# --- prototype parsing ----------------------------------------------------------------------

_TYPE_RE = re.compile(r"^([a-z]+)(?:\[(\d*)\])?$")
_NAME_RE = re.compile(r"^([A-Za-z_]\w*)(?:\[(\d*)\])?$")
_PROTO_RE = re.compile(r"^\s*(\S+)\s+(\w+)\s*\((.*)\)\s*$")


_TYPES: dict[tuple[str, str | None], Type] = {}  # parsed once each (Type is immutable)
_PARAMS: dict[str, tuple[tuple[Param, ...], Variadic]] = {}


def _type(text: str, suffix: str | None = None) -> Type:
    got = _TYPES.get((text, suffix))
    if got is None:
        got = _TYPES[(text, suffix)] = _parse_type(text, suffix)
    return got


def _parse_type(text: str, suffix: str | None) -> Type:
    m = _TYPE_RE.match(text)
    if not m or m.group(1) not in BY_NAME:
        raise ValueError(f"bad type {text!r}")
    size = m.group(2) if m.group(2) is not None else suffix
    # a scalar is the shared Type (types.BY_NAME): the checker's `is` tests then hold
    return BY_NAME[m.group(1)] if size is None else Type(m.group(1), int(size or 0))


def _params(text: str) -> tuple[tuple[Param, ...], Variadic]:
    got = _PARAMS.get(text)
    if got is None:
        got = _PARAMS[text] = _parse_params(text)
    return got


def _parse_params(text: str) -> tuple[tuple[Param, ...], Variadic]:
    params: list[Param] = []
    variadic: Variadic = None
    for group in filter(None, (g.strip() for g in text.split(";"))):
        base, output = None, False
        for item in (i.strip() for i in group.split(",")):
            if item.startswith("..."):
                variadic = item[3:] or "repeat"  # type: ignore[assignment]
                continue
            words = item.split()
            if words[0] == "output":
                output, words = True, words[1:]
            if len(words) == 2:
                base, words = words[0], words[1:]
            m = _NAME_RE.match(words[0]) if len(words) == 1 and base else None
            if not m:
                raise ValueError(f"bad parameter {item!r}")
            params.append(Param(m.group(1), _type(base, m.group(2)), output))
    if variadic not in VARIADIC_KINDS:
        raise ValueError(f"bad variadic kind {variadic!r}")
    return tuple(params), variadic


def parse_prototype(proto: str, **props) -> Signature:
    """A Signature from RSL prototype text, e.g. ``"float mix(float x, y; float alpha)"``."""
    m = _PROTO_RE.match(proto)
    if not m:
        raise ValueError(f"bad prototype {proto!r}")
    params, variadic = _params(m.group(3))
    return Signature(m.group(2), _type(m.group(1)), params, variadic, **props)


# The table's entries in table order, as written: (name, prototype, doc, section, props).
# A name's signatures are parsed the first time it is looked up (:func:`overloads`):
# a translation looks up a few dozen of the ~470, and parsing them all cost every
# ``rsl2osl`` start a few milliseconds. ``BUILTINS`` (every signature) parses the rest.
_ENTRIES: list[tuple[str, str, str, str, dict]] = []
_ENTRIES_BY_NAME: dict[str, list[tuple[str, str, str, str, dict]]] = {}


def _in(section: str) -> Callable[..., None]:
    """An adder for one RISpec section; ``types=`` expands ``{T}`` in prototype and doc."""

    def add(proto: str, doc: str, *, types: tuple[str, ...] = ("",), **props) -> None:
        for t in types:
            props_t = {k: (v.format(T=t) if isinstance(v, str) else v) for k, v in props.items()}
            text = proto.format(T=t)
            entry = (text[:text.find("(")].split()[-1], text, doc.format(T=t), section,
                     props_t)
            _ENTRIES.append(entry)
            _ENTRIES_BY_NAME.setdefault(entry[0], []).append(entry)

    return add


FLOATISH = ("float", "point", "vector", "normal", "color")  # RISpec 15.1 "type"
POINTLIKE = ("point", "vector", "normal")
NOISE_RET = ("float", "color", "point", "vector")  # RISpec 15.1 noise return types
SPLINE_T = ("float", "color", "point", "vector")
VALUES = ("float", "point", "vector", "normal", "color", "matrix", "string")
ANY_VALUE = VALUES + tuple(f"{t}[]" for t in VALUES)  # "output type variable" parameters
ARRAYABLE = (*VALUES, "shader")
LIGHTING = ("surface", "volume")  # illuminance users (RISpec 15.6)
_P, _NG, _UV = frozenset({"P"}), frozenset({"Ng"}), frozenset({"u", "v"})

# --- 15.1 Mathematical functions ------------------------------------------------------------
_m = _in("15.1")
_m("float radians(float degrees)", "degrees to radians")
_m("float degrees(float radians)", "radians to degrees")
for _f, _d in (
    ("sin", "sine"),
    ("asin", "arc sine in [-PI/2, PI/2]"),
    ("cos", "cosine"),
    ("acos", "arc cosine in [0, PI]"),
    ("tan", "tangent"),
):
    _m(f"float {_f}(float a)", _d)
_m("float atan(float yoverx)", "arc tangent in [-PI/2, PI/2]")
_m("float atan(float y, x)", "arc tangent of y/x in [-PI, PI]")
_m("float pow(float x, y)", "x to the power y")
_m("float exp(float x)", "e to the power x")
_m("float sqrt(float x)", "positive square root")
_m("float inversesqrt(float x)", "1/sqrt(x)")
_m("float log(float x)", "natural logarithm")
_m("float log(float x, base)", "logarithm in the given base")
_m("float mod(float a, b)", "a - b*floor(a/b)")
_m("float abs(float x)", "absolute value")
_m("float sign(float x)", "-1, 0 or 1 by the sign of x")
_m(
    "{T} min({T} a, b, ...)",
    "smallest of two or more {T}s (per component)",
    types=FLOATISH,
)
_m(
    "{T} max({T} a, b, ...)",
    "largest of two or more {T}s (per component)",
    types=FLOATISH,
)
_m(
    "{T} clamp({T} a, min, max)",
    "a limited to [min, max] (per component)",
    types=FLOATISH,
)
_m("{T} mix({T} x, y; float alpha)", "x*(1-alpha) + y*alpha", types=FLOATISH)
_m("float floor(float x)", "largest integer <= x")
_m("float ceil(float x)", "smallest integer >= x")
_m("float round(float x)", "nearest integer")
_m("float step(float min, value)", "0 if value < min else 1")
_m(
    "float smoothstep(float min, max, value)",
    "Hermite step from 0 at min to 1 at max",
)
# The seed: "smoothstep(color min, max, value)", applied component by component.
_m("color smoothstep(color min, max, value)", "per-component smoothstep (seed)")
_m(
    "float filterstep(float edge, s1; ...pairs)",
    "step(edge, s1) box-filtered over the shading element",
    varying="varying",
    needs_derivs=True,
)
_m(
    "float filterstep(float edge, s1, s2; ...pairs)",
    "step filtered over [s1, s2]",
    varying="varying",
    needs_derivs=True,
)
_m(
    "{T} spline(float value; {T} f1, f2, f3, f4, ...)",
    "Catmull-Rom spline through the {T} knots",
    types=SPLINE_T,
)
_m(
    "{T} spline(string basis; float value; {T} f1, f2, f3, f4, ...)",
    "spline of {T} knots in a basis (catmull-rom, bezier, bspline, hermite, linear)",
    types=SPLINE_T,
)
_m("{T} spline(float value; {T} fvals[])", "Catmull-Rom spline through a {T} array", types=SPLINE_T)
_m(
    "{T} spline(string basis; float value; {T} fvals[])",
    "spline of a {T} array in a basis",
    types=SPLINE_T,
)
for _f, _d in (("Du", "derivative along u"), ("Dv", "derivative along v")):
    _m(f"{{T}} {_f}({{T}} p)", _d, types=FLOATISH, varying="varying", needs_derivs=True,
       reads=_UV)
_m(
    "{T} Deriv({T} num; float den)",
    "d num / d den by the chain rule over u and v",
    types=FLOATISH,
    varying="varying",
    needs_derivs=True,
)
_m(
    "{T} random()",
    "uniform random {T} in [0, 1) per shading point",
    types=("float", "color", "point"),
    varying="varying",
    reads=_P,
    pure=False,  # a new value at each call (a call counter seeds it)
)
for _f, _d in (
    ("noise", "Perlin noise in [0, 1]"),
    ("cellnoise", "constant per integer lattice cell, in [0, 1)"),
):
    for _dom in ("float v", "float u, v", "point pt", "point pt; float t"):
        _m(f"{{T}} {_f}({_dom})", f"{{T}} {_d}", types=NOISE_RET)
for _dom in (
    "float v; float period",
    "float u, v; float uperiod, vperiod",
    "point pt; point pperiod",
    "point pt; float t; point pperiod; float tperiod",
):
    _m(f"{{T}} pnoise({_dom})", "{T} periodic noise in [0, 1]", types=NOISE_RET)

# --- 15.2 Geometric functions ---------------------------------------------------------------
_g = _in("15.2")
for _c in "xyz":
    _g(f"float {_c}comp({{T}} P)", f"{_c} component", types=POINTLIKE)
for _c in "xyz":
    _g(f"void set{_c}comp(output {{T}} P; float {_c})", f"set the {_c} component", types=POINTLIKE)
_g("float length(vector V)", "Euclidean length")
_g("vector normalize(vector V)", "V / length(V)")
_g("normal normalize(normal V)", "V / length(V), keeping the normal type")
_g("float distance(point P1, P2)", "distance between two points")
_g("float ptlined(point P1, P2, Q)", "distance from Q to the segment P1-P2")
_g(
    "point rotate(point Q; float angle; point P1, P2)",
    "Q rotated by angle (radians) about the axis P1-P2",
)
_g(
    "float area(point P)",
    "area of the shading element of P (Du(P)*du ^ Dv(P)*dv)",
    varying="varying",
    needs_derivs=True,
)
# Seed: "normal faceforward(vector N, I [, Nref = Ng]) { return sign(-I.Nref) * N; }".
_g(
    "normal faceforward(normal N; vector I)",
    "N flipped to face against I (reference Ng)",
    varying="varying",
    reads=_NG,
)
_g(
    "vector faceforward(vector N, I)",
    "N flipped to face against I (reference Ng)",
    varying="varying",
    reads=_NG,
)
_g(
    "normal faceforward(normal N; vector I, Nref)",
    "N flipped so that it faces against I as seen from Nref",
)
_g(
    "vector faceforward(vector N, I, Nref)",
    "N flipped so that it faces against I as seen from Nref",
)
_g("vector reflect(vector I, N)", "I reflected about N")
_g(
    "vector refract(vector I, N; float eta)",
    "I refracted through N with index ratio eta (0 on total internal reflection)",
)
_g(
    "void fresnel(vector I; normal N; float eta; output float Kr, Kt)",
    "Fresnel reflection and transmission coefficients",
)
_g(
    "void fresnel(vector I; normal N; float eta; output float Kr, Kt; output vector R, T)",
    "Fresnel coefficients and the reflected and transmitted directions",
)
for _f, _ty, _d in (
    ("transform", "point", "point"),
    ("vtransform", "vector", "vector"),
    ("ntransform", "normal", "normal"),
):
    _g(f"{_ty} {_f}(string tospace; {_ty} p)", f"{_d} from current to tospace")
    _g(f"{_ty} {_f}(string fromspace, tospace; {_ty} p)", f"{_d} from fromspace to tospace")
    _g(f"{_ty} {_f}(matrix m; {_ty} p)", f"{_d} through a matrix")
    _g(f"{_ty} {_f}(string fromspace; matrix m; {_ty} p)", f"{_d} from fromspace through m")
_g("float depth(point P)", "camera depth of P mapped to [0, 1] between the clipping planes")
# RISpec types the result "point"; a normal is what it is (and converts to point).
_g(
    "normal calculatenormal(point P)",
    "surface normal of the surface P (Du(P) ^ Dv(P), oriented like N)",
    varying="varying",
    needs_derivs=True,
    reads=_NG,
)

# --- 15.3 Color functions -------------------------------------------------------------------
_col = _in("15.3")
_col("float comp(color c; float index)", "component index of c")
_col("void setcomp(output color c; float index, value)", "set component index of c")
_col(
    "color ctransform(string tospace; color C)",
    "colour from rgb to tospace (hsv, hsl, YIQ, xyz, xyY)",
)
_col("color ctransform(string fromspace, tospace; color C)", "colour from fromspace to tospace")

# --- 15.4 Matrix functions ------------------------------------------------------------------
_x = _in("15.4")
_x("float comp(matrix m; float row, column)", "element (row, column) of m")
_x("void setcomp(output matrix m; float row, column, value)", "set element (row, column)")
_x("float determinant(matrix m)", "determinant")
_x("matrix translate(matrix m; vector t)", "m followed by a translation by t")
_x("matrix rotate(matrix m; float angle; vector axis)", "m followed by a rotation (radians)")
_x("matrix scale(matrix m; point s)", "m followed by a scale")
# Aqsis' extension (its compiler's function table): a matrix from current, or from
# fromspace, into tospace, composed like RSL's `matrix "space" m` cast.
_x("matrix mtransform(string tospace; matrix m)", "m carried from current into tospace (Aqsis)")
_x("matrix mtransform(string fromspace, tospace; matrix m)",
   "m carried from fromspace into tospace (Aqsis)")

# --- 15.5 String functions ------------------------------------------------------------------
_s = _in("15.5")
_s("void printf(string format; ...args)", "print with %f %p %c %m %s substitutions",
   pure=False)
_s("string format(string pattern; ...args)", "printf into a string")
_s("string concat(string a, b, ...)", "concatenation of two or more strings")
_s("float match(string pattern, subject)", "1 if the regular expression matches subject")

# --- 15.6 Shading and lighting functions ----------------------------------------------------
_l = _in("15.6")
_lit = {"varying": "varying", "needs_lights": True, "contexts": LIGHTING, "reads": _P,
        "pure": False}
_std = {**_lit, "lowered": True}  # lowered to their RISpec definitions (ir/stdlib.sl)
_l("color ambient()", "sum of the ambient lights (lights without illuminate or solar)", **_lit)
_l("color diffuse(normal N)", "Lambertian: sum of Cl * normalize(L).N over the lights", **_std)
_l(
    "color specular(normal N; vector V; float roughness)",
    "sum of Cl * specularbrdf(L, N, V, roughness) over the lights",
    **_std,
)
_l(
    "color specularbrdf(vector L; normal N; vector V; float roughness)",
    "pow(max(0, N.normalize(L+V)), 1/roughness) (the seed's definition)",
)
_l(
    "color phong(normal N; vector V; float size)",
    "Phong highlight: sum of Cl * pow(max(0, R.normalize(L)), size)",
    **_std,
)
_l(
    "color trace(point P; vector R; ...pairs)",
    "colour seen along the ray from P in direction R (options: \"maxdist\")",
    varying="varying",
    pure=False,  # depends on the scene
)

# --- 15.7 Texture mapping functions (15.7.2 texture, .3 environment, .4 shadow, .5 info) ----
_t = _in("15.7")
_tex = {"varying": "varying", "needs_derivs": True, "channel": True}
_ST4 = "float s1, t1, s2, t2, s3, t3, s4, t4"
for _coords, _d, _reads in (
    ("", "at the implicit (s, t)", frozenset({"s", "t"})),
    ("float s, t; ", "at (s, t)", frozenset()),
    (_ST4 + "; ", "filtered over a quadrilateral", frozenset()),
):
    _t(
        f"{{T}} texture(string name; {_coords}...pairs)",
        f"{{T}} texture lookup {_d}",
        types=("float", "color"),
        reads=_reads,
        **_tex,
    )
_t(
    "{T} environment(string name; vector R; ...pairs)",
    "{T} environment lookup in direction R",
    types=("float", "color"),
    **_tex,
)
_t(
    "{T} environment(string name; vector R1, R2, R3, R4; ...pairs)",
    "{T} environment lookup over four directions",
    types=("float", "color"),
    **_tex,
)
_t(
    "{T} shadow(string name; point P; ...pairs)",
    "{T} shadow-map occlusion of P",
    types=("float", "color"),
    **_tex,
)
_t(
    "{T} shadow(string name; point P1, P2, P3, P4; ...pairs)",
    "{T} shadow-map occlusion over a quadrilateral",
    types=("float", "color"),
    **_tex,
)
# bump() is RISpec 3.1 15.7; 3.2 dropped it but old shaders still call it.
for _coords in ("", "float s, t; ", _ST4 + "; "):
    _t(
        f"point bump(string name; normal N; vector dPds, dPdt; {_coords}...pairs)",
        "bump-map displacement (RISpec 3.1)",
        **_tex,
    )
_t(
    "float textureinfo(string texturename, paramname; output {T} variable)",
    "texture information (resolution, type, channels, viewingmatrix, ...); 1 if found",
    types=ANY_VALUE,
    varying="uniform",
)

# Point clouds and ray-traced visibility of later renderers, called by real shader
# libraries: known, so a call is "not translated" with the reason, never "unknown".
_x3 = _in("prman")
_x3("float bake3d(string filename, displaychannels; point P; normal N; ...pairs)",
    "write values to a point cloud (PRMan 13+)", varying="varying", pure=False)
_x3("float texture3d(string filename; point P; normal N; ...pairs)",
    "read values from a point cloud or brick map (PRMan 13+)", varying="varying",
    pure=False)
_x3("float visibility(point P1, P2)", "1 if nothing lies between P1 and P2 (Pixie)",
    varying="varying", pure=False)
# Ray tracing of PRMan 11+ and Pixie (docs/design.md, "Ray tracing"): what a ray sees
# is the hit object's colour; the shader of the surface hit is not run in Cycles.
_ray = {"varying": "varying", "pure": False}  # they depend on the scene
_x3("color transmission(point Psrc, Pdst; ...pairs)",
    "color 1 where nothing lies between Psrc and Pdst, else 0 (PRMan 11+, Pixie)", **_ray)
_x3("color indirectdiffuse(point P; normal N; float samples; ...pairs)",
    "mean colour seen over the cosine-weighted hemisphere round N (PRMan 11+, Pixie)",
    **_ray)
_x3("float rayinfo(string name; output {T} variable)",
    'information about the ray being shaded ("depth", "type"); 1 if answered',
    types=ANY_VALUE, varying="uniform", pure=False)
_x3("float raydepth()", "the bounce count of the ray being shaded (Pixie)",
    varying="uniform", pure=False)
_x3("float raylevel()", "the bounce count of the ray being shaded (BMRT)",
    varying="uniform", pure=False)
# Known to the checker so that a call is reported as not translated (E4001, naming what
# is missing), never as an unknown function (docs/compat.md, "Built-in audit"). The
# prototypes marked "any arguments" were not checked against the renderers' manuals:
# they accept any call, which then gets its E4001.
_known = {"varying": "varying", "pure": False}
_x3("color photonmap(string filename; point P; ...args)",
    "irradiance or caustics looked up in a photon map (PRMan 11+, Pixie)", **_known)
_x3("color caustic(point P; normal N)", "caustics from the photon map (PRMan 11+)",
    **_known)
_x3("float irradiancecache(...args)", "PRMan 11's irradiance cache (any arguments)",
    **_known)
_x3("float bake(...args)", "write a value to a 2D bake file (PRMan 11+, Aqsis; any "
    "arguments)", **_known)
_x3("color subsurface(point P; ...args)", "subsurface scattering from a point cloud "
    "(PRMan 13+, Pixie)", **_known)
_x3("float areashadow(...args)", "shadowing of an area light (any arguments)", **_known)
_x3("color fulltrace(...args)", "BMRT's trace with the hit distance (any arguments)",
    **_known)
_x3("float rayhittest(...args)", "BMRT's ray hit test with the hit point (any arguments)",
    **_known)
_x3("float isshadowray()", "1 when shading a shadow ray (BMRT)", **_known)
_x3("string raylabel()", "the label of the ray being shaded (Pixie)", varying="uniform",
    pure=False)
_x3("color colormap(...args)", "Pixie's colour map lookup (any arguments)", **_known)
_x3("void clearlighting()", "Pixie's reset of the cached lighting", contexts=LIGHTING,
    pure=False)

# --- 15.8 Message passing and information functions -----------------------------------------
_i = _in("15.8")
for _f, _d in (
    ("atmosphere", "the atmosphere shader"),
    ("displacement", "the displacement shader"),
    ("surface", "the surface shader"),
    ("incident", "the volume shader on the incident side"),
    ("opposite", "the volume shader on the opposite side"),
):
    _i(
        f"float {_f}(string paramname; output {{T}} variable)",
        f"read a parameter of {_d}; 1 if found",
        types=ANY_VALUE,
        varying="varying",
        pure=False,
    )
_i(
    "float lightsource(string paramname; output {T} variable)",
    "read a parameter of the light of this illuminance iteration; 1 if found",
    types=ANY_VALUE,
    varying="varying",
    contexts=LIGHTING,
    only_in=ILLUMINANCE,
    pure=False,
)
for _f, _d in (
    ("attribute", "an attribute"),
    ("option", "an option"),
    ("rendererinfo", "renderer information"),
):
    _i(
        f"float {_f}(string name; output {{T}} variable)",
        f"read {_d} by name; 1 if found",
        types=ANY_VALUE,
        varying="uniform",
    )
_i("string shadername()", "name of the running shader", varying="uniform")
_i(
    "string shadername(string shadertype)",
    "name of the shader of a kind bound to this primitive",
    varying="uniform",
)

# --- RSL 2.0: resizable arrays, shader objects, co-shaders (PRMan 13.5+) ---------------------
_r = _in("rsl2")
_r(
    "float arraylength({T}[] a)",
    "number of elements",
    types=ARRAYABLE,
    varying="uniform",
)
# PRMan's ray-traced ambient occlusion (PRMan 13+ RSL): the fraction of the hemisphere
# round N, sampled by `samples` rays, that hits geometry; options "maxdist"
_r(
    "float occlusion(point P; normal N; float samples; ...pairs)",
    "ray-traced ambient occlusion of the hemisphere round N (0 open .. 1 covered)",
    varying="varying",
    pure=False,  # depends on the scene
)
_rs = {"types": ARRAYABLE, "resizes": True, "pure": False}
_r("void resize(output {T}[] a; float n)", "set a resizable array's length", **_rs)
_r("void reserve(output {T}[] a; float n)", "reserve capacity of a resizable array", **_rs)
_r("void push(output {T}[] a; {T} value)", "append to a resizable array", **_rs)
_r("{T} pop(output {T}[] a)", "remove and return the last element", **_rs)
_r("shader getshader(string handle)", "co-shader by handle (null if none)", varying="uniform")
_r("shader[] getshaders(...pairs)", 'the co-shaders, optionally by "category"', varying="uniform")
_r("shader[] getlights(...pairs)", 'the lights, optionally by "category"', varying="uniform")
_r("float getvar(shader s; string name)", "1 if s has a member variable name")
_r(
    "float getvar(shader s; string name; output {T} variable)",
    "read a member variable of s; 1 if found",
    types=ANY_VALUE,
)
# hasvar, hasmethod, isoutput, isshadingcontext: the PRMan names used by real RSL 2.0
# shaders; their exact signatures were not checked against PRMan documentation.
_r("float hasvar(shader s; string name)", "1 if s has a member variable name", varying="uniform")
_r("float hasmethod(shader s; string name)", "1 if s has a method name", varying="uniform")
_r(
    "float isoutput({T} variable)",
    "1 if variable is an output parameter",
    types=ANY_VALUE,
    varying="uniform",
)
_r(
    "float isshadingcontext(string name)",
    "1 if shading runs in the named context",
    varying="uniform",
)

_PARSED: dict[str, tuple[Signature, ...]] = {}
BUILTINS: tuple[Signature, ...]  # (made by the module's __getattr__ when first read)


def _signatures(name: str) -> tuple[Signature, ...]:
    got = _PARSED.get(name)
    if got is None:
        got = _PARSED[name] = tuple(
            parse_prototype(text, doc=doc, section=section, **props)
            for _name, text, doc, section, props in _ENTRIES_BY_NAME.get(name, ()))
    return got


def __getattr__(attr: str) -> tuple[Signature, ...]:
    """``BUILTINS``: every signature in table order, parsed on first use."""
    if attr != "BUILTINS":
        raise AttributeError(f"module {__name__!r} has no attribute {attr!r}")
    seen: dict[str, int] = {}
    table = []
    for name, *_ in _ENTRIES:
        i = seen[name] = seen.get(name, -1) + 1
        table.append(_signatures(name)[i])
    globals()["BUILTINS"] = got = tuple(table)
    return got


def signatures(name: str) -> tuple[Signature, ...]:
    """``overloads(name)`` as the shared tuple (not a copy: the caller must not change it)."""
    return _PARSED.get(name) or _signatures(name)


def overloads(name: str) -> list[Signature]:
    """The signatures of builtin ``name`` in priority order (empty when not a builtin)."""
    return list(_signatures(name))


def is_builtin(name: str) -> bool:
    return name in _ENTRIES_BY_NAME


def all_names() -> list[str]:
    """Every builtin function name, in table order (for "did you mean" suggestions)."""
    return list(_ENTRIES_BY_NAME)


def is_lowered(name: str) -> bool:
    """Whether lowering replaces builtin ``name`` (its first signature's ``lowered``),
    without parsing its prototypes (the back ends' registries check it at import)."""
    return bool(_ENTRIES_BY_NAME[name][0][4].get("lowered", False))


# --- Constants (RISpec 15.1) ----------------------------------------------------------------
# null: the RSL 2.0 co-shader handle of no shader (a handle's value is its co-shader's
# index, 1-based, sema/coshaders.py)
CONSTANTS: dict[str, Type] = {"PI": FLOAT, "null": SHADER}  # name -> type (uniform, read-only)
CONSTANT_VALUES: dict[str, float] = {"PI": math.pi, "null": 0.0}
CONSTANT_OSL: dict[str, str] = {"PI": "M_PI", "null": "0"}  # stdosl.h spelling


# --- Global variables (RISpec 3.2 chapter 12, tables 12.1-12.5; seed table) -----------------
def _v(t: Type, doc: str, *, w: bool = False, u: bool = False, only_in: str | None = None):
    return GlobalVar(t, varying=not u, writable=w, only_in=only_in, doc=doc)


_SURFACE_GEOM = {
    "dPdu": _v(VECTOR, "derivative of P along u"),
    "dPdv": _v(VECTOR, "derivative of P along v"),
    "Ng": _v(NORMAL, "true geometric normal"),
    "u": _v(FLOAT, "surface parameter u"),
    "v": _v(FLOAT, "surface parameter v"),
    "du": _v(FLOAT, "change in u between shading samples"),
    "dv": _v(FLOAT, "change in v between shading samples"),
    "s": _v(FLOAT, "texture coordinate s"),
    "t": _v(FLOAT, "texture coordinate t"),
}
_TIME = {
    "ncomps": _v(FLOAT, "number of colour components", u=True),
    "time": _v(FLOAT, "current shutter time", u=True),
    "dtime": _v(FLOAT, "time covered by this shading sample", u=True),
}
_EYE = {"E": _v(POINT, "position of the eye", u=True)}
_LIT_IN = {
    "L": _v(
        VECTOR, "incoming light direction (toward the surface from the light)", only_in=ILLUMINANCE
    ),
    "Cl": _v(COLOR, "incoming light colour", only_in=ILLUMINANCE),
    "Ol": _v(COLOR, "incoming light opacity", only_in=ILLUMINANCE),
}

# Table 12.1. Cs/Os/P/N are writable too: the seed ("changing P displaces the surface,
# changing N yields bump mapping") and RISpec's own example `Cs = Ci * ...` (section 14).
_SURFACE: dict[str, GlobalVar] = {
    "Cs": _v(COLOR, "surface colour", w=True),
    "Os": _v(COLOR, "surface opacity", w=True),
    "P": _v(POINT, "surface position", w=True),
    "N": _v(NORMAL, "surface shading normal", w=True),
    **_SURFACE_GEOM,
    **_LIT_IN,
    **_EYE,
    "I": _v(VECTOR, "incident ray direction, P - E (not normalized)"),
    **_TIME,
    "dPdtime": _v(VECTOR, "change of P per unit time (motion blur)"),
    "Ci": _v(COLOR, "resulting colour", w=True),
    "Oi": _v(COLOR, "resulting opacity", w=True),
}
# Table 12.2. P..t describe the light's own surface (area lights). Cl/Ol are outputs anywhere
# (an ambient light sets Cl with no illuminate); L exists only inside illuminate/solar.
_LIGHT: dict[str, GlobalVar] = {
    "P": _v(POINT, "surface position on the light"),
    "N": _v(NORMAL, "shading normal on the light"),
    **_SURFACE_GEOM,
    "L": _v(VECTOR, "outgoing light direction, from the light to Ps", only_in=ILLUMINATE),
    "Ps": _v(POINT, "position being illuminated"),
    **_EYE,
    **_TIME,
    "Cl": _v(COLOR, "outgoing light colour", w=True),
    "Ol": _v(COLOR, "outgoing light opacity", w=True),
}
# Table 12.3, plus L/Cl/Ol in illuminance loops (volume shaders may use illuminance).
_VOLUME: dict[str, GlobalVar] = {
    "P": _v(POINT, "light ray end point"),
    "I": _v(VECTOR, "ray direction (pointing toward P)"),
    **_EYE,
    "Ci": _v(COLOR, "ray colour; set to the attenuated colour", w=True),
    "Oi": _v(COLOR, "ray opacity; set to the attenuated opacity", w=True),
    **_TIME,
    **_LIT_IN,
}
# Table 12.4.
_DISPLACEMENT: dict[str, GlobalVar] = {
    "P": _v(POINT, "surface position; set to the displaced position", w=True),
    "N": _v(NORMAL, "shading normal; set to the displaced normal", w=True),
    **_SURFACE_GEOM,
    "I": _v(VECTOR, "incident ray direction"),
    **_EYE,
    **_TIME,
    "dPdtime": _v(VECTOR, "change of P per unit time (motion blur)"),
}
# Table 12.5.
_IMAGER: dict[str, GlobalVar] = {
    "P": _v(POINT, "pixel raster position"),
    "Ci": _v(COLOR, "pixel colour", w=True),
    "Oi": _v(COLOR, "pixel opacity", w=True),
    "alpha": _v(FLOAT, "fractional pixel coverage; set to the new coverage", w=True),
    **_TIME,
}

GLOBALS: dict[str, dict[str, GlobalVar]] = {
    "surface": _SURFACE,
    "light": _LIGHT,
    "displacement": _DISPLACEMENT,
    "volume": _VOLUME,
    "imager": _IMAGER,
    "class": _SURFACE,  # RSL 2.0 class shaders: methods see the surface globals
}


def global_var(kind: str, name: str) -> GlobalVar | None:
    """The global ``name`` in a shader of ``kind`` (None when that kind has no such global)."""
    return GLOBALS.get(kind, {}).get(name)
