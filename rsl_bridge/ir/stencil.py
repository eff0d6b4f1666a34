"""A statement or expression turned, once, into a function that builds copies of it.

``walk.copy_tree`` copies a tree by looking at every field of every node, every time;
``stdcache`` copies the same few lowered RISpec definitions into most shaders, so the
looking is done once here: :func:`stencil` reads the tree and writes Python source that
builds the copy directly (a new object per node, its fields stored one by one in their
order), compiled once per template.

Contract: ``s = stencil(x, first, given)``, then ``copy, vars = s.build(supplied)``:
``s.vars`` lists the Vars of ``x``, ``first`` (a function's parameters, say) first, then
the others in the order the tree reaches them; ``s.given`` those of them whose ids are in
``given`` (the template's globals), in that order; ``supplied[k]`` is the Var that stands
for ``s.given[k]`` in the copy, and every other Var gets a new Var with its fields (what
``walk.copy_var`` makes). ``copy`` is what ``walk.copy_tree(x, copies)`` gives with
``copies`` mapping each Var of ``s.vars`` to the one at its place in ``vars``: each nested
statement and expression new (one copy per occurrence, as ``copy_tree`` makes), lists
and tuples new, Vars replaced, every other field value (names, numbers, types, a call's
signature, a block's ``facts``) the same object. A Function reached (a user call) is not
copied: TypeError, as ``copy_tree`` raises. tests/test_ir_facts.py compares both.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from . import nodes as N

_NODES = (N.Expr, N.Stmt)


class Stencil:
    """A tree's builder (:func:`stencil`): ``vars``, the Vars its copies replace,
    ``given``, those the caller supplies, and ``build(supplied)``."""

    def __init__(self, vars: list[N.Var], given: list[N.Var],
                 build: Callable[[Sequence[N.Var]], tuple[Any, list[N.Var]]]) -> None:
        self.vars = vars
        self.given = given
        self.build = build


#: the fields walk.copy_var gives a new Var, in N.Var's order
_VAR_FIELDS = ("name", "ty", "kind", "varying", "output", "uid")


class _Writer:
    """Writes the builder's source: the Vars first, then one line per node, children
    first."""

    def __init__(self, first: Sequence[N.Var], given: frozenset[int]) -> None:
        self.lines: list[str] = []
        self.var_lines: list[str] = []
        self.shared: list[object] = []  # S[k]: values every copy shares
        self.given_ids = given
        self.vars: list[N.Var] = []
        self.given: list[N.Var] = []
        self.var_at: dict[int, int] = {}
        for v in first:
            self.var(v)

    def share(self, v: object) -> str:
        self.shared.append(v)
        return f"S[{len(self.shared) - 1}]"

    def var(self, v: N.Var) -> str:
        k = self.var_at.get(id(v))
        if k is None:
            k = self.var_at[id(v)] = len(self.vars)
            self.vars.append(v)
            if id(v) in self.given_ids:
                self.var_lines.append(f"    V{k} = G[{len(self.given)}]")
                self.given.append(v)
            else:  # walk.copy_var's new Var
                stores = "; ".join(f"V{k}.{f} = {self.share(getattr(v, f))}"
                                   for f in _VAR_FIELDS)
                self.var_lines.append(f"    V{k} = new({self.share(type(v))}); {stores}")
        return f"V{k}"

    def value(self, v: object) -> str:
        """An expression for the copy of the field value ``v``."""
        if isinstance(v, _NODES):
            return self.node(v)
        if isinstance(v, N.Var):
            return self.var(v)
        if isinstance(v, list):
            return "[" + ", ".join(self.value(i) for i in v) + "]"
        if isinstance(v, tuple):
            return "(" + "".join(self.value(i) + ", " for i in v) + ")"
        if isinstance(v, N.Function):
            raise TypeError(f"a stencil reached the function {v.name}()")
        return self.share(v)

    def node(self, x: N.Stmt | N.Expr) -> str:
        values = [(name, self.value(v)) for name, v in x.__dict__.items()]
        name = f"n{len(self.lines)}"
        made = f"{name} = new({self.share(type(x))})"
        if type(x).__setattr__ is object.__setattr__ and all(f.isidentifier()
                                                              for f, _ in values):
            # attribute stores, in the original's order: the instance dict stays a
            # key-sharing one, which is quicker to fill than a dict assigned whole
            self.lines.append("    " + "; ".join([made, *(f"{name}.{f} = {v}"
                                                          for f, v in values)]))
        else:
            fields = ", ".join(f"{f!r}: {v}" for f, v in values)
            self.lines.append(f"    {made}; {name}.__dict__ = {{{fields}}}")
        return name


def stencil(x: N.Stmt | N.Expr, first: Sequence[N.Var] = (),
            given: frozenset[int] = frozenset()) -> Stencil:
    """The builder of copies of ``x`` (see the module docstring)."""
    if N.Var.__setattr__ is not object.__setattr__:  # pragma: no cover - (a frozen Var)
        raise TypeError("a stencil stores a Var's fields one by one")
    w = _Writer(first, given)
    root = w.node(x)
    used = ", ".join(f"V{k}" for k in range(len(w.vars)))
    source = "\n".join(["def build(G):", *w.var_lines, *w.lines,
                        f"    return {root}, [{used}]", ""])
    scope: dict[str, Any] = {"S": w.shared, "new": object.__new__}
    exec(compile(source, "<ir stencil>", "exec"), scope)  # noqa: S102 - our own source
    return Stencil(w.vars, w.given, scope["build"])
