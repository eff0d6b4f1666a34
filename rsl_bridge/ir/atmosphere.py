"""An atmosphere (a volume shader, RISpec 3.2 section 9.1.3) applied to a surface's colour
along the eye ray, in exact mode: one IR shader that runs the surface, then the volume.

Contract
- :func:`attach_atmosphere` takes a lowered surface shader and a lowered volume shader
  (freshly lowered for this call: the volume's IR is adopted and changed in place) and
  returns a new surface ``Shader`` whose body is the surface's statements followed by the
  volume's body in a block of its own (its locals cannot clash with the surface's). The
  globals are shared by name, as a renderer hands the surface's results to the
  atmosphere: the volume's ``Ci`` and ``Oi`` are the colour and opacity the surface set,
  ``P`` the surface point (the ray's end), ``I = P - E`` RSL's unnormalised incident
  vector, whose length is the distance the light travels to the eye, ``E`` the eye.
  The volume's references to globals are rebound to the surface's ``Var`` objects.
- The volume's parameters are renamed ``<volume>_<name>`` (``fog_distance``), so they
  never clash with the surface's: those are the Script-node sockets and the names
  ``params`` take. A volume function whose name a surface function has is renamed the
  same way (a RISpec built-in's definition, ``ir/stdlib.sl``, is shared instead).
- Both back ends read the result like any surface shader: the OSL writer appends the
  volume's code to the surface's, the reference evaluator runs the same statements.
- Refused (``None`` after E4008): a shader that is not a surface, a volume file's shader
  that is not a volume, a surface body with a top-level ``return`` (it would skip the
  atmosphere).

Imports only ``ir`` nodes and walks; runs no front end.
"""

from __future__ import annotations

from ..diagnostics import Reporter
from . import nodes as N
from .walk import exprs_of, has_return, walk_expr, walk_stmts


def attach_atmosphere(surface: N.Shader, volume: N.Shader,
                      reporter: Reporter) -> N.Shader | None:
    """The surface with ``volume`` applied to its result (see the module docstring)."""
    if surface.kind != "surface":
        reporter.report("E4008", shader=surface.name, reason=f"it is a {surface.kind} "
                        "shader; only a surface's colour travels along an eye ray")
        return None
    if volume.kind != "volume":
        reporter.report("E4008", shader=surface.name, reason=f"'{volume.name}' is a "
                        f"{volume.kind} shader, not a volume shader")
        return None
    if has_return(surface.body):
        reporter.report("E4008", shader=surface.name, reason="its body returns early, "
                        "which would skip the atmosphere")
        return None
    rebind_globals(volume, surface.globals)
    for p in volume.params:
        p.var.name = f"{volume.name}_{p.var.name}"
    functions = merge_functions(surface, volume)
    body = N.Block(0, surface.source, list(surface.body.stmts) + [
        N.Block(0, volume.source, list(volume.body.stmts))])
    return N.Shader(
        kind=surface.kind, name=surface.name, params=surface.params + volume.params,
        body=body, functions=functions,
        globals={**volume.globals, **surface.globals},
        globals_read=surface.globals_read | volume.globals_read,
        globals_written=surface.globals_written | volume.globals_written,
        builtins=surface.builtins | volume.builtins,
        uses_lights=surface.uses_lights or volume.uses_lights, source=surface.source)


def rebind_globals(volume: N.Shader, shared: dict[str, N.Var]) -> None:
    """Point the (volume or displacement) shader's references to globals at the surface's Vars of the same name."""
    roots = [p.default for p in volume.params if p.default is not None]
    bodies = [volume.body] + [fn.body for fn in volume.functions]
    for body in bodies:
        for st in walk_stmts(body):
            roots.extend(exprs_of(st))
    for root in roots:
        for e in walk_expr(root):
            if isinstance(e, N.Ref) and e.var.kind == "global" and e.var.name in shared:
                e.var = shared[e.var.name]
    for name in list(volume.globals):
        if name in shared:  # (a global only the volume uses keeps its own Var)
            volume.globals[name] = shared[name]


def merge_functions(surface: N.Shader, volume: N.Shader) -> list[N.Function]:
    """The surface's functions, then the other shader's (renamed ``<shader>_<name>`` where
    a surface function has the name; a shared RISpec definition is kept once)."""
    taken = {fn.name: fn for fn in surface.functions}
    out = list(surface.functions)
    for fn in volume.functions:
        other = taken.get(fn.name)
        if other is not None and fn.stdlib and other.stdlib:
            continue  # the same RISpec definition: the surface's copy serves both
        if other is not None:
            fn.name = f"{volume.name}_{fn.name}"
        taken[fn.name] = fn
        out.append(fn)
    return out
