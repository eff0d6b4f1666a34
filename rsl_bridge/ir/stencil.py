"""A statement or expression turned, once, into a function that builds copies of it.

``walk.copy_tree`` copies a tree by looking at every field of every node, every time;
``stdcache`` copies the same few lowered RISpec definitions into most shaders, so the
looking is done once here: :func:`stencil` reads the tree and writes Python source that
builds the copy directly (a new object per node, its fields stored one by one in their
order), compiled once per template.

Contract: ``s = stencil(x, first)``, then ``s.build(vars)``, where ``vars[k]`` is the Var
that stands for ``s.vars[k]`` in the copy (the caller decides: a Var of its own, or a
``walk.copy_var`` copy), gives what ``walk.copy_tree(x, copies)`` gives with ``copies``
mapping each ``s.vars[k]`` to ``vars[k]``: each nested statement and expression new (one
copy per occurrence, as ``copy_tree`` makes), lists and tuples new, Vars replaced, every
other field value (names, numbers, types, a call's signature, a block's ``facts``) the
same object. ``s.vars`` lists ``first`` (a function's parameters, say), then the other
Vars in the order the tree reaches them. A Function reached (a user call) is not
copied: TypeError, as ``copy_tree`` raises. tests/test_stdcache.py compares both.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from . import nodes as N

_NODES = (N.Expr, N.Stmt)


class Stencil:
    """A tree's builder (:func:`stencil`): ``vars``, the Vars its copies replace, and
    ``build(vars)``, a copy with ``vars[k]`` for ``self.vars[k]``."""

    def __init__(self, vars: list[N.Var], build: Callable[[Sequence[N.Var]], Any]) -> None:
        self.vars = vars
        self.build = build


class _Writer:
    """Writes the builder's source: one line per node, children first."""

    def __init__(self, first: Sequence[N.Var]) -> None:
        self.lines: list[str] = []
        self.shared: list[object] = []  # S[k]: values every copy shares
        self.vars: list[N.Var] = list(first)
        self.var_at = {id(v): k for k, v in enumerate(self.vars)}

    def share(self, v: object) -> str:
        self.shared.append(v)
        return f"S[{len(self.shared) - 1}]"

    def value(self, v: object) -> str:
        """An expression for the copy of the field value ``v``."""
        if isinstance(v, _NODES):
            return self.node(v)
        if isinstance(v, N.Var):
            k = self.var_at.get(id(v))
            if k is None:
                k = self.var_at[id(v)] = len(self.vars)
                self.vars.append(v)
            return f"V[{k}]"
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


def stencil(x: N.Stmt | N.Expr, first: Sequence[N.Var] = ()) -> Stencil:
    """The builder of copies of ``x`` (see the module docstring)."""
    w = _Writer(first)
    root = w.node(x)
    source = "def build(V):\n" + "\n".join(w.lines) + f"\n    return {root}\n"
    scope: dict[str, Any] = {"S": w.shared, "new": object.__new__}
    exec(compile(source, "<ir stencil>", "exec"), scope)  # noqa: S102 - our own source
    return Stencil(w.vars, scope["build"])
