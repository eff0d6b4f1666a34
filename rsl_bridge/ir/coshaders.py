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
- Only the co-shaders the program fetches (``Checked.fetched``) are compiled in, with
  those their own code fetches (``CoShader.fetches``), whose setup runs first.
- Light handles (``getlights()``, ``sema/coshaders.py``): a light's handle is its value
  after the co-shaders'; ``getlights("category", c)`` keeps the lights
  ``ir.lights.category_ok`` admits. ``h->light(L, Cl)`` is an ``N.RunLight`` of that
  light (both back ends run it as a loop at ``P`` does); ``h->x`` is the rig's value
  of the light's parameter ``x``, a constant (as the handle is).
- ``hasvar(h, "x")``, ``hasmethod(h, "m")``, ``getvar(h, "x")``: a choice on the handle
  among those that have it (1, else 0). ``getvar(h, "x", v)`` calls a function of its
  own, ``rsl_getvar_<x>_<type>(h, v)``: on each handle that has a member or parameter
  ``x`` of v's type it sets v and returns 1; else it returns 0 and v is unchanged.

A mixin of ``lower.Lowerer``; imports only IR nodes, walks and sema.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

from ..sema.coshaders import CoShader
from ..sema.scopes import FunctionSym
from ..sema.types import FLOAT, SHADER, STRING, Type
from ..syntax import ast as A
from . import nodes as N
from .lights import category_ok
from .walk import assigned_vars, calls_in, exprs_of, has_return, walk_expr, walk_stmts

SETUP = ("construct", "begin")
#: the built-ins that lowering replaces by handle values or choices on a handle
HANDLE_CALLS = ("getshader", "getshaders", "getlights", "getvar", "hasvar", "hasmethod")


def fetched_coshaders(catalogue: list[CoShader], fetched: set[str]) -> list[CoShader]:
    """The co-shaders and lights to compile in: those fetched and, transitively, those
    their code fetches; in handle order."""
    if not fetched:
        return []
    by_handle = {c.handle: c for c in catalogue}
    todo, seen = list(fetched), set()
    while todo:
        h = todo.pop()
        if h in seen or h not in by_handle:
            continue
        seen.add(h)
        todo.extend(by_handle[h].fetches)
    return [c for c in catalogue if c.handle in seen]


def setup_order(coshaders: list[CoShader]) -> list[CoShader]:
    """The co-shaders (not lights) in the order their setup runs: each after those it
    fetches (the loader refused cycles, E3035)."""
    by_handle = {c.handle: c for c in coshaders if c.light is None}
    out: list[CoShader] = []

    def visit(cs: CoShader) -> None:
        if cs in out:
            return
        for h in sorted(cs.fetches, key=lambda h: by_handle[h].index if h in by_handle else 0):
            if h in by_handle and by_handle[h] is not cs:
                visit(by_handle[h])
        out.append(cs)

    for cs in coshaders:
        if cs.light is None:
            visit(cs)
    return out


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
    coshaders: list[CoShader] = []  # the fetched co-shaders and lights, in index order
    current_coshader: CoShader | None = None  # whose code is being lowered

    # ------------------------------------------------------------ the prologue
    def coshader_prologue(self) -> list[N.Stmt]:
        """Each fetched co-shader's parameters (added to the shader), members (at the
        shader's top level, renamed ``<handle>_<name>``) and setup methods."""
        out: list[N.Stmt] = []
        if not self.coshaders:  # the usual case: none fetched
            return out
        for cs in setup_order(self.coshaders):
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
        saved, outer = self.smap, self.current_coshader  # type: ignore[has-type]
        before = set(self.funcs)  # type: ignore[has-type]
        self.smap, self.current_coshader = cs.smap, cs
        try:
            yield
        finally:
            self.smap, self.current_coshader = saved, outer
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
        if not prologue:  # the usual case: no co-shader fetched
            return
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
        """``getshader("name")``, ``getshaders()``, ``getlights()`` and the queries on a
        handle (see the module docstring)."""
        if e.name in ("getvar", "hasvar", "hasmethod"):
            return self.handle_query(e)
        if e.name in ("getshaders", "getlights"):
            chosen = [c for c in self.coshaders if self.listed(c, e)]
            items: list[N.Expr] = [N.Const(SHADER, False, float(c.index)) for c in chosen]
            return N.ArrayLit(Type("shader", 0), False, items)
        arg = e.args[0] if e.args else None
        name = arg.value if isinstance(arg, A.StringLit) else None
        index = next((c.index for c in self.coshaders if c.handle == name
                      and c.light is None and c is not self.current_coshader), 0)
        return N.Const(SHADER, False, float(index))

    def listed(self, cs: CoShader, e: A.Call) -> bool:
        """Whether ``getshaders()`` (the co-shaders but the one calling it) or
        ``getlights([category])`` (the lights of that category) returns ``cs``."""
        if e.name == "getshaders":
            return cs.light is None and cs is not self.current_coshader
        if cs.light is None:
            return False
        cat = e.args[1] if len(e.args) == 2 and isinstance(e.args[1], A.StringLit) else None
        return category_ok(N.Const(STRING, False, cat.value) if cat else None, cs.light.light)

    def handle_query(self, e: A.Call) -> N.Expr:
        """``hasvar``, ``hasmethod``, ``getvar`` as a choice on the handle."""
        handle = self.expr(e.args[0], None)  # type: ignore[attr-defined]
        arg = e.args[1] if len(e.args) > 1 else None
        name = arg.value if isinstance(arg, A.StringLit) else None
        if e.name == "getvar" and len(e.args) == 3:
            return self.getvar_call(e, handle, name)
        have = [cs for cs in self.coshaders
                if name in (cs.methods if e.name == "hasmethod" else cs.fields)]
        result: N.Expr = N.Const(FLOAT, False, 0.0)
        for cs in reversed(have):
            result = N.Select(FLOAT, handle.varying, self.is_handle(handle, cs),
                              N.Const(FLOAT, False, 1.0), result)
        return result

    def getvar_call(self, e: A.Call, handle: N.Expr, name: str | None) -> N.Expr:
        """``getvar(h, "x", v)``: a call of ``rsl_getvar_<x>_<type>(h, v)``."""
        target = self.expr(e.args[2], None)  # type: ignore[attr-defined]
        ty = target.ty
        have = [cs for cs in self.coshaders if name in cs.fields
                and _same_type(cs.fields[name].type, ty)]
        if not have or name is None:
            return N.Const(FLOAT, False, 0.0)
        key = ("getvar", name, str(ty), tuple(c.index for c in have))
        fn = self.funcs.get(key)  # type: ignore[attr-defined]
        if fn is None:
            fn = self.getvar_function(e, name, ty, have)
            self.funcs[key] = fn  # type: ignore[attr-defined]
        current = self.current_fn  # type: ignore[attr-defined]
        if current is not None and fn not in current.callees:
            current.callees.append(fn)
        return N.CallUser(FLOAT, True, fn, [handle, target])

    def getvar_function(self, e: A.Call, name: str, ty: Type, have: list[CoShader]
                        ) -> N.Function:
        line, file = self.where(e)  # type: ignore[attr-defined]
        h = N.Var("h", SHADER, "formal", False)
        out = N.Var("v", ty, "formal", True, True)
        stmts: list[N.Stmt] = []
        for cs in have:
            value = self.convert(self.coshader_value(cs, cs.fields[name], None), ty)  # type: ignore
            then = N.Block(line, file, [N.Assign(line, file, N.Ref(ty, True, out), value),
                                        N.Return(line, file, N.Const(FLOAT, False, 1.0))])
            stmts.append(N.If(line, file, self.is_handle(N.Ref(SHADER, False, h), cs), then))
        stmts.append(N.Return(line, file, N.Const(FLOAT, False, 0.0)))
        safe = "".join(ch if ch.isalnum() else "_" for ch in f"{name}_{ty}")
        return N.Function(f"rsl_getvar_{safe}", FLOAT, [h, out], N.Block(line, file, stmts),
                          line=line, file=file)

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
            run = (self.light_run(cs, e, line, file) if cs.light is not None
                   else N.Eval(line, file, self.coshader_value(cs, sym, e)))
            call = N.Block(line, file, [run])
            other = N.Block(line, file, [chain]) if chain is not None else None
            chain = N.If(line, file, self.is_handle(handle, cs), call, other)
        return [chain] if chain is not None else []

    def is_handle(self, handle: N.Expr, cs: CoShader) -> N.Expr:
        return N.Binary(FLOAT, handle.varying, "==", handle,
                        N.Const(SHADER, False, float(cs.index)))

    def light_run(self, cs: CoShader, e: A.Arrow, line: int, file: str) -> N.Stmt:
        """``h->light(L, Cl)`` on light ``cs``'s handle."""
        L, Cl = (self.expr(a, None) for a in (e.args or ()))  # type: ignore[attr-defined]
        self.note_reads(frozenset({"P"}))  # type: ignore[attr-defined]  # it runs at P
        return N.RunLight(line, file, cs.light.light.name, L, Cl)

    def coshader_value(self, cs: CoShader, sym: object, e: A.Arrow | None) -> N.Expr:
        if cs.light is not None and not isinstance(sym, FunctionSym):
            ty = sym.type  # type: ignore[attr-defined]
            return N.Const(ty, False, cs.light.values[sym.name])  # type: ignore[attr-defined]
        if not isinstance(sym, FunctionSym):
            var = self.var_for(sym)  # type: ignore[attr-defined]
            return N.Ref(var.ty, var.varying, var)
        if cs.light is not None or e is None:  # light(): a statement (light_run)
            return zero_const(e.ty if e is not None else FLOAT)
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


def _same_type(member: Type, want: Type) -> bool:
    """Whether getvar() fills a ``want`` variable from a ``member`` (same type and
    array length; the point-like types count as one, as assignment converts them)."""
    if member.base == want.base:
        return member.array == want.array
    return member.is_pointlike and want.is_pointlike and member.array == want.array


def is_coshader_call(e: A.Expr) -> bool:
    return (isinstance(e, A.Arrow) and e.args is not None and e.obj is not None
            and e.obj.ty is not None and e.obj.ty.base == "shader")

