"""An atmosphere whose result is affine in ``Ci``, folded into a physical-mode surface's
closure for camera rays (README "Atmospheres"; docs/design.md).

RSL applies an atmosphere to the colour and opacity a surface hands along the eye ray.
In physical mode the surface's ``Ci`` is partly closures (``Kd * diffuse(Nf)`` lit by
Cycles), which have no value the volume could read. When the volume's result is affine
in ``Ci``, ``Ci' = a Ci + b`` per channel, with ``a``, ``b`` and ``Oi'`` computed from
``P``, ``I``, ``E``, ``Oi``, the parameters and anything else but ``Ci`` (RISpec's
``depthcue``: ``a = 1 - d``, ``b = d background``), the closure can carry it exactly:
``Cout = (a Ci_base + b) emission() + a closures + (1 - Oi') transparent()`` on camera
rays (``raytype("camera")``), the surface's own closure on every other ray, as RSL's
atmosphere acts on the eye ray alone. A RenderMan renderer composites each surface
sample after its atmosphere ran, so a transparent surface over another is also exact.

Contract
- :func:`affine_reason` says why a volume's body is not affine in ``Ci`` (None when it
  is): ``Ci`` flows only through ``+``, ``-``, negation, multiplication or division by
  values free of ``Ci``, ``mix(x, y, t)`` with ``t`` free of it, ``?:`` with a free
  condition, and assignments to colour locals and to ``Ci``; it never reaches a
  condition, a loop bound, another call, a component, or ``Oi``. The body writes no
  global but ``Ci`` and ``Oi`` and none of its parameters (the second run would see the
  first's), returns nowhere, lights nothing, and its functions do not read ``Ci`` or
  write ``Ci``/``Oi``.
- :func:`fold_atmosphere` returns the surface (its body unchanged; the volume's
  parameters and functions added) and the volume's body run twice in blocks of their own (the volume as ``ir/atmosphere.py`` attached it: its globals the
  surface's, its parameters renamed ``<volume>_<name>``): once on locals set to the
  surface's ``(Ci, Oi)`` and once on ``(Ci + 1, Oi)``. The first run's ``Ci`` is
  ``a Ci_base + b`` and its ``Oi`` is ``Oi'``; the difference of the two is ``a``. The
  runs and their three result locals are the :class:`AffineFold`, which the OSL writer
  writes after the body, with the output (outside the body, so physical mode's closure
  plan, which follows every read of ``Ci``, never sees these reads of its colour part).
  Both runs take the same branches, since no condition reads ``Ci``.

Imports only ``ir`` nodes and walks; runs no front end.
"""

from __future__ import annotations

import copy

from ..records import record
from ..sema.types import COLOR
from . import nodes as N
from .atmosphere import merge_functions
from .walk import assigned_vars, exprs_of, has_return, walk_expr, walk_stmts


@record(frozen=True)
class AffineFold:
    """The locals holding the folded atmosphere's results (see the module docstring)."""

    shader: str
    ci_at: N.Var  # Ci after the volume ran on (Ci, Oi): a Ci + b
    ci_plus: N.Var  # Ci after it ran on (Ci + 1, Oi): a (Ci + 1) + b
    oi_at: N.Var  # Oi after the first run
    # the two runs, written after the surface's body, before the output
    stmts: tuple[N.Stmt, ...] = ()


class _NotAffine(Exception):
    pass


_ORDER = ("<", ">", "<=", ">=", "==", "!=", "&&", "||")


def affine_reason(volume: N.Shader) -> str | None:
    """Why ``volume``'s body is not affine in ``Ci`` (see the module docstring), or None."""
    ci = volume.globals.get("Ci")
    written = volume.globals_written - {"Ci", "Oi"}
    if written:
        return f"it writes {', '.join(sorted(written))}"
    if has_return(volume.body):
        return "it returns early"
    assigned = assigned_vars(volume.body)
    for p in volume.params:
        if id(p.var) in assigned:
            return f"it assigns its parameter '{p.var.name}'"
    if volume.uses_lights:
        return "it gathers light (illuminance)"
    for fn in volume.functions:
        if "Ci" in fn.globals_read or fn.globals_written & {"Ci", "Oi"}:
            return f"its function {fn.name}() reads or writes Ci or Oi"
    if ci is None:
        return None
    tainted = {id(ci)}
    try:
        while True:  # a fixed point: a loop may carry Ci's dependence round to its top
            before = len(tainted)
            for st in walk_stmts(volume.body):
                _located(st, tainted, ci)
            if len(tainted) == before:
                return None
    except _NotAffine as exc:
        return str(exc)


def _located(st: N.Stmt, tainted: set[int], ci: N.Var) -> None:
    try:
        _statement(st, tainted, ci)
    except _NotAffine as exc:
        if str(exc).startswith("line ") or not st.line:
            raise
        raise _NotAffine(f"line {st.line}: {exc}") from None


def _statement(st: N.Stmt, tainted: set[int], ci: N.Var) -> None:
    if isinstance(st, N.Declare):
        if st.init is not None and _expr(st.init, tainted):
            _taint(st.var, tainted, st)
        return
    if isinstance(st, N.Assign):
        if not isinstance(st.target, N.Ref):
            for e in (st.target, st.value):
                if _expr(e, tainted):
                    raise _NotAffine(f"line {st.line}: Ci reaches a component or element")
            return
        if _expr(st.value, tainted):
            _taint(st.target.var, tainted, st)
        return
    for e in exprs_of(st):
        if _expr(e, tainted):
            raise _NotAffine(f"line {st.line}: Ci decides a condition or is passed on")


def _taint(var: N.Var, tainted: set[int], st: N.Stmt) -> None:
    if var.kind == "global" and var.name == "Oi":
        raise _NotAffine(f"line {st.line}: Oi depends on Ci")
    if not var.ty.is_triple or var.ty.is_array:
        raise _NotAffine(f"line {st.line}: Ci flows into '{var.name}', a {var.ty}")
    tainted.add(id(var))


def _expr(e: N.Expr, tainted: set[int]) -> bool:
    """Whether ``e`` depends on Ci (affinely); _NotAffine when not affinely."""
    if isinstance(e, N.Ref):
        return id(e.var) in tainted
    if isinstance(e, N.Const):
        return False
    if isinstance(e, N.Convert):
        inner = _expr(e.value, tainted)
        if inner and not (e.ty.is_triple and e.value.ty.is_triple):
            raise _NotAffine(f"Ci is converted to a {e.ty}")
        return inner
    if isinstance(e, N.Unary):
        inner = _expr(e.value, tainted)
        if inner and e.op != "-":
            raise _NotAffine(f"Ci is an operand of '{e.op}'")
        return inner
    if isinstance(e, N.Binary):
        return _binary(e, tainted)
    if isinstance(e, N.Select):
        if _expr(e.cond, tainted):
            raise _NotAffine("Ci decides a ?: condition")
        return _expr(e.then, tainted) | _expr(e.other, tainted)
    if isinstance(e, N.Call) and e.name == "mix" and len(e.args) == 3:
        x, y, t = e.args
        if _expr(t, tainted):
            raise _NotAffine("Ci is the weight of a mix()")
        return _expr(x, tainted) | _expr(y, tainted)
    name = e.name if isinstance(e, N.Call) else (
        e.func.name if isinstance(e, N.CallUser) else type(e).__name__)
    for sub in walk_expr(e):
        if isinstance(sub, N.Ref) and id(sub.var) in tainted:
            raise _NotAffine(f"Ci is passed to {name}()" if isinstance(
                e, N.Call | N.CallUser) else f"Ci is used in a {name}")
    return False


def _binary(e: N.Binary, tainted: set[int]) -> bool:
    left, right = _expr(e.left, tainted), _expr(e.right, tainted)
    if not (left or right):
        return False
    if e.op in _ORDER:
        raise _NotAffine(f"Ci is compared ('{e.op}')")
    if e.op in ("+", "-"):
        return True
    if e.op == "*" and not (left and right):
        return True
    if e.op == "/" and not right:
        return True
    raise _NotAffine(f"Ci is multiplied by itself or divides ('{e.op}')")


def fold_atmosphere(surface: N.Shader, volume: N.Shader) -> tuple[N.Shader, AffineFold]:
    """The surface with the volume run twice after it (see the module docstring); the
    caller has checked :func:`affine_reason`; ``volume`` is as ``attach_atmosphere``
    left it (its globals the surface's, its parameters renamed), which also refused a
    surface that returns early."""
    ci = surface.globals.get("Ci") or volume.globals.get("Ci") or N.Var("Ci", COLOR, "global")
    oi = surface.globals.get("Oi") or volume.globals.get("Oi") or N.Var("Oi", COLOR, "global")
    names = ("rsl_atm_Ci", "rsl_atm_Oi", "rsl_atm_Ci1", "rsl_atm_Oi1")
    ci_a, oi_a, ci_b, oi_b = (N.Var(n, COLOR, "local") for n in names)
    src = volume.source
    one = N.Const(COLOR, False, (1.0, 1.0, 1.0))
    stmts: list[N.Stmt] = [
        N.Declare(0, src, ci_a, N.Ref(COLOR, True, ci)),
        N.Declare(0, src, oi_a, N.Ref(COLOR, True, oi)),
        N.Block(0, src, [_rebound(volume.body, {id(ci): ci_a, id(oi): oi_a})]),
        N.Declare(0, src, ci_b, N.Binary(COLOR, True, "+", N.Ref(COLOR, True, ci), one)),
        N.Declare(0, src, oi_b, N.Ref(COLOR, True, oi)),
        N.Block(0, src, [_rebound(volume.body, {id(ci): ci_b, id(oi): oi_b})])]
    folded = N.Shader(
        kind=surface.kind, name=surface.name, params=surface.params + volume.params,
        body=surface.body, functions=merge_functions(surface, volume),
        globals={**volume.globals, **surface.globals, "Ci": ci, "Oi": oi},
        globals_read=surface.globals_read | volume.globals_read | {"Ci", "Oi"},
        globals_written=surface.globals_written,
        builtins=surface.builtins | volume.builtins,
        uses_lights=surface.uses_lights, source=surface.source)
    return folded, AffineFold(volume.name, ci_a, ci_b, oi_a, tuple(stmts))


def _rebound(body: N.Block, to: dict[int, N.Var]) -> N.Block:
    """A copy of ``body`` whose references to the Vars in ``to`` point at their new Vars;
    the body's own locals are fresh copies, every other Var (parameters, globals) and
    every function and signature is shared."""
    memo: dict[int, object] = {}
    for st in walk_stmts(body):
        for root in exprs_of(st):
            for e in walk_expr(root):
                if isinstance(e, N.Ref) and e.var.kind not in ("local", "temp"):
                    memo[id(e.var)] = to.get(id(e.var), e.var)
                if isinstance(e, N.CallUser):
                    memo[id(e.func)] = e.func
                if isinstance(e, N.Call) and e.sig is not None:
                    memo[id(e.sig)] = e.sig
    return copy.deepcopy(body, memo)
