"""Lowering: checked AST -> IR (``ir.nodes``).

Input: a ``sema.typecheck.Checked`` program without errors. Output: one ``nodes.Shader``
per shader definition (and the shared ``nodes.Function`` objects it reaches).
What lowering makes explicit (see ``nodes`` for the contract): conversions, spaces,
globals, compound assignments, ``for`` initialisers, and the RISpec definitions of the
built-in lighting functions (``stdlib.sl``: the built-ins the table marks ``lowered``),
which become user functions, and the globals built-ins read implicitly (the table's
``reads``: ``faceforward(N, I)`` reads ``Ng``), counted as read by the code that calls them.

The definitions of those built-ins come checked from the caller (``pipeline.definitions``):
lowering never runs the front end itself.

Errors reported here (E4xxx) are constructs the IR cannot express, e.g. an assignment
nested inside an expression, or recursion (OSL has no recursion).
"""

from __future__ import annotations

from bisect import bisect_right
from collections.abc import Callable

from ..diagnostics import Reporter
from ..profiles import get_profile
from ..records import field, method_of, record
from ..sema import builtins as B
from ..sema.classrun import STAGE_METHODS, formal_global, run_order
from ..sema.lenient import SPACE_CALLS
from ..sema.scopes import FunctionSym, Symbol
from ..sema.typecheck import Checked, ShaderInfo
from ..sema.types import ERROR, FLOAT, STRING, Type
from ..source import SourceMap
from ..syntax import ast as A
from . import nodes as N
from . import stdcache
from .coordsys import map_lightsource
from .coshaders import HANDLE_CALLS, CoshaderLowering, fetched_coshaders, is_coshader_call
from .passing import MESSAGES
from .walk import facts, has_return, root_var, walk_stmts

#: (lowering class, AST class) -> its stmt_/expr_ function (records.method_of)
_STMT_FNS: dict = {}
_EXPR_FNS: dict = {}
#: lowering class -> (AST class -> its stmt_ function, AST class -> its expr_ function):
#: the same functions, found with no key tuple made per node
_TABLES: dict[type, tuple[dict, dict]] = {}
#: the built-ins whose calls take a body's facts out of Shader.plain_body (named spaces,
#: message passing)
_ASKING = SPACE_CALLS | frozenset(MESSAGES)
#: coshaders.HANDLE_CALLS, for a quick test of every built-in call's name
_HANDLE_CALLS = frozenset(HANDLE_CALLS)
#: statements whose stmt_ method reads neither the line nor the file it is given
_PLACED = frozenset((A.Block, A.VarDecl, A.Empty, A.FunctionDef))


@record(frozen=True)
class Definitions:
    """The RSL definitions of the ``lowered`` built-ins (``ir/stdlib.sl``), checked:
    the functions by name and the source map of their file."""

    functions: dict[str, FunctionSym] = field(default_factory=dict)
    smap: SourceMap | None = None




class Lowerer(CoshaderLowering):
    def __init__(self, reporter: Reporter, smap: SourceMap | None,
                 definitions: Definitions | None = None, profile: str | None = None) -> None:
        self.rep = reporter
        self.smap = smap
        self.std = definitions or Definitions()
        self.profile = get_profile(profile)
        self.implicit: set[str] = set()  # globals the shader body's built-ins read
        self.file_decls: list[A.VarDecl] = []  # variables declared at file scope
        self.vars: dict[int, N.Var] = {}  # Symbol.uid -> Var (globals: per shader)
        self.globals: dict[str, N.Var] = {}
        self.funcs: dict[int, N.Function] = {}  # id(FunctionSym) -> Function
        self.building: set[int] = set()
        self.temp = 0
        self.current_fn: N.Function | None = None
        self.shader: N.Shader | None = None
        self.asks = False  # see lower_shader
        self._stmt_fns, self._expr_fns = _TABLES.setdefault(type(self), ({}, {}))
        self._lines_of: SourceMap | None = None  # the map _line_of answers for (where)
        self._line_of: Callable[[int], tuple[int, str] | None] = lambda offset: None

    # ----------------------------------------------------------------- helpers
    def where(self, node: A.Node) -> tuple[int, str]:
        smap = self.smap
        if smap is None:
            return 0, ""
        if smap is not self._lines_of:  # (lowering a RISpec definition swaps the map)
            self._lines_of, self._line_of = smap, line_finder(smap)
        got = self._line_of(node.span.start)
        return (0, "") if got is None else got

    def var_for(self, sym: Symbol) -> N.Var:
        if sym.kind == "global":
            var = self.globals.get(sym.name)
            if var is None:
                var = N.Var(sym.name, sym.type, "global", sym.varying)
                self.globals[sym.name] = var
            fn = self.current_fn
            if fn is not None:
                fn.globals_read.add(sym.name)
            return var
        var = self.vars.get(sym.uid)
        if var is None:
            kind = {"param": "param", "formal": "formal", "member": "local"}.get(sym.kind, "local")
            var = N.Var(sym.name, sym.type, kind, sym.varying, sym.output, sym.uid)
            self.vars[sym.uid] = var
        return var

    def convert(self, e: N.Expr, ty: Type) -> N.Expr:
        if ty is None or e.ty is ty or e.ty == ty or ty == ERROR:  # (identity first: cheap)
            return e
        if isinstance(e, N.Const) and isinstance(e.value, float) and ty.is_triple:
            return N.Const(ty, e.varying, (e.value,) * 3)
        return N.Convert(ty, e.varying, e)

    # ----------------------------------------------------------------- shaders
    def lower_shader(self, info: ShaderInfo) -> N.Shader:
        self.globals = {}
        self.implicit = set()
        node = info.node
        sh = N.Shader(info.kind, info.name, source=self.where(node)[1],
                      span=getattr(node, "name_span", None) or node.span)
        self.shader = sh
        self.asks = False  # made a SpaceTo or a call of _ASKING (Shader.plain_body)
        for sym in info.params:
            var = self.var_for(sym)
            var.kind = "param"
            default = self.expr(sym.default, sym.type) if sym.default is not None else None
            sh.params.append(N.Param(var, default, self.where(sym.node)[0] if sym.node else 0))
        prologue = self.coshader_prologue()  # the co-shaders it fetches (ir/coshaders.py)
        if isinstance(node, A.ShaderDef):
            sh.body = self.block(node.body)
        else:
            sh.body = self.class_body(node, info)
        if prologue:
            sh.body = N.Block(sh.body.line, sh.body.file, [*prologue, *sh.body.stmts])
        # variables declared at file scope (outside every shader and function) exist
        # in each shader from its start; its functions reach them as captured variables
        file_scope = [st for decl in self.file_decls for st in self.vardecl(decl)]
        if file_scope:
            sh.body = N.Block(sh.body.line, sh.body.file, [*file_scope, *sh.body.stmts])
        sh.functions = self.ordered_functions()
        sh.globals = dict(self.globals)
        if not self.asks:
            sh.plain_body, sh.plain_params = sh.body, sh.params
        self.close_globals(sh, info)
        self.note_prologue(sh, prologue)
        return sh

    def class_body(self, node: A.ClassDef, info: ShaderInfo) -> N.Block:
        """An RSL 2.0 class: member initialisers, then the methods it runs as a shader of
        its kind, in order (sema/classrun.py); each but the kind's own method in a block of
        its own."""
        line, file = self.where(node)
        stmts: list[N.Stmt] = []
        for group in node.members:
            stmts.extend(self.vardecl(group))
        methods = {m.name: m for m in node.methods}
        order = run_order(info.kind, methods)
        for m in node.methods:
            if m.name in STAGE_METHODS and m.name not in order:
                self.rep.report("W4004", m.name_span or m.span, method=m.name,
                                cls=node.name, kind=info.kind,
                                order=", ".join(f"{n}()" for n in order))
        last = order[-1] if order else ""
        for name in order:
            method = methods[name]
            if method.body is None:
                continue
            self.bind_method_formals(method, info.kind)
            body = self.block(method.body)
            if name == info.kind:
                stmts.extend(body.stmts)
                continue
            if name != last and has_return(body):  # its locals in a scope of their own
                self.rep.report("E4001", method.span, construct=f"a return in the {name} "
                                "method of a class", mode="any", hint=f"{name}() runs "
                                f"before {last}() in one shader; a return would end both")
            stmts.append(body)
        return N.Block(line, file, stmts)

    def bind_method_formals(self, method: A.FunctionDef, kind: str) -> None:
        """``public void surface(output color Ci, Oi)``: these formals are the globals
        (sema/classrun.formal_global)."""
        mkind = method.name if B.GLOBALS.get(method.name) else kind
        index = 0
        for group in method.formals:
            for d in group.declarators:
                sym = _declared_symbol(d)
                name = formal_global(method.name, index, d.name, B.GLOBALS.get(mkind, {}))
                glob = B.global_var(mkind, name) if name else None
                if sym is not None and glob is not None:
                    self.vars[sym.uid] = self.var_for(Symbol(name, "global", glob.type,
                                                             glob.varying))
                index += 1

    def ordered_functions(self) -> list[N.Function]:
        seen: set[int] = set()
        out: list[N.Function] = []
        if not self.funcs:  # (a shader that calls no function)
            return out

        def visit(fn: N.Function) -> None:
            if id(fn) in seen:
                return
            seen.add(id(fn))
            for c in fn.callees:
                visit(c)
            out.append(fn)

        for fn in list(self.funcs.values()):
            visit(fn)
        return out

    def close_globals(self, sh: N.Shader, info: ShaderInfo) -> None:
        """Globals read/written by the shader body and, transitively, by its functions."""
        sh.globals_read = set(info.globals_read) | self.implicit
        sh.globals_written = set(info.globals_written)
        sh.builtins = set(info.calls)
        sh.uses_lights = info.uses_lights
        for fn in sh.functions:
            for c in fn.callees:
                fn.globals_read |= c.globals_read
                fn.globals_written |= c.globals_written
                fn.uses_lights |= c.uses_lights
            sh.globals_read |= fn.globals_read
            sh.globals_written |= fn.globals_written
            sh.uses_lights |= fn.uses_lights
        for fn in sh.functions:  # (a RISpec definition's copy keeps its template's facts)
            sh.builtins |= facts(fn.body).calls

    # ----------------------------------------------------------------- functions
    def function(self, fsym: FunctionSym, at: A.Node) -> N.Function | None:
        key = id(fsym)
        got = self.funcs.get(key)
        if got is not None:
            return got
        if key in self.building:
            self.rep.report("E4006", at.span, name=fsym.name)
            return None
        is_std = self.std.functions.get(fsym.name) is fsym
        fn = stdcache.reuse(self, fsym, at) if is_std else None  # lowered once (stdcache.py)
        if fn is None:
            fn = self.lower_function(fsym, at, is_std)
        if fn is not None:
            self.funcs[key] = fn
        return fn

    def lower_function(self, fsym: FunctionSym, at: A.Node, is_std: bool
                       ) -> N.Function | None:
        """Lower ``fsym``'s definition (``is_std``: one of ``ir/stdlib.sl``)."""
        key = id(fsym)
        self.building.add(key)
        node: A.FunctionDef = fsym.node
        saved_smap = self.smap
        if is_std:
            self.smap = self.std.smap
        line, file = self.where(node)
        fn = N.Function(fsym.name, fsym.ret, line=line, file=file, stdlib=is_std)
        fn.uses_lights = fsym.uses_lights
        fn.params = [self.var_for(p) for p in fsym.params]
        for p in fn.params:
            p.kind = "formal"
        saved = self.current_fn
        self.current_fn = fn
        fn.body = self.block(node.body) if node.body is not None else N.Block(0, "")
        for st in walk_stmts(fn.body):
            if isinstance(st, N.Assign):
                root = root_var(st.target)
                if root is not None and root.kind == "global":
                    fn.globals_written.add(root.name)
            if isinstance(st, N.Eval) and isinstance(st.expr, N.Call | N.CallUser):
                for arg in st.expr.args:
                    root = root_var(arg)
                    if root is not None and root.kind == "global":
                        fn.globals_written.add(root.name)
        self.current_fn = saved
        self.smap = saved_smap
        self.building.discard(key)
        return fn

    # ----------------------------------------------------------------- statements
    def block(self, b: A.Block | A.Stmt | None) -> N.Block:
        if b is None:
            return N.Block(0, "")
        line, file = self.where(b)
        if not isinstance(b, A.Block):  # one statement: its place is the block's
            return N.Block(line, file, self.stmt(b, (line, file)))
        out: list[N.Stmt] = []
        for s in b.stmts:
            out.extend(self.stmt(s))
        return N.Block(line, file, out)

    def stmt(self, s: A.Stmt, at: tuple[int, str] | None = None) -> list[N.Stmt]:
        """``s`` lowered; ``at``: its ``where``, when the caller has it."""
        # (the methods of _PLACED find their own places: their blocks', declarators')
        line, file = at or ((0, "") if type(s) in _PLACED else self.where(s))
        fn = self._stmt_fns.get(type(s))
        if fn is None:
            fn = self._stmt_fns[type(s)] = method_of(self, "stmt_", s, _STMT_FNS)
        return fn(self, s, line, file)

    def stmt_Block(self, s: A.Block, line: int, file: str) -> list[N.Stmt]:
        return [self.block(s)]

    def stmt_Empty(self, s: A.Empty, line: int, file: str) -> list[N.Stmt]:
        return []

    def stmt_VarDecl(self, s: A.VarDecl, line: int, file: str) -> list[N.Stmt]:
        return self.vardecl(s)

    def vardecl(self, s: A.VarDecl) -> list[N.Stmt]:
        out: list[N.Stmt] = []
        if s.type.extern:
            return out
        for d in s.declarators:
            line, file = self.where(d)
            sym = d.sym  # (_declared_symbol(d), inlined: once per declarator)
            if sym is None:
                continue
            var = self.var_for(sym)
            init = self.expr(d.init, var.ty) if d.init is not None else None
            out.append(N.Declare(line, file, var, init))
        return out

    def stmt_FunctionDef(self, s: A.FunctionDef, line: int, file: str) -> list[N.Stmt]:
        return []  # nested functions are lowered where they are called

    def stmt_ExprStmt(self, s: A.ExprStmt, line: int, file: str) -> list[N.Stmt]:
        e = s.expr
        if isinstance(e, A.Assign):
            return self.assign(e, line, file)
        if is_coshader_call(e):
            return self.coshader_call_statement(e, line, file)
        return [N.Eval(line, file, self.expr(e, None))]

    def assign(self, e: A.Assign, line: int, file: str) -> list[N.Stmt]:
        pre: list[N.Stmt] = []
        value_node = e.value
        if isinstance(value_node, A.Assign):  # a = b = c  ->  b = c; a = b
            pre = self.assign(value_node, line, file)
            value_node = value_node.target
        target = self.expr(e.target, None)
        value = self.expr(value_node, None)
        if e.op != "=":
            op = e.op[0]
            ty = target.ty
            if op in "+-":
                value = self.convert(value, ty) if value.ty.is_float and ty.is_triple else value
            value = N.Binary(_binary_type(op, target.ty, value.ty), target.varying or value.varying,
                             op, target, value)
        return [*pre, N.Assign(line, file, target, self.convert(value, target.ty))]

    def stmt_If(self, s: A.If, line: int, file: str) -> list[N.Stmt]:
        cond = self.expr(s.cond, FLOAT)
        other = self.block(s.other) if s.other is not None else None
        return [N.If(line, file, cond, self.block(s.then), other)]

    def stmt_While(self, s: A.While, line: int, file: str) -> list[N.Stmt]:
        return [N.Loop(line, file, self.expr(s.cond, FLOAT), self.block(s.body))]

    def stmt_For(self, s: A.For, line: int, file: str) -> list[N.Stmt]:
        out: list[N.Stmt] = []
        if s.init is not None:
            out.extend(self.expr_statement(s.init, line, file))
        cond = self.expr(s.cond, FLOAT) if s.cond is not None else None
        step = None
        body = self.block(s.body)
        if s.step is not None:
            if isinstance(s.step, A.Assign):
                step_stmts = self.assign(s.step, line, file)
                body_step = N.Block(line, file, step_stmts)
                out.append(N.Loop(line, file, cond, body, None, body_step))
                return out
            step = self.expr(s.step, None)
        out.append(N.Loop(line, file, cond, body, step))
        return out

    def expr_statement(self, e: A.Expr, line: int, file: str) -> list[N.Stmt]:
        if isinstance(e, A.Assign):
            return self.assign(e, line, file)
        return [N.Eval(line, file, self.expr(e, None))]

    def stmt_Break(self, s: A.Break, line: int, file: str) -> list[N.Stmt]:
        return [N.Break(line, file, s.level)]

    def stmt_Continue(self, s: A.Continue, line: int, file: str) -> list[N.Stmt]:
        return [N.Continue(line, file, s.level)]

    def stmt_Return(self, s: A.Return, line: int, file: str) -> list[N.Stmt]:
        fn = self.current_fn
        want = fn.ret if fn is not None else None
        value = self.expr(s.value, want) if s.value is not None else None
        if value is not None and want is not None:
            value = self.convert(value, want)
        return [N.Return(line, file, value)]

    def stmt_Illuminance(self, s: A.Illuminance, line: int, file: str) -> list[N.Stmt]:
        from ..sema.types import COLOR, VECTOR

        L = self.globals.get("L") or self.global_var("L", VECTOR)
        Cl = self.globals.get("Cl") or self.global_var("Cl", COLOR)
        if self.current_fn is not None:
            self.current_fn.uses_lights = True
        cat = self.expr(s.category, STRING) if s.category is not None else None
        axis = self.expr(s.axis, None) if s.axis is not None else None
        angle = self.expr(s.angle, FLOAT) if s.angle is not None else None
        return [N.Illuminance(line, file, cat, self.expr(s.position, None), axis, angle,
                              self.block(s.body), L, Cl)]

    def global_var(self, name: str, ty: Type) -> N.Var:
        glob = B.global_var(self.shader.kind if self.shader is not None else "surface", name)
        var = N.Var(name, ty, "global", glob.varying if glob is not None else True)
        self.globals[name] = var
        return var

    def stmt_Illuminate(self, s: A.Illuminate, line: int, file: str) -> list[N.Stmt]:
        axis = self.expr(s.axis, None) if s.axis is not None else None
        angle = self.expr(s.angle, FLOAT) if s.angle is not None else None
        return [N.Illuminate(line, file, self.expr(s.position, None), axis, angle,
                             self.block(s.body))]

    def stmt_Solar(self, s: A.Solar, line: int, file: str) -> list[N.Stmt]:
        axis = self.expr(s.axis, None) if s.axis is not None else None
        angle = self.expr(s.angle, FLOAT) if s.angle is not None else None
        return [N.Solar(line, file, axis, angle, self.block(s.body))]

    def stmt_Gather(self, s: A.Gather, line: int, file: str) -> list[N.Stmt]:
        from .gather import lower_gather

        return lower_gather(self, s, line, file)

    # ----------------------------------------------------------------- expressions
    def expr(self, e: A.Expr, want: Type | None) -> N.Expr:
        if type(e) is A.FloatLit:  # expr_FloatLit inlined: the commonest leaf
            out: N.Expr = N.Const(FLOAT, False, e.value)
        else:
            fn = self._expr_fns.get(type(e))
            if fn is None:
                fn = self._expr_fns[type(e)] = method_of(self, "expr_", e, _EXPR_FNS)
            out = fn(self, e)
        if want is not None and out.ty is not want and out.ty != want and want != ERROR \
                and out.ty != ERROR:
            if out.ty.is_float and (want.is_triple or want.base == "matrix"):
                return self.convert(out, want)
            if out.ty.is_pointlike and want.is_pointlike:
                return self.convert(out, want)
        return out

    def expr_FloatLit(self, e: A.FloatLit) -> N.Expr:
        return N.Const(FLOAT, False, e.value)

    def expr_StringLit(self, e: A.StringLit) -> N.Expr:
        return N.Const(STRING, False, e.value)

    def expr_Name(self, e: A.Name) -> N.Expr:
        sym = e.sym
        kind = sym.kind
        if kind == "constant":
            return N.Const(sym.type, False, B.CONSTANT_VALUES[sym.name])
        # (var_for's lookups of a Var already made, inlined: most names are those)
        if kind == "global":
            var = self.globals.get(sym.name)
            fn = self.current_fn
            if var is not None and fn is not None:
                fn.globals_read.add(sym.name)
        else:
            var = self.vars.get(sym.uid)
        if var is None:
            var = self.var_for(sym)
        return N.Ref(var.ty, var.varying, var)

    def expr_Unary(self, e: A.Unary) -> N.Expr:
        v = self.expr(e.operand, None)
        if e.op == "+":
            return v
        if e.op == "-" and isinstance(v, N.Const) and isinstance(v.value, float):
            return N.Const(v.ty, False, -v.value)
        return N.Unary(e.ty, e.varying, e.op, v)

    def expr_Binary(self, e: A.Binary) -> N.Expr:
        left = self.expr(e.left, None)
        right = self.expr(e.right, None)
        ty: Type = e.ty
        if e.op in ("+", "-", "*", "/") and ty.is_triple:
            if left.ty.is_float:
                left = self.convert(left, ty)
            if e.op in ("+", "-") and right.ty.is_float:  # (scaling by a float: a float)
                right = self.convert(right, ty)
        elif e.op in ("+", "-") and ty.base == "matrix":
            left, right = self.convert(left, ty), self.convert(right, ty)
        elif e.op in ("==", "!=") and left.ty != right.ty:
            if left.ty.is_float:
                left = self.convert(left, right.ty)
            elif right.ty.is_float:
                right = self.convert(right, left.ty)
        return N.Binary(ty, e.varying, e.op, left, right)

    def expr_Ternary(self, e: A.Ternary) -> N.Expr:
        cond = self.expr(e.cond, FLOAT)
        a = self.convert(self.expr(e.then, e.ty), e.ty)
        b = self.convert(self.expr(e.other, e.ty), e.ty)
        return N.Select(e.ty, e.varying, cond, a, b)

    def expr_Assign(self, e: A.Assign) -> N.Expr:
        self.rep.report("E4001", e.span, construct="an assignment inside an expression",
                        mode="this", hint="move the assignment into a statement of its own")
        return N.Const(ERROR, False, 0.0)

    def expr_Tuple(self, e: A.Tuple) -> N.Expr:
        items = [self.convert(self.expr(i, FLOAT), FLOAT) for i in e.items]
        return N.Construct(e.ty, e.varying, items)

    def expr_ArrayLit(self, e: A.ArrayLit) -> N.Expr:
        elem = e.ty.element if e.ty.is_array else e.ty
        return N.ArrayLit(e.ty, e.varying, [self.convert(self.expr(i, elem), elem)
                                            for i in e.items])

    def expr_Cast(self, e: A.Cast) -> N.Expr:
        target: Type = e.ty
        op = e.operand
        if isinstance(op, A.Tuple):
            inner: N.Expr = N.Construct(target, op.varying,
                                        [self.convert(self.expr(i, FLOAT), FLOAT)
                                         for i in op.items])
        else:
            inner = self.expr(op, target)
            inner = self.convert(inner, target)
        if e.space is None:
            return inner
        space = self.expr(e.space, STRING)
        if isinstance(space, N.Const) and space.value in ("current", "rgb"):
            return inner
        if target.base == "color":
            return N.ColorFrom(target, e.varying, space, inner)
        self.asks = True
        return N.SpaceTo(target, e.varying, space, inner)

    def expr_Index(self, e: A.Index) -> N.Expr:
        base = self.expr(e.base, None)
        return N.Index(e.ty, e.varying, base, self.expr(e.index, FLOAT))

    def expr_Arrow(self, e: A.Arrow) -> N.Expr:
        if e.obj is not None and e.obj.ty is not None and e.obj.ty.base == "shader":
            return self.coshader_access(e)  # ir/coshaders.py
        self.rep.report("E4001", e.span, construct="co-shader and struct access ('->')",
                        mode="this version's", hint="inline the co-shader's code into the "
                        "shader; structs and co-shaders are not translated yet")
        return N.Const(ERROR, False, 0.0)

    def expr_Call(self, e: A.Call) -> N.Expr:
        target = e.target
        if isinstance(target, FunctionSym):
            return self.call_user(e, target)
        sig = target
        if e.name in _HANDLE_CALLS:
            return self.coshader_handle(e)  # ir/coshaders.py
        if sig.lowered:
            std = self.std.functions.get(e.name)
            if std is None or len(std.params) != len(sig.params):
                self.rep.report("E4001", e.name_span or e.span, construct=f"{e.name}()",
                                mode="this", hint="its RSL definition is missing")
                return N.Const(ERROR, False, 0.0)
            call = self.call_user(e, std)
            if e.name == "specular" and self.profile.specular_exponent != 1.0:
                self.profile_specular(call)
            return call
        if sig.reads:
            self.note_reads(sig.reads)
        args: list[N.Expr] = []
        channel = None
        params = sig.params
        known = len(params)
        for i, arg in enumerate(e.args):
            if i == 0 and isinstance(arg, A.Index) and sig.channel:
                channel = self.expr(arg.index, FLOAT)
                arg = arg.base
            param = params[i] if i < known else None
            want = param.type if param is not None else None
            if param is not None and param.output:
                args.append(self.expr(arg, None))
            else:
                args.append(self.convert(self.expr(arg, want), want) if want else
                            self.expr(arg, None))
        if e.name in _ASKING:
            self.asks = True
        return N.Call(e.ty, e.varying, e.name, args, sig, channel)

    def profile_specular(self, call: N.Expr) -> None:
        """A renderer profile's ``specular()`` exponent, k / roughness: roughness / k
        passed to RISpec's definition (profiles.py)."""
        if isinstance(call, N.CallUser) and len(call.args) == 3:
            rough = call.args[2]
            k = N.Const(FLOAT, False, self.profile.specular_exponent)
            call.args[2] = N.Binary(FLOAT, rough.varying, "/", rough, k)

    def note_reads(self, names: frozenset[str]) -> None:
        """A built-in that reads globals implicitly: the code calling it reads them."""
        if not names:
            return
        kind = self.shader.kind if self.shader is not None else "surface"
        for name in names:
            glob = B.global_var(kind, name)
            if glob is not None and name not in self.globals:
                self.global_var(name, glob.type)
        if self.current_fn is not None:
            self.current_fn.globals_read |= names
        else:
            self.implicit |= names

    def call_user(self, e: A.Call, fsym: FunctionSym) -> N.Expr:
        fn = self.function(fsym, e)
        if fn is None:
            return N.Const(ERROR, False, 0.0)
        if self.current_fn is not None and fn not in self.current_fn.callees:
            self.current_fn.callees.append(fn)
        args = []
        for p, arg in zip(fsym.params, e.args, strict=False):
            lowered = self.expr(arg, None if p.output else p.type)
            args.append(lowered if p.output else self.convert(lowered, p.type))
        return N.CallUser(fsym.ret, True, fn, args)


# ------------------------------------------------------------------ tree utilities


def line_finder(smap: SourceMap) -> Callable[[int], tuple[int, str] | None]:
    """``smap.line_of``, made one call with no Python step inside where every segment of
    ``smap`` is a verbatim copy of one file at one shift (a file without includes and
    macros, the usual case; lowering asks for every statement's line): whichever segment
    holds the offset, the file line at the offset shifted, clamped to the file's text as
    ``SourceFile.line_col`` clamps. tests/test_ir_facts.py compares both at every offset
    of the corpus's files."""
    segments = smap.segments
    if not segments:
        return smap.line_of
    seg = segments[0]
    file = seg.file
    if any(not s.linear or s.file is not file
           or s.src_start - s.out_start != seg.src_start - seg.out_start for s in segments):
        return smap.line_of
    starts, shift, base, name = file.line_starts, file.line_shift, seg.src_start - \
        seg.out_start, file.name
    last = len(file.text)

    def line_of(offset: int) -> tuple[int, str]:
        at = offset + base
        return bisect_right(starts, 0 if at < 0 else last if at > last else at) + shift, name

    return line_of


def _declared_symbol(d: A.Declarator) -> Symbol | None:
    return d.sym


def _binary_type(op: str, a: Type, b: Type) -> Type:
    from ..sema.types import binary_result

    res = binary_result(op, a, b)
    return res if res is not None else a


def lower(checked: Checked, reporter: Reporter, smap: SourceMap | None,
          definitions: Definitions | None = None, profile: str | None = None
          ) -> list[N.Shader]:
    """Lower every shader of a checked program (see the module docstring).
    ``definitions``: the checked ``ir/stdlib.sl`` (``pipeline.definitions()``); a call of
    a ``lowered`` built-in without them is E4001. ``profile``: a renderer profile's
    meaning of built-ins (``profiles.py``; None = RISpec)."""
    lw = Lowerer(reporter, smap, definitions, profile)
    lw.file_decls = [item for item in checked.program.items if isinstance(item, A.VarDecl)]
    lw.coshaders = fetched_coshaders(checked.coshaders, checked.fetched)
    shaders = []
    for info in checked.shaders:
        lw.funcs = {}
        shaders.append(lw.lower_shader(info))
        map_lightsource(shaders[-1])  # "lightsource" in a light: its own space (coordsys.py)
    return shaders
