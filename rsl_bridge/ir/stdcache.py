"""Lowered RISpec definitions of the built-ins (``ir/stdlib.sl``), lowered once per process.

A call of ``diffuse()``, ``specular()`` or ``phong()`` becomes a call of its RSL
definition (``lower.Lowerer.call_user``); lowering that definition again for every
shader cost as much as lowering a small shader (issue 16). What the lowered definition
depends on, besides the definition itself:

- the kind of the shader being lowered (the globals ``illuminance`` and the built-ins'
  implicit reads create take their varyingness from it: ``sema.builtins.global_var``),
- the renderer profile (``profiles.py``: a ``specular()`` call inside a definition would
  take its exponent),
- the globals the shader has already made (``Lowerer.globals``): the definition's
  references to ``P``, ``L``, ``Cl`` are to those Vars, and a Ref takes the Var's type;
- the functions already lowered for the shader (a callee is shared, not lowered twice).

So a :class:`Template` is the definition lowered by a private lowerer that knows no
globals and no functions, for one (definition, shader kind, profile). :func:`reuse` hands
the lowerer a fresh copy (:func:`instantiate`, built by the template's ``stencil.py``
builder: new nodes and local Vars, each global
reference bound to the lowerer's own Var of that name, made where the shader has none
yet, in the order a fresh lowering makes them), or None where a fresh lowering could
differ: a global the shader has with another type or varyingness, a definition that
calls functions, or one whose lowering reported anything. The caller lowers it then.
A template is never handed out itself: whatever later passes change in a shader's IR
(in place) cannot reach another translation.
"""

from __future__ import annotations

import copy
from typing import TYPE_CHECKING

from ..diagnostics import Reporter
from ..records import record
from ..sema.scopes import FunctionSym
from . import nodes as N
from .stencil import Stencil, stencil
from .walk import copy_tree, copy_var, facts

if TYPE_CHECKING:
    from ..syntax import ast as A
    from .lower import Lowerer



@record
class Template:
    """One definition lowered alone (``fn``) for one shader kind and profile; ``globals``:
    the global Vars its lowering made, in the order it made them; ``usable``: False when
    a copy could differ from a fresh lowering (see the module docstring)."""

    fsym: FunctionSym
    fn: N.Function
    globals: dict[str, N.Var]
    usable: bool
    #: the builder of ``fn.body``'s copies, its parameters first (stencil.py), made at
    #: the second copy (the first is walked: compiling a builder costs about 1 ms, more
    #: than a one-translation process such as rsl2osl gains); None until then
    body: Stencil | None = None
    copies: int = 0


#: False: every definition is lowered afresh (the tests compare both ways)
ENABLED = True

#: (id of the definition's FunctionSym, shader kind, profile name) -> its template; the
#: FunctionSym is held by the template, so its id stays its own
_TEMPLATES: dict[tuple[int, str, str], Template] = {}


def reuse(lw: Lowerer, fsym: FunctionSym, at: A.Node) -> N.Function | None:
    """A copy of the lowered definition ``fsym`` for ``lw``'s shader, its globals bound
    to (and added to) ``lw.globals``; None where ``lw`` must lower it itself."""
    if not ENABLED:
        return None
    kind = lw.shader.kind if lw.shader is not None else "surface"
    key = (id(fsym), kind, lw.profile.name)
    t = _TEMPLATES.get(key)
    if t is None or t.fsym is not fsym:
        t = _TEMPLATES[key] = _make(lw, fsym, at, kind)
    if not t.usable or not _fits(t, lw.globals):
        return None
    return instantiate(t, lw.globals)


def _make(lw: Lowerer, fsym: FunctionSym, at: A.Node, kind: str) -> Template:
    """Lower ``fsym`` with a copy of ``lw`` that has no globals, functions or shader
    state of its own (the same definitions, profile and co-shaders)."""
    alone = copy.copy(lw)
    alone.rep = Reporter()
    alone.globals, alone.vars, alone.funcs = {}, {}, {}
    alone.building, alone.implicit = set(), set()
    alone.current_fn = None
    alone.shader = N.Shader(kind, "")
    fn = alone.lower_function(fsym, at, True)
    usable = fn is not None and not fn.callees and not alone.rep.items
    if fn is None or not usable:
        return Template(fsym, fn or N.Function(fsym.name, fsym.ret), dict(alone.globals),
                        False)
    facts(fn.body)  # read once here: each copy keeps them (the block's facts are shared)
    return Template(fsym, fn, dict(alone.globals), True)


def _fits(t: Template, have: dict[str, N.Var]) -> bool:
    """Whether each global the template made is absent from ``have`` or alike there."""
    for name, var in t.globals.items():
        mine = have.get(name)
        if mine is not None and (mine.ty != var.ty or mine.varying != var.varying):
            return False
    return True


def instantiate(t: Template, have: dict[str, N.Var]) -> N.Function:
    """A fresh copy of ``t.fn``: new statement, expression and local Var objects; the
    template's globals replaced by those of ``have`` (added there when missing)."""
    bound: dict[int, N.Var] = {}
    for name, var in t.globals.items():
        mine = have.get(name)
        if mine is None:
            mine = have[name] = N.Var(var.name, var.ty, var.kind, var.varying, var.output,
                                      var.uid)
        bound[id(var)] = mine
    fn, body = t.fn, t.body
    if body is None:
        t.copies += 1
        if t.copies == 1:  # the first copy walks the tree (the same copy: stencil.py)
            params = [copy_var(p, bound) for p in fn.params]
            return _function(fn, params, copy_tree(fn.body, bound))
        body = t.body = stencil(fn.body, fn.params,
                                frozenset(id(v) for v in t.globals.values()))
    block, used = body.build([bound[id(v)] for v in body.given])  # (its parameters first)
    return _function(fn, used[:len(fn.params)], block)


def _function(fn: N.Function, params: list[N.Var], body: N.Block) -> N.Function:
    """A copy of ``fn`` with ``params`` and ``body``, its other fields as ``fn``'s."""
    return N.Function(fn.name, fn.ret, params, body, set(fn.globals_read),
                      set(fn.globals_written), fn.uses_lights, [], fn.line, fn.file,
                      fn.stdlib)
