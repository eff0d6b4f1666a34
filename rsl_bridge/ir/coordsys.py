"""Named coordinate systems: spaces that are not RSL's standard ones.

RenderMan shaders name spaces the scene defines with ``RiCoordinateSystem``:
``transform("projector", P)``, ``point "shadowcamera" (0, 0, 0)``. Here a named space is
a string CONSTANT in a space position (an argument of ``transform``, ``vtransform`` or
``ntransform``, or the space of a ``point``/``vector``/``normal``/``matrix`` cast) that is
not one of :data:`STANDARD_SPACES`. Its matrix (the named space to world, in RenderMan's
row-vector convention) comes, at render time, from a Blender object of that name or from
the rig's ``[coordsys.NAME]`` (rsl_bridge.rig); docs/compat.md, "Named coordinate systems".

- :func:`named_spaces`: the named spaces a shader uses (body, functions, parameter
  defaults), in first-use order: what a translation requires.
- :func:`space_name`: the named space an IR expression stands for, or None.
- :func:`map_lightsource`: inside a light shader, ``"lightsource"`` is the light's own
  space, which is its ``"shader"`` space; the IR is rewritten so both back ends agree.

No bpy here.
"""

from __future__ import annotations

from collections.abc import Iterator

from ..sema.lenient import SPACE_CALLS, STANDARD_SPACES
from . import nodes as N
from .walk import (
    exprs_of,
    facts,
    forget_facts,
    plain_body,
    plain_params,
    walk_expr,
    walk_stmts,
)

LIGHTSOURCE = "lightsource"


def space_name(e: N.Expr | None) -> str | None:
    """The named (non-standard) space that constant ``e`` names, else None."""
    if isinstance(e, N.Const) and isinstance(e.value, str) and e.value not in STANDARD_SPACES:
        return e.value
    return None


def _space_exprs(e: N.Expr) -> Iterator[N.Expr]:
    """The expressions in space positions of ``e`` and its sub-expressions."""
    for x in walk_expr(e):
        if isinstance(x, N.SpaceTo):
            yield x.space
        elif isinstance(x, N.Call) and x.name in SPACE_CALLS:
            yield from (a for a in x.args if a.ty.base == "string")


def _roots(sh: N.Shader) -> Iterator[N.Expr]:
    for p in sh.params:
        if p.default is not None:
            yield p.default
    for block in [sh.body, *(fn.body for fn in sh.functions)]:
        for s in walk_stmts(block):
            yield from exprs_of(s)


def named_spaces(sh: N.Shader) -> list[str]:
    """The named spaces ``sh`` uses, each once, in first-use order: its parameter
    defaults', then its body's and its functions' (``walk.facts``: the bodies' are read
    once per translation, a RISpec definition's with its template)."""
    out: dict[str, None] = {}
    for p in () if plain_params(sh) else sh.params:
        if p.default is not None:
            for e in _space_exprs(p.default):
                name = space_name(e)
                if name is not None:
                    out.setdefault(name, None)
    bodies = [fn.body for fn in sh.functions]
    for block in bodies if plain_body(sh) else [sh.body, *bodies]:
        for name in facts(block).spaces:
            out.setdefault(name, None)
    return list(out)


def map_lightsource(sh: N.Shader) -> None:
    """In a light shader, make ``"lightsource"`` spaces ``"shader"`` (in place)."""
    if sh.kind != "light":
        return
    changed = False
    for root in _roots(sh):
        for e in _space_exprs(root):
            if isinstance(e, N.Const) and e.value == LIGHTSOURCE:
                e.value = "shader"
                changed = True
    if changed:  # "lightsource" was a named space of the facts kept (walk.facts)
        for block in [sh.body, *(fn.body for fn in sh.functions)]:
            forget_facts(block)


def function_uses_named(fn: N.Function, _seen: frozenset[int] = frozenset()) -> bool:
    """Whether ``fn`` or a function it calls uses a named space (it then needs the
    translated globals, which hold the spaces' matrices)."""
    if id(fn) in _seen:
        return False
    if any(facts(fn.body).spaces):  # (as space_name: an empty name counts for none)
        return True
    return any(function_uses_named(c, _seen | {id(fn)}) for c in fn.callees)
