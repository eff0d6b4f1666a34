"""Semantic analysis: names, types, uniform/varying, outputs (RISpec 3.2 chapters 11-14).

Input: an ``ast.Program`` without syntax errors and a Reporter. Output: a ``Checked``
result; the AST is annotated in place (``Expr.ty``, ``Expr.varying``, ``Name.sym``,
``Call.target``) and every shader gets a ``ShaderInfo`` (its parameters, the globals it
reads and writes, the built-ins it calls directly or through user functions, whether it
needs lights or derivatives). Later stages read these; they never re-derive types.

Rules implemented here (each with a test in tests/test_sema.py):
- scopes as in C (the globals are an outer scope: a parameter or local may shadow one);
  a function sees globals only through ``extern`` — a function that reads a global
  without it is accepted with W3001 (once per function), as the renderers of its day
  accepted it; an enclosing function's or shader's variable needs ``extern`` (E3001
  otherwise), declared with the variable's own type (E3025);
- each shader type's global variables (``builtins.GLOBALS``); ``L``/``Cl``/``Ol`` only
  inside ``illuminance`` (surfaces) or ``illuminate``/``solar`` (lights): E3008;
- RSL's promotions (float -> triple and matrix; among point/vector/normal) and the
  operator table of ``types.binary_result``;
- overload resolution by argument types AND by the type the context expects (``color c
  = noise(P)`` picks the colour noise); user functions come before built-ins, so a
  shader may redefine ``diffuse`` as the seed does;
- a parameter may share a built-in's name (the seed's Citrus has ``mix``): calls still
  reach the function, the name alone reaches the parameter;
- uniform/varying: parameters are uniform unless declared varying, locals varying
  unless declared uniform; a varying value may not flow into a uniform parameter (nor
  into a ``uniform`` formal, nor back through an output argument), nor may one be
  assigned under varying control flow (E3009); a ``uniform`` local is made varying
  instead (W3004, lenient.py); a user function's result is
  varying when an argument is, or when its body reads varying state of its own (globals,
  externs, members) or calls an always-varying built-in;
- output arguments need assignable variables (E3016) of the parameter's type; an array
  of any length fits an output ``T[]`` (``attribute()``, ``textureinfo()``) except in
  the resizing built-ins (``push``, ``resize``...);
- a class method named after a shader type (``light()``) is checked as that type; a
  class with ``surface`` and ``displacement`` methods gives two shaders (``class_displacement``);
- a built-in without outputs whose value is dropped (``normalize(N);``) warns (W3003);
- what RenderMan's compilers accepted beyond these rules is accepted with a W-code
  (lenient.py, docs/compat.md).

The statements and declarations are checked here, the expressions in expressions.py,
the calls in calls.py (mixins of :class:`Checker`).
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from contextlib import contextmanager

from ..diagnostics import Reporter
from ..kinds import CLASS_METHOD_KINDS
from ..records import field, fields, method_of, node
from ..source import Span
from ..syntax import ast as A
from . import builtins as B
from .calls import CallsMixin
from .classrun import SETUP, formal_global, run_order
from .coshaders import CoShader, CoshaderChecks
from .expressions import _CLASS_EXPR_FNS, ExpressionsMixin
from .lenient import Leniency, LenientMixin, check_with_leniency
from .scopes import FunctionSym, Scope, Symbol
from .types import (
    BY_NAME,
    ERROR,
    FLOAT,
    POINT,
    STRING,
    VECTOR,
    VOID,
    Type,
)

_UIDS = itertools.count(1)
#: (checker class, statement class) -> its stmt_ function (records.method_of)
_STMT_FNS: dict = {}
#: checker class -> its ``stmt_fns`` table (statement class -> function)
_CLASS_STMT_FNS: dict[type, dict] = {}
_GLOBAL_PROTOS: dict[str, list[tuple[str, dict[str, object]]]] = {}


def _global_protos(kind: str) -> list[tuple[str, dict[str, object]]]:
    """(name, the attributes of its Symbol but the uid) of each global of ``kind``."""
    got = _GLOBAL_PROTOS.get(kind)
    if got is None:
        got = _GLOBAL_PROTOS[kind] = [
            (name, dict(Symbol(name, "global", g.type, varying=g.varying, writable=g.writable,
                               only_in=g.only_in).__dict__))
            for name, g in B.GLOBALS.get(kind, B.GLOBALS["surface"]).items()]
    return got


_LAZY_CONSTANTS: dict[tuple, dict[str, tuple[dict[str, object], int]]] = {}


def _lazy_constants() -> dict[str, tuple[dict[str, object], int]]:
    """name -> (the attributes of its Symbol but the uid, 0) of each of ``B.CONSTANTS``
    (``Scope.declare_lazy_all``'s argument, uid 0), made once for its current contents
    and never changed."""
    key = tuple(B.CONSTANTS.items())
    last_key, last = _LAST_CONSTANTS[0]
    if key == last_key:  # (the same items: compared by identity first, no Type hash)
        return last
    got = _LAZY_CONSTANTS.get(key)
    if got is None:
        got = _LAZY_CONSTANTS[key] = {
            name: (dict(Symbol(name, "constant", value_type, varying=False,
                               writable=False).__dict__), 0)
            for name, value_type in B.CONSTANTS.items()}
    _LAST_CONSTANTS[0] = (key, got)
    return got


#: the key and table ``_lazy_constants`` answered last (one entry)
_LAST_CONSTANTS: list[tuple[tuple, dict]] = [((None,), {})]


_LAZY_GLOBALS: dict[str, dict[str, tuple[dict[str, object], int]]] = {}


def _lazy_globals(kind: str) -> dict[str, tuple[dict[str, object], int]]:
    """name -> (``_global_protos`` attributes, its index there) of the globals of
    ``kind``: ``Scope.declare_lazy_all``'s argument, made once per kind and never changed
    (depends on nothing but ``_global_protos(kind)``)."""
    got = _LAZY_GLOBALS.get(kind)
    if got is None:
        got = _LAZY_GLOBALS[kind] = {name: (proto, k) for k, (name, proto)
                                     in enumerate(_global_protos(kind))}
    return got


#: RSL 2.0 class methods that run, in this order, before the method of the shader's kind.
CLASS_SETUP_METHODS = SETUP


def last_symbol_uid() -> int:
    """The largest uid a symbol of this process may hold so far."""
    global _UIDS
    nxt = next(_UIDS)
    _UIDS = itertools.count(nxt)
    return nxt - 1


#: where the uids of the built-in definitions' symbols start (pipeline._build_builtin_ir).
#: They may come from another process's cache (defcache.py), in which the user's own
#: symbols were numbered before or after them; a range of their own keeps the two apart
#: whatever the order, as no file makes 2**40 symbols.
BUILTIN_UIDS = 1 << 40


@contextmanager
def builtin_uids() -> Iterator[None]:
    """Symbols made inside take uids from :data:`BUILTIN_UIDS` up; outside, the process's
    own count goes on where it was."""
    global _UIDS
    saved = _UIDS
    _UIDS = itertools.count(BUILTIN_UIDS)
    try:
        yield
    finally:
        _UIDS = saved


@node
class ShaderInfo:
    node: A.ShaderDef | A.ClassDef
    kind: str  # surface, light, displacement, volume, imager, transformation
    name: str
    params: list[Symbol] = field(default_factory=list)
    globals_read: set[str] = field(default_factory=set)
    globals_written: set[str] = field(default_factory=set)
    calls: set[str] = field(default_factory=set)  # builtins, directly or via functions
    functions: list[FunctionSym] = field(default_factory=list)  # user functions reached
    uses_lights: bool = False
    uses_derivs: bool = False


@node
class Checked:
    program: A.Program
    shaders: list[ShaderInfo]
    functions: list[FunctionSym]
    structs: dict[str, A.StructDef]
    #: Named coordinate systems (sema/lenient.py): name -> the span of its first use.
    named_spaces: dict[str, Span] = field(default_factory=dict)
    # the co-shaders present (sema/coshaders.py) and the handles the program fetches
    coshaders: list[CoShader] = field(default_factory=list)
    fetched: set[str] = field(default_factory=set)


@node
class _Ctx:
    """What the statement being checked sits inside."""

    kind: str  # the shader kind whose globals are visible
    function: FunctionSym | None = None
    shader: ShaderInfo | None = None
    loops: int = 0
    light_loop: str | None = None  # "illuminance" | "illuminate"
    varying_control: int = 0


class Checker(LenientMixin, CoshaderChecks, CallsMixin, ExpressionsMixin):
    def __init__(self, reporter: Reporter, lenient: Leniency | None = None,
                 coshaders: list[CoShader] | None = None) -> None:
        self.rep = reporter
        # this class's dispatch tables, node class -> its expr_/stmt_ function
        self.expr_fns = _CLASS_EXPR_FNS.setdefault(type(self), {})
        self.stmt_fns = _CLASS_STMT_FNS.setdefault(type(self), {})
        self.init_leniency(lenient)
        self.init_coshaders(coshaders)
        self.globals_scope = Scope(kind="global")
        self.structs: dict[str, A.StructDef] = {}
        self.functions: list[FunctionSym] = []
        #: every name a user function of any scope has (``Scope.declare_function``)
        self.function_names: set[str] = set()
        self.shaders: list[ShaderInfo] = []
        self.ctx = _Ctx("surface")
        self.scope = self.globals_scope
        self.node_fn: dict[int, FunctionSym] = {}
        self.file_kinds: set[str] = {"surface"}
        # the constants (PI, null), made when first used, each with uid 0
        self.globals_scope.declare_lazy_all(_lazy_constants(), 0)

    # ----------------------------------------------------------------- driver
    def check_program(self, prog: A.Program) -> Checked:
        kinds = [self.kind_of(s) for s in prog.shaders]
        default_kind = kinds[0] if kinds else "surface"
        self.file_kinds = set(kinds) or {"surface"}
        # top-level functions see the globals of the file's (first) shader kind
        self.top_globals = Scope(self.globals_scope, "shader")
        saved, self.scope = self.scope, self.top_globals
        self.declare_globals(default_kind)
        self.scope = saved
        for item in prog.items:
            if isinstance(item, A.StructDef):
                if item.name in self.structs:
                    self.rep.report("E3002", item.span, name=item.name)
                self.structs[item.name] = item
            elif isinstance(item, A.FunctionDef):
                self.ctx = _Ctx(default_kind)
                self.check_function(item, self.globals_scope)
            elif isinstance(item, A.VarDecl):
                self.ctx = _Ctx(default_kind)
                self.check_vardecl(item, "local")
            elif isinstance(item, A.ShaderDef):
                self.check_shader(item)
            elif isinstance(item, A.ClassDef):
                self.check_class(item)
        return Checked(prog, self.shaders, self.functions, self.structs,  # (positional)
                       self.space_uses, self.coshaders, self.fetched)

    def kind_of(self, node: A.ShaderDef | A.ClassDef) -> str:
        if isinstance(node, A.ShaderDef):
            return node.kind
        names = {m.name for m in node.methods}
        for kind in CLASS_METHOD_KINDS:
            if kind in names:
                return kind
        return "surface"

    def new_symbol(self, name: str, kind: str, ty: Type, **kw: object) -> Symbol:
        # unique in the process, not per check: lowering keys variables by uid, and one
        # IR holds symbols of several checks (the user's file and ir/stdlib.sl)
        return Symbol(name, kind, ty, uid=next(_UIDS), **kw)  # type: ignore[arg-type]

    def push(self, kind: str = "block") -> Scope:
        self.scope = Scope(self.scope, kind)
        return self.scope

    def pop(self) -> None:
        assert self.scope.parent is not None
        self.scope = self.scope.parent

    def declare(self, sym: Symbol, span) -> None:
        old = self.scope.declare(sym)
        if old is not None and not self.shadow_parameter(sym, old, span):
            self.rep.report("E3002", span, name=sym.name)

    # ----------------------------------------------------------------- shaders
    def check_shader(self, node: A.ShaderDef) -> None:
        info = ShaderInfo(node, node.kind, node.name)
        self.shaders.append(info)
        self.ctx = _Ctx(node.kind, None, info)
        saved = self.scope
        self.scope = Scope(saved, "shader")  # (push)
        self.declare_globals(node.kind)
        # parameters and body share a scope (C rules) inside the globals' scope, so a
        # local or parameter may shadow a global (`vector v`, `float u`)
        self.scope = Scope(self.scope, "shader")  # (push)
        info.params = self.declare_params(node.params, "param")
        self.check_block_in_scope(node.body)
        self.scope = saved  # (pop, pop)
        self.finish_info(info)

    def check_class(self, node: A.ClassDef) -> None:
        kind = self.kind_of(node)
        info = ShaderInfo(node, kind, node.name)
        self.shaders.append(info)
        self.ctx = _Ctx(kind, None, info)
        self.push("shader")
        self.declare_globals(kind)
        self.push("shader")
        info.params = self.declare_params(node.params, "param")
        for member in node.members:
            self.check_vardecl(member, "member")
        for method in node.methods:
            self.declare_function_sym(method)
        for method in node.methods:
            # a method named after a shader type runs as that type (builtins.py: "the
            # kind is that of the method being checked"); other methods as the class
            mkind = method.name if method.name in CLASS_METHOD_KINDS else kind
            self.ctx = _Ctx(mkind, None, info)
            own_globals = mkind != kind
            if own_globals:
                self.push("shader")
                self.declare_globals(mkind)
            self.check_function(method, self.scope, declared=True, methods_see_shader=True)
            if own_globals:
                self.pop()
        methods = {m.name: m for m in node.methods}
        for name in run_order(kind, methods):  # classrun.py; displacement: below
            if name != "displacement":
                self.note_run_method(info, self.node_fn[id(methods[name])])
        self.ctx = _Ctx(kind, None, info)
        self.pop()
        self.pop()
        self.class_displacement(node, info)
        self.finish_info(info)

    def class_displacement(self, node: A.ClassDef, info: ShaderInfo) -> None:
        """A class with both ``surface`` and ``displacement`` methods is two shaders: the
        surface (which runs the displacement method first, for the member values and the
        displaced P and N it sees, as RenderMan runs displacement before surface) and
        ``<Class>_displacement`` (members and the displacement method only)."""
        method = next((m for m in node.methods if m.name == "displacement"), None)
        if info.kind != "surface" or method is None:
            return
        fn = self.node_fn[id(method)]
        self.note_run_method(info, fn)
        disp = ShaderInfo(node, "displacement", f"{node.name}_displacement",
                          params=list(info.params))
        self.shaders.append(disp)
        for m in node.methods:
            if m.name in CLASS_SETUP_METHODS:
                self.note_run_method(disp, self.node_fn[id(m)])
        self.note_run_method(disp, fn)
        self.finish_info(disp)

    def note_run_method(self, info: ShaderInfo, fn: FunctionSym) -> None:
        """The method a class runs as its shader (``surface()``...) is the shader's body:
        its calls, lights and callees count for the shader, and its output formals named
        after the kind's globals (``output color Ci, Oi``) are the globals it writes."""
        info.calls |= fn.calls
        info.uses_lights |= fn.uses_lights
        for callee in fn.callees:
            if callee not in info.functions:
                info.functions.append(callee)
        kind_globals = B.GLOBALS.get(info.kind, B.GLOBALS["surface"])
        for i, p in enumerate(fn.params):
            name = formal_global(fn.name, i, p.name, kind_globals) or ""
            g = kind_globals.get(name)
            if p.output and g is not None and g.writable:
                info.globals_written.add(name)

    def declare_globals(self, kind: str) -> None:
        """The globals of shader kind ``kind``, each a Symbol with the next uid (as
        ``new_symbol`` numbers them) copied from a template. Every shader declares ~30
        and uses a few: each is made when first looked up (``Scope.declare_lazy``),
        with the uid it would have had had it been made here."""
        global _UIDS
        table = _LAZY_GLOBALS.get(kind) or _lazy_globals(kind)  # (one entry a global)
        first = next(_UIDS)
        _UIDS = itertools.count(first + len(table))
        scope = self.scope
        if scope.lazy is None and not scope.names:  # a new scope (always, so far)
            scope.lazy, scope.lazy_base = table, first  # (declare_lazy_all, inlined)
            return
        protos = _global_protos(kind)  # pragma: no cover - see above
        for k, (name, proto) in enumerate(protos):  # pragma: no cover - see above
            scope.declare_lazy(name, proto, first + k)

    def declare_params(self, groups: list[A.VarDecl], kind: str) -> list[Symbol]:
        out: list[Symbol] = []
        for group in groups:
            out.extend(self.check_vardecl(group, kind))
        return out

    def finish_info(self, info: ShaderInfo) -> None:
        """Close the call graph: built-ins reached through user functions count too."""
        seen: set[int] = set()
        stack = list(info.functions)
        while stack:
            fn = stack.pop()
            if id(fn) in seen:
                continue
            seen.add(id(fn))
            info.calls |= fn.calls
            info.uses_lights |= fn.uses_lights
            stack.extend(fn.callees)
        ordered = []
        seen_ids: set[int] = set()
        self._post_order(info.functions, ordered, seen_ids)
        info.functions = ordered
        for name in info.calls:
            for sig in B.signatures(name):
                if sig.needs_derivs:
                    info.uses_derivs = True
                if sig.needs_lights:
                    info.uses_lights = True

    def _post_order(self, fns: list[FunctionSym], out: list[FunctionSym], seen: set[int]) -> None:
        for fn in fns:
            if id(fn) in seen:
                continue
            seen.add(id(fn))
            self._post_order(fn.callees, out, seen)
            out.append(fn)

    # ----------------------------------------------------------------- functions
    def declare_function_sym(self, node: A.FunctionDef) -> FunctionSym:
        ret = self.typespec_type(node.return_type, None)
        params: list[Symbol] = []
        for group in node.formals:
            ty = group.type
            for d in group.declarators:
                pty = self.typespec_type(ty, d.array)
                # (new_symbol's Symbol, positional: see check_vardecl)
                sym = Symbol(d.name, "formal", pty, ty.detail != "uniform", ty.output,
                             ty.output, d.name_span, d, None, False, d.init, None, next(_UIDS))
                d.sym = sym
                params.append(sym)
        fn = FunctionSym(node.name, node, ret, params)
        shape = [(p.type, p.output) for p in params]
        for other in self.scope.functions.get(node.name, ()):
            if other.ret == ret and [(p.type, p.output) for p in other.params] == shape:
                # the same signature twice in one scope (RSL overloads by the parameter
                # types and by the return type, as noise() is)
                self.rep.report("E3002", node.name_span or node.span, name=node.name)
                break
        self.scope.declare_function(fn)
        self.function_names.add(node.name)
        self.functions.append(fn)
        self.node_fn[id(node)] = fn
        return fn

    def check_function(self, node: A.FunctionDef, scope: Scope, declared: bool = False,
                       methods_see_shader: bool = False) -> None:
        saved_scope, saved_ctx = self.scope, self.ctx
        self.scope = scope
        fn = self.node_fn[id(node)] if declared else self.declare_function_sym(node)
        if scope is self.globals_scope:
            self.scope = self.top_globals
        self.ctx = _Ctx(saved_ctx.kind, fn, saved_ctx.shader)
        self.push("block" if methods_see_shader else "function")
        for p in fn.params:
            p.owner = fn
            p.writable = True  # formals are assignable locals; outputs flow back
            self.declare(p, p.span)
            if p.default is not None:
                self.check_expr(p.default, p.type)
        if node.body is not None:
            self.check_block_in_scope(node.body)
            if fn.ret != VOID and not _has_return(node.body):
                self.rep.report("E3012", node.name_span, name=node.name, type=str(fn.ret))
        self.pop()
        self.scope, self.ctx = saved_scope, saved_ctx

    # ----------------------------------------------------------------- statements
    def check_block_in_scope(self, block: A.Block | None) -> None:
        if block is not None:
            fns = self.stmt_fns
            for stmt in block.stmts:  # (check_stmt's dispatch, inlined)
                fn = fns.get(stmt.__class__)
                if fn is None:
                    self.check_stmt(stmt)
                else:
                    fn(self, stmt)

    def check_stmt(self, s: A.Stmt) -> None:
        fn = self.stmt_fns.get(s.__class__)
        if fn is None:
            if getattr(self, "stmt_" + type(s).__name__, None) is None:  # pragma: no cover
                raise TypeError(f"no checker for {type(s).__name__}")  # (every class has one)
            fn = self.stmt_fns[s.__class__] = method_of(self, "stmt_", s, _STMT_FNS)
        fn(self, s)

    def stmt_Block(self, s: A.Block) -> None:
        self.scope = Scope(self.scope, "block")  # (push)
        self.check_block_in_scope(s)
        self.pop()

    def stmt_Empty(self, s: A.Empty) -> None:
        pass

    def stmt_ExprStmt(self, s: A.ExprStmt) -> None:
        e = s.expr
        if e.__class__ is A.Assign and e.target.__class__ is A.Name \
                and e.target.name == "L" and self.light_L_outside(s):  # (its first tests)
            return
        self.check_expr(s.expr, None)
        e = s.expr
        if isinstance(e, A.Call) and isinstance(e.target, B.Signature):
            sig = e.target
            ret = sig.ret  # (ret != VOID, without Type's __eq__)
            if (ret.base != "void" or ret.array is not None) \
                    and not any(p.output for p in sig.params):
                # a built-in without outputs whose value is dropped does nothing
                self.rep.report("W3003", e.span, name=e.name)

    def stmt_VarDecl(self, s: A.VarDecl) -> None:
        self.check_vardecl(s, "local")

    def stmt_FunctionDef(self, s: A.FunctionDef) -> None:
        self.check_function(s, self.scope)

    def stmt_If(self, s: A.If) -> None:
        varying = self.check_condition(s.cond)
        self.ctx.varying_control += varying
        self.check_branch(s.then)
        if s.other is not None:
            self.check_branch(s.other)
        self.ctx.varying_control -= varying

    def check_branch(self, s: A.Stmt) -> None:
        if s.__class__ is A.Block:  # its own scope is the branch's (one would stay empty)
            self.stmt_Block(s)
            return
        self.scope = Scope(self.scope, "block")  # (push, check_stmt and pop, inlined)
        fn = self.stmt_fns.get(s.__class__)
        if fn is None:
            self.check_stmt(s)
        else:
            fn(self, s)
        self.pop()

    def stmt_While(self, s: A.While) -> None:
        varying = self.check_condition(s.cond)
        self.loop_body(s.body, varying)

    def stmt_For(self, s: A.For) -> None:
        if s.init is not None:
            self.check_expr(s.init, None)
        varying = self.check_condition(s.cond) if s.cond is not None else False
        if s.step is not None:
            self.ctx.varying_control += varying
            self.check_expr(s.step, None)
            self.ctx.varying_control -= varying
        self.loop_body(s.body, varying)

    def loop_body(self, body: A.Stmt, varying: bool) -> None:
        self.ctx.loops += 1
        self.ctx.varying_control += varying
        self.check_branch(body)
        self.ctx.varying_control -= varying
        self.ctx.loops -= 1

    def check_condition(self, cond: A.Expr) -> bool:
        ty = self.check_expr(cond, FLOAT)
        if ty is not FLOAT and ty != ERROR and not ty.is_float:
            self.rep.report("E3015", cond.span, type=str(ty))
        return cond.varying

    def stmt_Break(self, s: A.Break) -> None:
        self.check_loop_level(s, "break")

    def stmt_Continue(self, s: A.Continue) -> None:
        self.check_loop_level(s, "continue")

    def check_loop_level(self, s: A.Break | A.Continue, what: str) -> None:
        if self.ctx.loops == 0:
            self.rep.report("E3013", s.span, what=what)
        elif s.level > self.ctx.loops:
            self.rep.report("E3014", s.span, level=s.level, depth=self.ctx.loops)

    def stmt_Return(self, s: A.Return) -> None:
        fn = self.ctx.function
        if fn is None:
            if s.value is not None:
                self.rep.report("E3011", s.span)
                self.check_expr(s.value, None)
            return
        if s.value is None:
            if fn.ret != VOID:
                self.rep.report("E3012", s.span, name=fn.name, type=str(fn.ret))
            return
        ty = self.check_expr(s.value, fn.ret)
        if fn.ret == VOID:
            self.rep.report("E3005", s.value.span, src=str(ty), dst="void")
        else:
            self.require_convertible(s.value, ty, fn.ret)

    def stmt_Illuminance(self, s: A.Illuminance) -> None:
        if self.ctx.kind == "light" and self.ctx.function is None:
            self.rep.report("E3021", s.span, construct="illuminance",
                            where="surface, volume and displacement shaders and functions")
        if s.category is not None:
            self.expect_type(s.category, STRING)
        self.expect_type(s.position, POINT)
        if s.axis is not None:
            self.expect_type(s.axis, VECTOR)
            self.expect_type(s.angle, FLOAT)
        self.mark_lights()
        self.light_body(s.body, "illuminance", loop=True)

    def mark_lights(self) -> None:
        if self.ctx.function is not None:
            self.ctx.function.uses_lights = True
        elif self.ctx.shader is not None:
            self.ctx.shader.uses_lights = True

    def light_body(self, body: A.Stmt | None, which: str, loop: bool) -> None:
        if body is None:
            return
        saved = self.ctx.light_loop
        self.ctx.light_loop = which
        self.ctx.loops += loop
        self.ctx.varying_control += 1  # lights are a varying loop
        self.check_branch(body)
        self.ctx.varying_control -= 1
        self.ctx.loops -= loop
        self.ctx.light_loop = saved

    def stmt_Illuminate(self, s: A.Illuminate) -> None:
        self.check_light_statement(s, "illuminate")
        self.expect_type(s.position, POINT)
        if s.axis is not None:
            self.expect_type(s.axis, VECTOR)
            self.expect_type(s.angle, FLOAT)
        self.light_body(s.body, "illuminate", loop=False)

    def stmt_Solar(self, s: A.Solar) -> None:
        self.check_light_statement(s, "solar")
        if s.axis is not None:
            self.expect_type(s.axis, VECTOR)
            self.expect_type(s.angle, FLOAT)
        self.light_body(s.body, "illuminate", loop=False)

    def check_light_statement(self, s: A.Stmt, name: str) -> None:
        if "light" not in self.possible_kinds():
            self.rep.report("E3021", s.span, construct=name, where="light shaders")

    def possible_kinds(self) -> set[str]:
        """The shader kinds the code being checked may run in: a top-level function may
        be called by any shader of the file, so any of their kinds will do."""
        if self.ctx.shader is None and self.ctx.function is not None:
            return self.file_kinds
        return {self.ctx.kind}

    def stmt_Gather(self, s: A.Gather) -> None:
        self.expect_type(s.category, STRING)
        self.expect_type(s.position, POINT)
        self.expect_type(s.direction, VECTOR)
        self.expect_type(s.angle, FLOAT)
        self.expect_type(s.samples, FLOAT)
        for opt in s.options:
            self.check_expr(opt, None)
        self.light_body(s.body, "gather", loop=True)
        if s.other is not None:
            self.light_body(s.other, "gather", loop=True)

    # ----------------------------------------------------------------- declarations
    def typespec_type(self, ts: A.TypeSpec, array: int | None) -> Type:
        if array is None:  # the shared constant (equal to a new one; `is` is then quick)
            shared = BY_NAME.get(ts.base)
            if shared is not None:
                return shared
        if ts.base in self.structs or ts.base in ("float", "point", "vector", "normal",
                                                  "color", "matrix", "string", "void",
                                                  "shader"):
            return Type(ts.base, array)
        self.rep.report("E3024", ts.span, name=ts.base, type=ts.base)
        return ERROR

    def check_vardecl(self, s: A.VarDecl, kind: str) -> list[Symbol]:
        ts = s.type
        out: list[Symbol] = []
        if ts.base == "void":
            self.rep.report("E3024", ts.span, name=s.declarators[0].name, type="void")
        shared = BY_NAME.get(ts.base)  # (typespec_type's answer for a scalar declarator)
        owner = self.ctx.function or self.ctx.shader
        for d in s.declarators:
            init = d.init
            ty = shared if shared is not None and d.array is None \
                else self.typespec_type(ts, d.array)
            if ts.extern:
                out.append(self.declare_extern(d, ty))
                continue
            if kind == "param":
                varying = ts.detail == "varying"
            else:
                varying = ts.detail != "uniform" or self.declared_promoted(d)
            # (new_symbol's Symbol, made here, with positional arguments in the fields'
            # order: keywords cost a dict per call, more than the rest of the Symbol)
            sym = Symbol(d.name, kind, ty, varying, ts.output, True, d.name_span, d, None,
                         False, init, owner, next(_UIDS))
            if init is not None:
                if init.__class__ is A.ArrayLit:
                    init_ty = self.check_init(init, ty, d.name)
                else:  # (check_init of any other expression, inlined)
                    init_ty = self.check_expr(init, ty)
                    if init_ty is not ty:
                        self.require_convertible(init, init_ty, ty)
                if not varying and init.varying and init_ty != ERROR \
                        and not self.promote_init(sym, d, kind):
                    self.rep.report("E3009", init.span, name=d.name)
            scope = self.scope  # (declare, inlined where the name is new in its scope)
            if d.name in scope.names or scope.lazy:
                self.declare(sym, d.name_span)
            else:
                scope.names[d.name] = sym
            d.sym = sym
            out.append(sym)
        return out

    def check_init(self, init: A.Expr, ty: Type, name: str) -> Type:
        got = self.check_expr(init, ty)
        if got is ty:  # (the usual case: no conversion, and no ArrayLit, whose type is new)
            return got
        if isinstance(init, A.ArrayLit) and ty.is_array and ty.array and got != ERROR:
            if len(init.items) != ty.array and not self.truncate_init(init, ty, name):
                self.rep.report("E3022", init.span, name=name, got=len(init.items),
                                expected=ty.array)
            return got
        self.require_convertible(init, got, ty)
        return got

    def declare_extern(self, d: A.Declarator, ty: Type) -> Symbol:
        """``extern type name;`` reaches a global or an enclosing function's variable."""
        target = self.scope.lookup(d.name)
        if target is None:
            self.rep.report("E3001", d.name_span, name=d.name)
            return self.new_symbol(d.name, "local", ty)
        alias_type = target.type
        if ty != ERROR and ty != target.type:
            self.rep.report("E3025", d.name_span, name=d.name, declared=str(ty),
                            actual=str(target.type))
            alias_type = ERROR  # reported once here, not again at each use
        alias = Symbol(target.name, target.kind, alias_type, target.varying, target.output,
                       target.writable, target.span, target.node, target.only_in, True,
                       target.default, target.owner, target.uid)
        self.scope.names[d.name] = alias
        return alias

    # ----------------------------------------------------------------- expressions
def _has_return(body: A.Block) -> bool:
    """Whether a function body has a return statement of its own (not one of a nested
    function's); a bare ``return;`` counts (it is reported where it stands)."""
    stack: list[object] = [body]
    while stack:
        n = stack.pop()
        if isinstance(n, list):
            stack.extend(n)
        elif isinstance(n, A.Return):
            return True
        elif isinstance(n, A.Stmt) and not isinstance(n, A.FunctionDef | A.VarDecl):
            stack.extend(getattr(n, f.name) for f in fields(n) if f.name != "span")
    return False


def check(program: A.Program, reporter: Reporter,
          coshaders: list[CoShader] | None = None) -> Checked:
    """Check ``program``; ``coshaders``: the co-shaders present (sema/coshaders.py)."""
    return check_with_leniency(
        program, reporter, lambda rep, lenient: Checker(rep, lenient, coshaders))


