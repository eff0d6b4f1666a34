"""Lowering of the ``gather`` statement (PRMan 11+, Pixie) into ``nodes.Gather``.

Contract
- input: the AST ``Gather`` (type-checked: category string, P point, dir vector, angle
  and samples floats, options any), output: one ``nodes.Gather`` statement.
- The category must be the constant ``"illuminance"`` (E4009 otherwise).
- Trailing ``"name", value`` pairs: ``"maxdist"`` bounds the rays; the names of
  :data:`OUTPUTS` are output variables set for each ray that hits (E4010 when the
  variable's type does not fit); the sampling controls of :data:`DROPPED` are ignored
  (W4007); any other name (``"surface:Oi"``, a parameter of the surface hit, ...) has no
  answer, because the shader of the surface hit is not run in Cycles: W4008, and the
  variable is left unchanged.
- The meaning of each output (both back ends): ``"surface:Ci"``, ``"surface:Cs"`` the
  hit object's colour; ``"ray:length"`` the hit distance; ``"ray:origin"`` P;
  ``"ray:direction"`` the ray's unit direction; ``"primitive:P"`` the hit point;
  ``"primitive:N"``, ``"primitive:Ng"`` the shading and geometric normals at the hit,
  turned toward the ray's origin (Cycles reports them so).
"""

from __future__ import annotations

from typing import Any

from ..syntax import ast as A
from . import nodes as N
from .walk import root_var

#: output name -> the RSL types its variable may have
_TRIPLE = ("point", "vector", "normal", "color")
OUTPUTS: dict[str, tuple[str, ...]] = {
    "surface:Ci": ("color",), "surface:Cs": ("color",), "ray:length": ("float",),
    "ray:origin": _TRIPLE, "ray:direction": _TRIPLE, "primitive:P": _TRIPLE,
    "primitive:N": _TRIPLE, "primitive:Ng": _TRIPLE,
}
DROPPED = ("samplebase", "distribution", "label", "subset", "bias", "hitmode",
           "hitsides", "raytype", "othreshold", "volume", "maxsamples")


def lower_gather(low: Any, s: A.Gather, line: int, file: str) -> list[N.Stmt]:
    """``s`` as a ``nodes.Gather`` (``low`` is the running ``lower.Lowerer``)."""
    cat = s.category
    if not (isinstance(cat, A.StringLit) and cat.value == "illuminance"):
        what = f'"{cat.value}"' if isinstance(cat, A.StringLit) else "computed at run time"
        low.rep.report("E4009", cat.span, category=what)
        return []
    from ..sema.types import FLOAT

    g = N.Gather(line, file, low.expr(s.position, None), low.expr(s.direction, None),
                 low.expr(s.angle, FLOAT), low.expr(s.samples, FLOAT))
    opts = s.options
    for i in range(0, len(opts) - 1, 2):
        key, value = opts[i], opts[i + 1]
        name = key.value if isinstance(key, A.StringLit) else None
        if name == "maxdist":
            g.maxdist = low.expr(value, FLOAT)
        elif name in OUTPUTS:
            target = low.expr(value, None)
            if root_var(target) is None:
                low.rep.report("E4010", value.span, name=name, type="a value",
                               expected=" or ".join(OUTPUTS[name]))
            elif target.ty.base not in OUTPUTS[name] or target.ty.is_array:
                low.rep.report("E4010", value.span, name=name, type=str(target.ty),
                               expected=" or ".join(OUTPUTS[name]))
            else:
                g.outputs.append((name, target))
        elif name in DROPPED:
            low.rep.report("W4007", key.span, function="gather", option=name)
        else:
            low.rep.report("W4008", key.span, name=name or "(computed at run time)",
                           answered=", ".join(OUTPUTS))
    g.body = low.block(s.body)
    g.other = low.block(s.other) if s.other is not None else None
    return [g]
