"""Lowering of co-shaders (RSL 2.0; checked in ``sema/coshaders.py``): each co-shader a
shader fetches is compiled into it, as inlined functions over state of its own.

Contract
- A handle is a ``shader``-typed float: the co-shader's index (1-based), ``null`` = 0.
  ``getshader("name")`` is that constant (0 when the co-shader is not present);
  ``getshaders()`` is the array of the fetched co-shaders' handles, in the order named.
- Each fetched co-shader contributes, before the shader's own body, a block of its own:
  its member variables (with their initialisers), then its ``construct()`` and
  ``begin()`` methods, as RenderMan runs them before the shader that holds the handle.
  Its parameters become the shader's parameters ``<handle>_<name>`` (Script-node
  sockets, ``Options.params`` keys), like an atmosphere's.
- ``h->m(args)`` is a choice on the handle's value among the co-shaders that have ``m``
  (``(h == 1) ? tex_m(args) : ... : 0``); a statement call is an ``if`` chain, so a
  method runs only for its own handle and never through null. ``h->x`` reads the
  member (or parameter) Var of the co-shader the handle names. Methods are ordinary IR
  ``Function``s whose captured variables are their co-shader's members and parameters
  (``walk.captured_vars``): both back ends already pass or share those.
- Only the co-shaders the program fetches (``Checked.fetched``) are compiled in.

A mixin of ``lower.Lowerer``; imports only IR nodes, walks and sema.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

from ..sema.coshaders import CoShader
from ..sema.scopes import FunctionSym
from ..sema.types import FLOAT, SHADER, Type
from ..syntax import ast as A
from . import nodes as N
from .walk import assigned_vars, calls_in, exprs_of, has_return, walk_expr, walk_stmts

SETUP = ("construct", "begin")


def zero_const(ty: Type) -> N.Const:
    """0 of ``ty`` (what a null handle's access gives)."""
    if ty.is_triple:
        return N.Const(ty, False, (0.0, 0.0, 0.0))
    if ty.base == "matrix":
        return N.Const(ty, False, (0.0,) * 16)
    if ty.base == "string":
        return N.Const(ty, False, "")
    return N.Const(ty, False, 0.0)


class CoshaderLowering:
    coshaders: list[CoShader] = []  # the fetched co-shaders, in index order

    # ------------------------------------------------------------ the prologue
    def coshader_prologue(self) -> list[N.Stmt]:
        """Each fetched co-shader's parameters (added to the shader), members (at the
        shader's top level, renamed ``<handle>_<name>``) and setup methods."""
        out: list[N.Stmt] = []
        for cs in self.coshaders:
            with self.in_coshader(cs):
                self.coshader_params(cs)
                for group in cs.node.members:
                    out.extend(self.vardecl(group))  # type: ignore[attr-defined]
                    for d in group.declarators:
                        if d.sym is not None:
                            self.var_for(d.sym).name = f"{cs.handle}_{d.sym.name}"  # type: ignore
                for name in SETUP:
                    out.extend(self.coshader_setup(cs, name))
        return out

    @contextmanager
    def in_coshader(self, cs: CoShader) -> Iterator[None]:
        """Lower code of ``cs``: located in its file; the functions first lowered meanwhile
        are its own and are named ``<handle>_<name>`` (two co-shaders may both have a
        ``tint`` method of one signature)."""
        saved = self.smap  # type: ignore[has-type]
        before = set(self.funcs)  # type: ignore[has-type]
        self.smap = cs.smap
        try:
            yield
        finally:
            self.smap = saved
            for key in set(self.funcs) - before:  # type: ignore[has-type]
                fn = self.funcs[key]  # type: ignore[has-type]
                if not fn.stdlib:
                    fn.name = f"{cs.handle}_{fn.name}"

    def coshader_params(self, cs: CoShader) -> None:
        sh: N.Shader = self.shader  # type: ignore[attr-defined]
        for sym in cs.params:
            var = self.var_for(sym)  # type: ignore[attr-defined]
            var.kind = "param"
            var.name = f"{cs.handle}_{sym.name}"
            default = (self.expr(sym.default, sym.type)  # type: ignore[attr-defined]
                       if sym.default is not None else None)
            line = self.where(sym.node)[0] if sym.node else 0  # type: ignore[attr-defined]
            sh.params.append(N.Param(var, default, line))

    def coshader_setup(self, cs: CoShader, name: str) -> list[N.Stmt]:
        method = next((m for m in cs.node.methods if m.name == name), None)
        if method is None or method.body is None:
            return []
        body = self.block(method.body)  # type: ignore[attr-defined]
        if has_return(body):
            self.rep.report("E4001", method.span,  # type: ignore[attr-defined]
                            construct=f"a return in co-shader '{cs.handle}''s {name}()",
                            mode="any", hint=f"{name}() runs inside the shader that holds "
                            "the handle; a return would end that shader")
        return [body]

    def note_prologue(self, sh: N.Shader, prologue: list[N.Stmt]) -> None:
        """The globals and built-ins the prologue's statements use count for ``sh``."""
        block = N.Block(0, "", prologue)
        for st in walk_stmts(block):
            for e in exprs_of(st):
                for x in walk_expr(e):
                    if isinstance(x, N.Ref) and x.var.kind == "global":
                        sh.globals_read.add(x.var.name)
        for vid in assigned_vars(block):
            var = next((v for v in sh.globals.values() if id(v) == vid), None)
            if var is not None:
                sh.globals_written.add(var.name)
        sh.builtins |= {c.name for c in calls_in(block)}

    # ------------------------------------------------------------ expressions
    def coshader_handle(self, e: A.Call) -> N.Expr:
        """``getshader("name")`` and ``getshaders()`` (see the module docstring)."""
        if e.name == "getshaders":
            items: list[N.Expr] = [N.Const(SHADER, False, float(c.index))
                                   for c in self.coshaders]
            return N.ArrayLit(Type("shader", 0), False, items)
        arg = e.args[0] if e.args else None
        name = arg.value if isinstance(arg, A.StringLit) else None
        index = next((c.index for c in self.coshaders if c.handle == name), 0)
        return N.Const(SHADER, False, float(index))

    def candidates(self, e: A.Arrow) -> list[tuple[CoShader, object]]:
        return [(cs, sym) for cs, sym in (e.target or []) if cs in self.coshaders]

    def coshader_access(self, e: A.Arrow) -> N.Expr:
        """``h->m(args)`` or ``h->x`` as a choice on the handle's value."""
        handle = self.expr(e.obj, None)  # type: ignore[attr-defined]
        result: N.Expr = zero_const(e.ty)
        for cs, sym in reversed(self.candidates(e)):
            value = self.coshader_value(cs, sym, e)
            result = N.Select(e.ty, True, self.is_handle(handle, cs), value, result)
        return result

    def coshader_call_statement(self, e: A.Arrow, line: int, file: str) -> list[N.Stmt]:
        """A method call as a statement: ``if (h == 1) tex_m(args); else if ...``."""
        handle = self.expr(e.obj, None)  # type: ignore[attr-defined]
        chain: N.Stmt | None = None
        for cs, sym in reversed(self.candidates(e)):
            call = N.Block(line, file, [N.Eval(line, file, self.coshader_value(cs, sym, e))])
            other = N.Block(line, file, [chain]) if chain is not None else None
            chain = N.If(line, file, self.is_handle(handle, cs), call, other)
        return [chain] if chain is not None else []

    def is_handle(self, handle: N.Expr, cs: CoShader) -> N.Expr:
        return N.Binary(FLOAT, handle.varying, "==", handle,
                        N.Const(SHADER, False, float(cs.index)))

    def coshader_value(self, cs: CoShader, sym: object, e: A.Arrow) -> N.Expr:
        if not isinstance(sym, FunctionSym):
            var = self.var_for(sym)  # type: ignore[attr-defined]
            return N.Ref(var.ty, var.varying, var)
        with self.in_coshader(cs):
            fn = self.function(sym, e)  # type: ignore[attr-defined]
        if fn is None:
            return zero_const(e.ty)
        current = self.current_fn  # type: ignore[attr-defined]
        if current is not None and fn not in current.callees:
            current.callees.append(fn)
        args: list[N.Expr] = []
        for p, arg in zip(sym.params, e.args or (), strict=False):
            lowered = self.expr(arg, None if p.output else p.type)  # type: ignore[attr-defined]
            args.append(lowered if p.output else self.convert(lowered, p.type))  # type: ignore
        return N.CallUser(sym.ret, True, fn, args)


def is_coshader_call(e: A.Expr) -> bool:
    return (isinstance(e, A.Arrow) and e.args is not None and e.obj is not None
            and e.obj.ty is not None and e.obj.ty.base == "shader")

