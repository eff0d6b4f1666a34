"""Light shaders of a rig, lowered to IR once.

Input: a ``rig.Rig``. Output: for each rig light, a ``LightShader`` — the light's IR
(``stdlights.sl`` for the standard lights, or the light's own .sl file) and its parameter
values: the rig's, else the light shader's default folded to a constant (a light's
"shader" space is the world here, so ``point "shader" (0,0,0)`` is the origin).
Both back ends use these: the OSL writer writes one function per light shader, the
reference evaluator runs the same IR per light.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from ..diagnostics import Reporter
from ..rig import Light, Rig, osl_name
from ..sema.types import Type
from . import nodes as N
from .lower import lower, walk_stmts

STDLIGHTS_PATH = Path(__file__).with_name("stdlights.sl")


@dataclass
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


def sanitize(name: str) -> str:
    return osl_name(name)  # the rig reader checks that these are unique


def _load(path: Path, reporter: Reporter, display: str) -> dict[str, N.Shader]:
    from ..pipeline import front_end_path

    fe = front_end_path(path)
    reporter.extend([d for d in fe.diagnostics if d.is_error])
    if not fe.ok or fe.checked is None:
        return {}
    return {sh.name: sh for sh in lower(fe.checked, Reporter(), fe.smap) if sh.kind == "light"}


@lru_cache(maxsize=1)
def standard_lights() -> dict[str, N.Shader]:
    rep = Reporter()
    got = _load(STDLIGHTS_PATH, rep, "<stdlights>")
    if rep.has_errors:  # pragma: no cover - guarded by a test
        raise RuntimeError("stdlights.sl does not check")
    return got


def light_shaders(rig: Rig, reporter: Reporter, base_dir: Path | None = None) -> list[LightShader]:
    out: list[LightShader] = []
    std = standard_lights()
    for i, light in enumerate(rig.lights):
        shader = std.get(light.shader)
        if shader is None and light.shader.endswith(".sl"):
            path = Path(light.shader)
            if not path.is_absolute() and base_dir is not None:
                path = base_dir / path
            if not path.exists():
                reporter.report("E4004", name=light.shader, searched=str(path))
                continue
            found = _load(path, reporter, light.shader)
            if not found:
                reporter.report("E4002", shader=light.shader, reason="the file has no light "
                                "shader that checks")
                continue
            shader = next(iter(found.values()))
        if shader is None:
            reporter.report("E4004", name=light.shader, searched="the standard lights")
            continue
        values = {}
        given = light.params
        for p in shader.params:
            if p.var.name in given:
                values[p.var.name] = coerce(given[p.var.name], p.var.ty)
            else:
                folded = fold(p.default) if p.default is not None else zero_value(p.var.ty)
                if folded is None:
                    reporter.report("E4002", shader=light.shader, reason=f"the default of "
                                    f"'{p.var.name}' is not a constant; give it in the rig")
                    folded = zero_value(p.var.ty)
                values[p.var.name] = folded
        stmts = list(walk_stmts(shader.body))
        ambient = not any(isinstance(s, N.Illuminate | N.Solar) for s in stmts)
        solar = any(isinstance(s, N.Solar) for s in stmts)
        out.append(LightShader(light, i, shader, values, ambient, solar))
    return out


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
