"""Light shaders bound to a rig, and which lights a loop reaches: shared by both back ends.

Input: a ``rig.Rig`` and a resolver from rig light to lowered light shader (the pipeline
provides it: ``stdlights.sl`` for the standard lights, or the light's own .sl file).
Output: for each rig light, a ``LightShader``: the light's IR and its parameter values,
the rig's, else the light shader's default folded to a constant (a light's "shader"
space is the world here, so ``point "shader" (0,0,0)`` is the origin).
The OSL writer writes one function per light shader, the reference evaluator runs the
same IR per light; both select lights with :func:`category_ok` / :func:`reaching`.
A light shader with a ``float __sample`` parameter (``arealight``) is *sampled*: each
light loop runs it :func:`sample_count` times, ``__sample`` = 0, 1, ..., each run one
stratified point of the light (docs/design.md, "Area lights"); ``__sample`` is no socket.
A light shader that reads ``P`` (RenderMan's area light, run over the points of its own
geometry) has no geometry here (``P`` is 0) and is not sampled: W4010 says so.
This module never runs the front end.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from functools import lru_cache

from ..diagnostics import Reporter
from ..records import node
from ..rig import Light, Rig, osl_name
from ..sema.types import Type
from . import nodes as N
from .walk import walk_stmts


@node
class LightShader:
    light: Light
    index: int
    shader: N.Shader
    values: dict[str, object]  # every parameter of the light shader, folded
    ambient: bool  # no illuminate/solar: contributes to ambient() only
    solar: bool

    @property
    def prefix(self) -> str:
        return f"{sanitize(self.light.name)}_"

    @property
    def sampled(self) -> bool:
        """Whether the light loop runs this light once per stratified sample point."""
        return any(p.var.name == SAMPLE_PARAM for p in self.shader.params)


#: The parameter a sampled light reads its sample index from (set by the light loop).
SAMPLE_PARAM = "__sample"


def socket_params(shader: N.Shader) -> list[N.Param]:
    """A light shader's parameters that are sockets and rig values (not ``__sample``)."""
    return [p for p in shader.params if p.var.name != SAMPLE_PARAM]


def sample_grid(samples: float) -> tuple[int, int]:
    """(nu, nv) of a sampled light's grid for its ``samples`` parameter, as
    ``arealight`` computes it: k = max(samples, 1), nu = ceil(sqrt(k)), nv = ceil(k / nu)."""
    k = max(float(samples), 1.0)
    nu = math.ceil(math.sqrt(k))
    return nu, math.ceil(k / nu)


def sample_count(u: LightShader) -> int:
    """How many points a light loop samples ``u`` at (1 for a light that is not sampled)."""
    if not u.sampled:
        return 1
    nu, nv = sample_grid(float(u.values.get("samples", 1.0)))  # type: ignore[arg-type]
    return nu * nv


@lru_cache(maxsize=512)
def sanitize(name: str) -> str:
    """``rig.osl_name(name)``, remembered: every light field and socket the writer names
    asks it (a pure function of the name)."""
    return osl_name(name)  # the rig reader checks that these are unique


#: id of a standard light shader -> (the shader, its folded defaults, ambient, solar):
#: what :func:`bind` reads off a light shader alone, kept for the process's built-in
#: lights (``standard`` of bind; their IR is made once and never changed)
_KEPT: dict[int, tuple[N.Shader, dict[str, object], bool, bool]] = {}


def bind(rig: Rig, reporter: Reporter,
         resolve: Callable[[Light], N.Shader | None],
         standard: Mapping[str, N.Shader] | None = None) -> list[LightShader]:
    """One ``LightShader`` per rig light that ``resolve`` finds (it reports why not
    otherwise), with every parameter's value: the rig's, else the folded default.
    ``standard``: the process's standard light shaders, whose defaults and kinds
    (ambient, solar) are read once and kept (``_KEPT``)."""
    out: list[LightShader] = []
    for i, light in enumerate(rig.lights):
        shader = resolve(light)
        if shader is None:
            continue
        own = _shader_facts(shader, light, reporter, standard)
        if own is None:
            continue
        defaults, ambient, solar = own
        values = dict(defaults)
        for name, value in light.params.items():
            if name in values:
                values[name] = coerce(value, _param_type(shader, name))
        if "P" in shader.globals_read and not any(p.var.name == SAMPLE_PARAM
                                                  for p in shader.params):
            reporter.report("W4010", light=light.name, shader=shader.name)
        out.append(LightShader(light, i, shader, values, ambient, solar))
    return out


def _param_type(shader: N.Shader, name: str) -> Type:
    return next(p.var.ty for p in shader.params if p.var.name == name)


def _shader_facts(shader: N.Shader, light: Light, reporter: Reporter,
                  standard: Mapping[str, N.Shader] | None
                  ) -> tuple[dict[str, object], bool, bool] | None:
    """(every parameter's folded default, ambient, solar) of ``shader``: kept for a
    standard light; E4002 for a default that is not constant and that the rig does not
    give (its value then zero)."""
    got = _KEPT.get(id(shader))
    if got is not None and got[0] is shader:
        return got[1], got[2], got[3]
    defaults: dict[str, object] = {}
    constant = True
    for p in shader.params:
        folded = fold(p.default) if p.default is not None else zero_value(p.var.ty)
        if folded is None:
            constant = False
            if p.var.name not in light.params:
                reporter.report("E4002", shader=light.shader, reason=f"the default of "
                                f"'{p.var.name}' is not a constant; give it in the rig")
            folded = zero_value(p.var.ty)
        defaults[p.var.name] = folded
    stmts = list(walk_stmts(shader.body))
    ambient = not any(isinstance(s, N.Illuminate | N.Solar) for s in stmts)
    solar = any(isinstance(s, N.Solar) for s in stmts)
    if constant and standard is not None and standard.get(shader.name) is shader:
        _KEPT[id(shader)] = (shader, defaults, ambient, solar)
    return defaults, ambient, solar


def category_ok(cat: N.Expr | None, light: Light) -> bool:
    """RSL category matching (RISpec 3.2 section 15.6): "name" selects the lights whose
    ``__category`` lists name, "-name" the others; a non-constant category keeps all."""
    if cat is None or not isinstance(cat, N.Const) or not isinstance(cat.value, str):
        return True
    return light.in_category(cat.value)


def reaching(loop: N.Illuminance, lights: list[LightShader]) -> list[LightShader]:
    """The lights an illuminance loop iterates over: not ambient, category admitted."""
    return [u for u in lights if not u.ambient and category_ok(loop.category, u.light)]


def coerce(value: object, ty: Type) -> object:
    if ty.is_triple and isinstance(value, int | float):
        return (float(value),) * 3
    if ty.is_triple and isinstance(value, list | tuple):
        return tuple(float(x) for x in value)
    if ty.is_float and isinstance(value, int | float):
        return float(value)
    return value


def zero_value(ty: Type) -> object:
    if ty.is_triple:
        return (0.0, 0.0, 0.0)
    if ty.base == "string":
        return ""
    if ty.base == "matrix":
        return tuple(float(i % 5 == 0) for i in range(16))
    return 0.0


_FOLD1 = {"radians": math.radians, "degrees": math.degrees, "cos": math.cos,
          "sin": math.sin, "sqrt": math.sqrt}


def fold(e: N.Expr | None) -> object | None:
    """A constant expression's value (floats, strings, triples); None when not constant.

    ``point "shader"/"world"/"current" (...)`` folds to its tuple (for lights and for
    parameter sockets the caller decides what the space means)."""
    if e is None:
        return None
    if isinstance(e, N.Const):
        return e.value
    if isinstance(e, N.Convert):
        inner = fold(e.value)
        if isinstance(inner, float) and e.ty.is_triple:
            return (inner,) * 3
        if isinstance(inner, float) and e.ty.base == "matrix":
            return tuple(inner if i % 5 == 0 else 0.0 for i in range(16))
        return inner if isinstance(inner, tuple) and e.ty.is_triple else None
    if isinstance(e, N.ArrayLit):
        items = [fold(i) for i in e.items]
        return None if any(i is None for i in items) else items
    if isinstance(e, N.Construct):
        items = [fold(i) for i in e.items]
        if all(isinstance(i, float) for i in items):
            return tuple(items)  # type: ignore[arg-type]
        return None
    if isinstance(e, N.SpaceTo) and isinstance(e.space, N.Const):
        if e.space.value in ("shader", "world", "current", "object"):
            return fold(e.value)
        return None
    if isinstance(e, N.Unary) and e.op == "-":
        inner = fold(e.value)
        if isinstance(inner, float):
            return -inner
        if isinstance(inner, tuple):
            return tuple(-x for x in inner)
        return None
    if isinstance(e, N.Call) and e.name in _FOLD1 and len(e.args) == 1:
        inner = fold(e.args[0])
        return _FOLD1[e.name](inner) if isinstance(inner, float) else None
    if isinstance(e, N.Binary) and e.op in "+-*/":
        a, b = fold(e.left), fold(e.right)
        if isinstance(a, float) and isinstance(b, float):
            if e.op == "/" and b == 0:
                return 0.0
            return {"+": a + b, "-": a - b, "*": a * b, "/": a / b if b else 0.0}[e.op]
    return None
