"""Message passing between the shaders of one material (RISpec 3.2 section 15.8),
answered at translation time: ``displacement()``, ``atmosphere()``, ``incident()`` and
``opposite()``; and the displacement shader a surface's ``displacement()`` reads, run
before the surface.

Contract
- :func:`attach_displacement` returns a new surface ``Shader`` whose body is the
  displacement shader's statements, in a block of its own, then the surface's: RenderMan
  runs a primitive's displacement before its surface, so the surface sees the displaced
  ``P`` and ``N`` and the displacement's output parameters; globals are shared by name,
  the displacement's parameters renamed ``<displacement>_<name>`` (sockets). Refused
  (None after E4017): a shader that is not a surface, a file's shader that is not a
  displacement shader, a displacement body with a top-level ``return``.
- :func:`answer_messages` replaces each call ``f("name", v)`` of a shader's statements and
  functions, ``f`` one of :data:`MESSAGES`, by the answer for the shaders present:
  ``displacement`` reads the displacement shader's parameter ``name`` (its value once the
  displacement ran: an output parameter gives what it computed); ``atmosphere`` and, from
  a surface, ``incident`` read the atmosphere's parameter (the atmosphere is the volume
  the eye ray crossed to reach the surface; it runs after the surface, so an output
  parameter gives its default); ``opposite``, from a surface, reads the interior
  volume's parameter (``--interior``: the volume on the other side of the surface,
  inside the closed object; its value as given); ``incident``, ``atmosphere`` and
  ``opposite`` in a volume shader have no answer. An answer is
  a call of a small IR function ``rsl_<f>_<name>(output v)`` that sets ``v`` and returns
  1 (it captures the parameter's Var, as a class method captures a member: both back
  ends run it unchanged). No answer: the call becomes 0 and ``v`` is left alone, with
  W4013 saying why. The parameter must have v's type, or be among point/vector/normal,
  or be a float read into a triple (as ``lightsource()`` allows). A name that is not a
  string literal is E4016.

Imports only ``ir`` nodes and walks; runs no front end.
"""

from __future__ import annotations

import re

from ..diagnostics import Reporter
from ..sema.types import FLOAT
from . import nodes as N
from .atmosphere import merge_functions, rebind_globals
from .walk import facts, has_return, plain_body, replace_calls

MESSAGES = ("displacement", "atmosphere", "incident", "opposite")
_MESSAGE_SET = frozenset(MESSAGES)


def params_by_name(sh: N.Shader | None) -> dict[str, N.Var]:
    """A peer shader's parameters by their RSL names (before any renaming)."""
    return {p.var.name: p.var for p in sh.params} if sh is not None else {}


def attach_displacement(surface: N.Shader, disp: N.Shader,
                        reporter: Reporter) -> N.Shader | None:
    """``surface`` running ``disp`` first (see the module docstring)."""
    if surface.kind != "surface":
        reporter.report("E4017", shader=surface.name, reason=f"it is a {surface.kind} "
                        "shader; a displacement shader runs before a surface")
        return None
    if disp.kind != "displacement":
        reporter.report("E4017", shader=surface.name, reason=f"'{disp.name}' is a "
                        f"{disp.kind} shader, not a displacement shader")
        return None
    if has_return(disp.body):
        reporter.report("E4017", shader=surface.name, reason=f"'{disp.name}' returns "
                        "early, which would skip the surface")
        return None
    rebind_globals(disp, surface.globals)
    for p in disp.params:
        p.var.name = f"{disp.name}_{p.var.name}"
    body = N.Block(0, surface.source, [N.Block(0, disp.source, list(disp.body.stmts)),
                                       *surface.body.stmts])
    return N.Shader(
        kind=surface.kind, name=surface.name, params=surface.params + disp.params,
        body=body, functions=merge_functions(surface, disp),
        globals={**disp.globals, **surface.globals},
        globals_read=surface.globals_read | disp.globals_read,
        globals_written=surface.globals_written | disp.globals_written,
        builtins=surface.builtins | disp.builtins,
        uses_lights=surface.uses_lights or disp.uses_lights, source=surface.source)


def answer_messages(sh: N.Shader, peers: dict[str, tuple[str, dict[str, N.Var]] | None],
                    reporter: Reporter) -> None:
    """Answer ``sh``'s message calls in place. ``peers``: message -> (the peer's name,
    its parameters by RSL name), or None when no shader present answers it."""
    bodies = [sh.body] + [fn.body for fn in sh.functions]
    asking = bodies[1:] if plain_body(sh) else bodies  # (its functions' facts are read)
    if all(_MESSAGE_SET.isdisjoint(facts(body).calls) for body in asking):
        return  # the usual case: no message call, so no rewriting walk (issue 16)
    made: dict[tuple[str, str, str], N.Function] = {}

    def answer(call: N.Call, st: N.Stmt) -> N.Expr | None:
        if call.name not in MESSAGES or len(call.args) != 2:
            return None
        name_arg, out = call.args
        if not isinstance(name_arg, N.Const) or not isinstance(name_arg.value, str):
            d = reporter.report("E4016", function=call.name)
            d.where = (st.file or sh.source, st.line or 1, 1)
            return N.Const(FLOAT, False, 0.0)
        name = name_arg.value
        found = _source(call.name, name, out.ty, sh.kind, peers.get(call.name))
        if isinstance(found, str):
            d = reporter.report("W4013", function=call.name, name=name, reason=found)
            d.where = (st.file or sh.source, st.line or 1, 1)
            return N.Const(FLOAT, False, 0.0)
        key = (call.name, name, str(out.ty))
        fn = made.get(key)
        if fn is None:
            fn = made[key] = _answer_function(call.name, name, out.ty, found)
        return N.CallUser(FLOAT, True, fn, [out])

    for body in bodies:
        replace_calls(body, answer)
    sh.functions.extend(made.values())


def _source(message: str, name: str, ty, kind: str,
            peer: tuple[str, dict[str, N.Var]] | None) -> N.Var | str:
    """The Var answering ``message(name, v)`` with v of type ``ty``, or why none does."""
    if peer is None:
        if message == "displacement":
            return "no displacement shader is given (rsl2osl --displacement FILE.sl)"
        if kind == "volume":
            return "a volume shader's own incident and opposite volumes are not modelled"
        if message == "opposite":
            return "no interior volume shader is given (rsl2osl --interior FILE.sl)"
        return "no atmosphere is given (rsl2osl --atmosphere FILE.sl)"
    owner, params = peer
    var = params.get(name)
    if var is None:
        return f"'{owner}' has no parameter '{name}'"
    if not (var.ty == ty or (var.ty.is_pointlike and ty.is_pointlike)
            or (var.ty.is_float and ty.is_triple)):
        return f"'{owner}''s parameter '{name}' is a {var.ty}, not a {ty}"
    return var


def _answer_function(message: str, name: str, ty, var: N.Var) -> N.Function:
    """``float rsl_<message>_<name>(output T v) { v = <var>; return 1; }``."""
    v = N.Var("v", ty, "formal", True, True)
    value: N.Expr = N.Ref(var.ty, var.varying, var)
    if value.ty != ty:
        value = N.Convert(ty, var.varying, value)
    tag = re.sub(r"\W", "_", name)
    body = N.Block(0, "", [N.Assign(0, "", N.Ref(ty, True, v), value),
                           N.Return(0, "", N.Const(FLOAT, False, 1.0))])
    return N.Function(f"rsl_{message}_{tag}_{ty.base}", FLOAT, [v], body)
