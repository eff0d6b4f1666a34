"""The checker's expressions: types, conversions, names, assignments, casts and spaces,
indexing (a mixin of ``typecheck.Checker``, which holds the scopes, the reporter and the
statement checks; the calls are ``calls.CallsMixin``, the leniencies ``lenient.py``).

Every ``expr_<Node>`` method returns the expression's type (``ERROR`` after reporting)
and sets ``e.varying``; ``check_expr`` dispatches on the node class.
"""

from __future__ import annotations

from ..records import method_of
from ..syntax import ast as A
from . import builtins as B
from .scopes import Symbol, suggest
from .types import (
    BY_NAME,
    ERROR,
    FLOAT,
    MATRIX,
    POINT,
    STRING,
    TRIPLES,
    VECTOR,
    Type,
    binary_result,
    can_convert,
)

POINT_SPACES = ("current", "object", "shader", "world", "camera", "screen", "raster", "NDC")
# "eye" (PRMan, BMRT) is accepted as "camera" with W3011; see lenient.py
COLOR_SPACES = ("rgb", "hsv", "hsl", "YIQ", "xyz", "XYZ", "xyY")
_FLT_MAX = 3.4028234663852886e38  # float32's largest finite value
_FLT_TRUE_MIN = 1.401298464324817e-45  # its smallest denormal
_FLT_TINY = _FLT_TRUE_MIN / 2  # a literal nearer 0 than this rounds to 0 (W3014)
_NAME, _FLOAT = A.Name, A.FloatLit
_ARITH = frozenset(("+", "-", "*", "/"))
#: the types T for which ``binary_result(op, T, T)`` is T for the four arithmetic ops
_SAME_ARITH = frozenset(("float", "point", "vector", "normal", "color"))
#: the operators for which ``binary_result(op, FLOAT, FLOAT)`` is FLOAT
_FLOAT_OPS = _ARITH | {"&&", "||", "==", "!=", "<", ">", "<=", ">="}
LIGHT_LOOPS = {"illuminance": "an illuminance loop", "illuminate": "illuminate or solar"}

#: (checker class, expression class) -> its expr_ function (records.method_of); each
#: checker also keeps its class's own table, expression class -> function (``expr_fns``)
_EXPR_FNS: dict = {}
#: checker class -> its ``expr_fns`` table (shared by the checkers of one class)
_CLASS_EXPR_FNS: dict[type, dict] = {}


class ExpressionsMixin:
    """Expression checks (see the module docstring)."""

    def expect_type(self, e: A.Expr | None, ty: Type) -> None:
        if e is None:
            return
        got = self.check_expr(e, ty)
        if got is not ty:  # (require_convertible's first test)
            self.require_convertible(e, got, ty)

    def require_convertible(self, e: A.Expr, got: Type, want: Type) -> None:
        if got is want:  # (the usual case: one of the shared types; saves 5 __eq__)
            return
        # (got != ERROR and want != ERROR, on the fields: Type's __eq__ uncalled)
        if (got.base != "<error>" or got.array is not None) \
                and (want.base != "<error>" or want.array is not None) \
                and not can_convert(got, want):
            self.rep.report("E3005", e.span, src=str(got), dst=str(want))

    def check_expr(self, e: A.Expr, expected: Type | None) -> Type:
        cls = e.__class__
        if cls is _NAME:  # the commonest leaves, typed here (no dispatch, no calls)
            # (the name's symbol where finding it has nothing to
            # report, else None and expr_Name decides)
            name = e.name
            ctx = self.ctx
            fn = ctx.function
            scope = self.scope
            while scope is not None:  # (Scope.lookup, inlined)
                sym = scope.names.get(name)
                if sym is None and scope.lazy:
                    sym = scope._make_lazy(name)
                if sym is not None:
                    break
                if fn is not None and scope.kind == "function":
                    break
                scope = scope.parent
            if sym is not None and sym.only_in is None:
                if fn is not None and sym.varying and sym.owner is not fn:
                    fn.varying_result = True
                if sym.kind == "global" and ctx.shader is not None:
                    ctx.shader.globals_read.add(name)
                e.sym = sym
                e.varying = sym.varying
                ty = e.ty = sym.type
                return ty
        elif cls is _FLOAT:
            v = e.value
            # (finite in float32 and not rounding to 0: expr_FloatLit has nothing to say)
            if -_FLT_MAX <= v <= _FLT_MAX and (v >= _FLT_TINY or v == 0 or v <= -_FLT_TINY):
                e.varying = False
                e.ty = FLOAT
                return FLOAT
        fn = self.expr_fns.get(cls)
        if fn is None:
            fn = self.expr_fns[cls] = method_of(self, "expr_", e, _EXPR_FNS)
        ty = fn(self, e, expected)
        e.ty = ty
        return ty

    def expr_FloatLit(self, e: A.FloatLit, expected: Type | None) -> Type:
        e.varying = False
        v = abs(e.value)
        if v > _FLT_MAX:
            self.rep.report("W3014", e.span, text=e.text or repr(e.value), what="infinite")
        elif 0 < v < _FLT_TRUE_MIN / 2:
            self.rep.report("W3014", e.span, text=e.text or repr(e.value), what="0")
        return FLOAT

    def expr_StringLit(self, e: A.StringLit, expected: Type | None) -> Type:
        e.varying = False
        return STRING

    def expr_Name(self, e: A.Name, expected: Type | None) -> Type:
        sym = self.resolve_name(e)
        if sym is None:
            e.varying = False
            return ERROR
        e.sym = sym
        e.varying = sym.varying
        return sym.type

    def resolve_name(self, e: A.Name) -> Symbol | None:
        fn = self.ctx.function
        sym = self.scope.lookup(e.name, stop_at_function=fn is not None)
        outer = None
        if sym is None and fn is not None:
            outer = self.scope.lookup(e.name)
            if outer is not None and outer.kind == "global" and outer.only_in is not None:
                sym = outer  # L, Cl inside an illuminance loop belong to the loop
            elif outer is not None and outer.kind == "global":
                self.rep.report("W3001", e.span, func=fn.name, name=e.name,
                                type=str(outer.type))
                # warn once per function: the alias lives in the function's own scope
                self.scope.function_scope().names[e.name] = outer
                sym = outer
            elif outer is not None and outer.kind == "constant":
                sym = outer
        if sym is None:
            self.report_undeclared(e, outer)
            return None
        if fn is not None and sym.varying and sym.owner is not fn:
            fn.varying_result = True  # a global, an extern or a member: varying state
        if sym.only_in is not None and self.ctx.light_loop != sym.only_in:
            if not (sym.only_in == "illuminance" and self.ctx.light_loop == "gather"):
                self.rep.report("E3008", e.span, name=e.name, where=LIGHT_LOOPS[sym.only_in])
        if sym.kind == "global" and self.ctx.shader is not None:  # note_global, inlined
            self.ctx.shader.globals_read.add(sym.name)
        return sym

    def report_undeclared(self, e: A.Name, outer: Symbol | None = None) -> None:
        if outer is not None:  # a variable of the enclosing shader or function
            help = (f"'{e.name}' belongs to an enclosing scope; add `extern {outer.type} "
                    f"{e.name};` to the function body to use it")
            self.rep.report("E3001", e.span, help=help, name=e.name)
            return
        names = self.scope.visible_names() | self.globals_scope.visible_names()
        names |= set(B.GLOBALS.get(self.ctx.kind, {}))
        guess = suggest(e.name, names)
        help = f"did you mean '{guess}'?" if guess else None
        self.rep.report("E3001", e.span, help=help, name=e.name)

    def note_global(self, sym: Symbol, write: bool) -> None:
        if sym.kind != "global" or self.ctx.shader is None:
            return
        info = self.ctx.shader
        (info.globals_written if write else info.globals_read).add(sym.name)

    def expr_Unary(self, e: A.Unary, expected: Type | None) -> Type:
        ty = self.check_expr(e.operand, expected if e.op != "!" else FLOAT)
        e.varying = e.operand.varying
        if ty == ERROR:
            return ERROR
        if e.op == "!":
            if ty.is_float:
                return FLOAT
        elif ty.is_numeric:
            return ty
        self.rep.report("E3007", e.span, op=e.op, operand=str(ty))
        return ERROR

    def expr_Binary(self, e: A.Binary, expected: Type | None) -> Type:
        op = e.op
        arith = op in _ARITH
        hint = expected if arith else None
        left, right = e.left, e.right
        lt = self.check_expr(left, hint)
        rt = self.check_expr(right, hint)
        e.varying = left.varying or right.varying
        # binary_result's answers for the commonest operands, without calling it
        if lt is rt:
            if lt is FLOAT and op in _FLOAT_OPS:
                return FLOAT
            if arith and lt.array is None and lt.base in _SAME_ARITH:
                return VECTOR if op == "-" and lt.base == "point" else lt
        elif arith:  # a float and a triple: the triple
            if lt is FLOAT and rt.array is None and rt.base in TRIPLES:
                return rt
            if rt is FLOAT and lt.array is None and lt.base in TRIPLES:
                return lt
        res = binary_result(op, lt, rt)
        if res is None:
            self.rep.report("E3006", e.span, op=e.op, left=str(lt), right=str(rt))
            return ERROR
        if e.op == "-" and lt.base == "point" and rt.base == "point":
            return VECTOR
        return res

    def expr_Ternary(self, e: A.Ternary, expected: Type | None) -> Type:
        self.check_condition(e.cond)
        a = self.check_expr(e.then, expected)
        b = self.check_expr(e.other, expected)
        e.varying = e.cond.varying or e.then.varying or e.other.varying
        if a == ERROR or b == ERROR:
            return ERROR
        if a == b:
            return a
        for ty in ((expected,) if expected else ()) + (a, b):
            if can_convert(a, ty) and can_convert(b, ty):
                return ty
        self.rep.report("E3006", e.span, op="?:", left=str(a), right=str(b))
        return ERROR

    def expr_Assign(self, e: A.Assign, expected: Type | None) -> Type:
        target = e.target
        if target.__class__ is _NAME:  # (check_lvalue of a name, inlined)
            tt = self.check_expr(target, None)
            sym = target.sym
            if sym is not None:
                if not sym.writable and not self.writable_global(sym, target.span):
                    self.rep.report("E3010", target.span, name=sym.name)
                if sym.kind == "global" and self.ctx.shader is not None:  # note_global
                    self.ctx.shader.globals_written.add(sym.name)
        else:
            tt = self.check_lvalue(target)
        # (t == ERROR is t.base == "<error>" and t.array is None: Type's __eq__ uncalled)
        tt_error = tt.base == "<error>" and tt.array is None
        value = e.value
        vt = self.check_expr(value, None if tt_error else tt)
        e.varying = value.varying or target.varying
        if tt_error or (vt.base == "<error>" and vt.array is None):
            return tt
        if e.op != "=":
            res = binary_result(e.op[0], tt, vt)
            if res is None:
                self.rep.report("E3006", e.span, op=e.op, left=str(tt), right=str(vt))
                return ERROR
            vt = res
        if vt is not tt:  # (require_convertible's first test)
            self.require_convertible(value, vt, tt)
        if target.__class__ is not _NAME or (target.sym is not None
                                              and not target.sym.varying):
            self.check_uniform_store(target, value.varying)  # (a varying name: nothing)
        return tt

    def check_lvalue(self, target: A.Expr) -> Type:
        ty = self.check_expr(target, None)
        root = target
        while isinstance(root, A.Index | A.Arrow):
            root = root.base if isinstance(root, A.Index) else root.obj
        if isinstance(root, A.Name) and root.sym is not None:
            sym = root.sym
            if not sym.writable and not self.writable_global(sym, target.span):
                self.rep.report("E3010", target.span, name=sym.name)
            self.note_global(sym, write=True)
        elif not isinstance(root, A.Name):
            self.rep.report("E3010", target.span, name=_describe(target))
        return ty

    def check_uniform_store(self, target: A.Expr, value_varying: bool) -> None:
        root = target
        while isinstance(root, A.Index | A.Arrow):
            root = root.base if isinstance(root, A.Index) else root.obj
        sym = root.sym if isinstance(root, A.Name) else None
        if sym is None or sym.varying:
            return
        if value_varying or self.ctx.varying_control:
            if self.promote_store(sym, target.span):
                return
            help = None
            if not value_varying:
                help = "the assignment sits under varying control flow (a condition that " \
                       "differs between points); declare '{name}' varying"
            self.rep.report("E3009", target.span, help=help, name=sym.name)

    def expr_Tuple(self, e: A.Tuple, expected: Type | None) -> Type:
        varying = False
        for item in e.items:  # (expect_type, inlined)
            got = self.check_expr(item, FLOAT)
            if got is not FLOAT:
                self.require_convertible(item, got, FLOAT)
            varying = varying or item.varying
        e.varying = varying
        n = len(e.items)
        if n == 16:
            return MATRIX
        if n == 3:
            if expected is not None and expected.is_triple:
                return expected
            return POINT
        self.rep.report("E3023", e.span, type="a tuple", expected="3 or 16", got=n)
        return ERROR

    def expr_ArrayLit(self, e: A.ArrayLit, expected: Type | None) -> Type:
        elem = expected.element if expected is not None and expected.is_array else None
        tys = [self.check_expr(i, elem) for i in e.items]
        e.varying = any(i.varying for i in e.items)
        if elem is None:
            elem = tys[0] if tys else FLOAT
        for item, ty in zip(e.items, tys, strict=True):
            self.require_convertible(item, ty, elem)
        return elem.array_of(len(e.items))

    def expr_Cast(self, e: A.Cast, expected: Type | None) -> Type:
        target = BY_NAME.get(e.type_name) or Type(e.type_name)  # (shared: see types.py)
        if e.space is not None:
            self.check_expr(e.space, STRING)
            self.check_space(e.space, target)
        op = e.operand
        got = self.check_expr(op, target)
        e.varying = op.varying or (e.space is not None and e.space.varying)
        if got is target:  # (what the tests below answer for it, without __eq__)
            return target
        if got == ERROR:
            return target
        if got == target or can_convert(got, target):
            return target
        if target.is_pointlike and got.is_pointlike:
            return target
        if self.color_pointlike_cast(got, target, e.span):
            return target
        self.rep.report("E3005", op.span, src=str(got), dst=str(target))
        return target

    def check_space(self, space: A.Expr, target: Type) -> None:
        if not isinstance(space, A.StringLit):
            return
        if target.base == "color":
            known = COLOR_SPACES
        elif target.is_pointlike or target.base == "matrix":
            known = POINT_SPACES
        else:
            self.rep.report("E3020", space.span, space=space.value, type=str(target),
                            known="none (only triples and matrices take a space)")
            return
        if space.value in known or self.eye_space(space, target):
            return
        if target.base != "color":  # a named coordinate system (RiCoordinateSystem)
            self.named_space(space)
            return
        self.rep.report("E3020", space.span, space=space.value, type=str(target),
                        known=", ".join(known))

    def expr_Index(self, e: A.Index, expected: Type | None) -> Type:
        bt = self.check_expr(e.base, None)
        self.expect_type(e.index, FLOAT)
        e.varying = e.base.varying or e.index.varying
        return self.index_result(e, bt)

    def index_result(self, e: A.Index, bt: Type) -> Type:
        if bt == ERROR:
            return ERROR
        if bt.is_array:
            return bt.element
        if bt.is_triple:
            return FLOAT
        self.rep.report("E3017", e.span, type=str(bt))
        return ERROR

    def expr_Arrow(self, e: A.Arrow, expected: Type | None) -> Type:
        ot = self.check_expr(e.obj, None)
        arg_types = [self.check_expr(arg, None) for arg in e.args or ()]
        e.varying = True
        if ot == ERROR:
            return ERROR
        if ot.base == "shader" and not ot.is_array:
            return self.coshader_access(e, arg_types, expected)  # sema/coshaders.py
        struct = self.structs.get(ot.base)
        if struct is not None and e.args is None and not ot.is_array:
            for group in struct.fields:
                for d in group.declarators:
                    if d.name == e.member:
                        e.varying = e.obj.varying
                        return Type(group.type.base, d.array)
        self.rep.report("E3018", e.span, type=str(ot), member=e.member)
        return ERROR


def _describe(e: A.Expr) -> str:
    return type(e).__name__.lower()
