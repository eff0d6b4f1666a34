"""Semantic analysis of calls: overload resolution by argument types AND by the type the
context expects (RSL picks ``noise``'s return type that way), output arguments, texture
channel selection, and the call graph that ``typecheck.ShaderInfo`` summarises. User
functions come before built-ins, so a shader may redefine ``diffuse`` as the seed does.
A mixin of ``typecheck.Checker``: it uses the checker's scopes, context and reporter.
"""

from __future__ import annotations

from ..syntax import ast as A
from . import builtins as B
from .scopes import FunctionSym, suggest
from .types import ERROR, FLOAT, STRING, Type, can_convert, conversion_cost


class CallsMixin:
    def expr_Call(self, e: A.Call, expected: Type | None) -> Type:
        # (no scope walk for a name no user function has: ``function_names``)
        user = self.scope.lookup_functions(e.name) if e.name in self.function_names else []
        sigs = B.signatures(e.name)
        if not user and not sigs:
            var = self.scope.lookup(e.name)
            if var is not None:
                self.rep.report("E3019", e.name_span or e.span, name=e.name)
            else:
                names = set(B.all_names()) | {f.name for f in self.functions}
                guess = suggest(e.name, names)
                help = f"did you mean '{guess}'?" if guess else None
                self.rep.report("E3003", e.name_span or e.span, help=help, name=e.name)
            for arg in e.args:
                self.check_expr(arg, None)
            return ERROR
        args = e.args
        if args and isinstance(args[0], A.Index) and _takes_channel(e.name):
            arg_types = [self.check_arg(a, e.name, i) for i, a in enumerate(args)]
        else:  # (check_arg's own answer then: each argument's check_expr)
            arg_types = []
            for a in args:
                arg_types.append(self.check_expr(a, None))
        choice = None
        if not user and e.name not in self.lenient_call_names:
            # (choose's remembered answer, looked up here: lenient.py's choose has
            # nothing to add for these names)
            choice = _BUILTIN_CHOICE.get(_choice_key(e.name, arg_types, expected))
        if choice is None:
            choice = self.choose(e, user, sigs, arg_types, expected)
            if choice is None:
                return ERROR
        if isinstance(choice, FunctionSym):
            ty = self.apply_call(e, choice, arg_types)
        else:
            ty = self.apply_builtin(e, choice)
        if e.name in self.after_call_names:  # (getshader()... : coshaders.py)
            self.after_call(e)
        return ty

    def check_arg(self, arg: A.Expr, fname: str, index: int) -> Type:
        if index == 0 and isinstance(arg, A.Index) and _takes_channel(fname):
            # texture("name"[channel], ...): channel selection, RISpec 3.2 section 15.7;
            # on an array of names (`names[1]`) the brackets index the array
            bt = self.check_expr(arg.base, None)
            if bt != STRING:
                self.expect_type(arg.index, FLOAT)
                arg.varying = arg.base.varying or arg.index.varying
                arg.ty = self.index_result(arg, bt)
                return arg.ty
            self.expect_type(arg.index, FLOAT)
            arg.ty, arg.varying = STRING, arg.base.varying
            return STRING
        return self.check_expr(arg, None)

    def choose(self, e: A.Call, user: list[FunctionSym], sigs: list, arg_types: list[Type],
               expected: Type | None):
        """The callee that fits best, by argument types and then by ``expected``; None
        after E3004. A built-in's choice depends on nothing else: it is remembered
        (``_BUILTIN_CHOICE``), as the same calls recur in every shader."""
        if user:
            return self._choose(e, user, sigs, arg_types, expected)
        key = _choice_key(e.name, arg_types, expected)
        best = _BUILTIN_CHOICE.get(key)
        if best is None:
            best = self._choose(e, user, sigs, arg_types, expected)
            if best is not None:  # (none: reported, and reported again next time)
                _BUILTIN_CHOICE[key] = best
        return best

    def _choose(self, e: A.Call, user: list[FunctionSym], sigs: list, arg_types: list[Type],
                expected: Type | None):
        best = None
        best_cost: tuple[int, int, int, int] | None = None
        for order, cand in enumerate([*user, *sigs]):
            params, variadic, ret = _shape(cand)
            # a built-in that changes an array's length takes only a resizable array
            any_length = isinstance(cand, FunctionSym) or not cand.resizes
            cost = _match_cost(params, variadic, arg_types, any_length)
            if cost is None:
                continue
            ret_pen = 0
            # (expected is None or ret == expected; shared types: `is` settles most)
            same = expected is None or ret is expected or ret == expected
            if not same:
                ret_pen = 0 if ret is not None and can_convert(ret, expected) else 1
                if ret is not None and ret.base in ("float",) and expected.is_triple:
                    ret_pen = 1
            # among equally good candidates the one returning exactly the expected type
            # wins (`vector v = noise(s, t)` is the vector noise, not the point one)
            exact = 0 if same else 1
            key = (ret_pen, cost, exact, order)
            if best_cost is None or key < best_cost:
                best, best_cost = cand, key
        if best is None:
            if ERROR not in arg_types:
                cands = "; ".join(_signature_text(c) for c in [*user, *sigs][:6])
                args = ", ".join(str(t) for t in arg_types)
                self.rep.report("E3004", e.name_span or e.span, name=e.name, args=args,
                                candidates=cands)
            return None
        return best

    def apply_call(self, e: A.Call, choice: FunctionSym, arg_types: list[Type]) -> Type:
        """A call of user function ``choice`` (a built-in's: ``apply_builtin``)."""
        e.target = choice
        args = e.args
        any_varying = any(a.varying for a in args)
        self.note_user_call(choice)
        detail = choice.node.return_type.detail
        if detail == "uniform":
            e.varying = any_varying
        else:
            e.varying = (detail == "varying" or any_varying or choice.uses_lights
                         or choice.varying_result)
        for formal, arg in zip(choice.params, args, strict=False):
            if not formal.output and not formal.varying and arg.varying:
                # a varying value flowing into a `uniform` formal
                self.rep.report("E3009", arg.span, name=formal.name)
        # what flows back through an output formal is varying unless it is uniform
        for i, (formal, arg) in enumerate(zip(choice.params, args, strict=False)):
            if formal.output:
                self.check_output_arg(e, arg, i, formal.varying)
        return choice.ret

    def apply_builtin(self, e: A.Call, sig: B.Signature) -> Type:
        """``apply_call`` of a built-in, with ``note_builtin_call`` and
        ``possible_kinds`` inlined (a call of the commonest kind costs fewer calls)."""
        e.target = sig
        ctx = self.ctx
        fn = ctx.function
        contexts = sig.contexts
        if contexts is not None:
            kinds = self.file_kinds if ctx.shader is None and fn is not None else (ctx.kind,)
            if not _runs_in(kinds, contexts):
                self.rep.report("E3021", e.name_span or e.span, construct=sig.name,
                                where=", ".join(contexts) + " shaders")
        if fn is not None:
            fn.calls.add(sig.name)
            if sig.varying == "varying":
                fn.varying_result = True
            if sig.needs_lights:
                fn.uses_lights = True
        elif ctx.shader is not None:
            ctx.shader.calls.add(sig.name)
            if sig.needs_lights:
                ctx.shader.uses_lights = True
        args = e.args
        varying = sig.varying == "varying"
        if not varying and sig.varying == "args":
            for a in args:
                if a.varying:
                    varying = True
                    break
        e.varying = varying
        for i, (param, arg) in enumerate(zip(sig.params, args, strict=False)):
            if param.output:
                self.check_output_arg(e, arg, i, varying)
        return sig.ret

    def check_output_arg(self, e: A.Call, arg: A.Expr, index: int, varying: bool) -> None:
        root = arg
        while isinstance(root, A.Index) or (isinstance(root, A.Arrow) and root.args is None):
            root = root.base if isinstance(root, A.Index) else root.obj
        if not isinstance(root, A.Name) or root.sym is None:
            self.rep.report("E3016", arg.span, index=index + 1, name=e.name)
            return
        if not root.sym.writable:
            self.rep.report("E3010", arg.span, name=root.sym.name)
            return
        self.note_global(root.sym, write=True)
        self.check_uniform_store(arg, varying)

    def note_user_call(self, fn: FunctionSym) -> None:
        if self.ctx.function is not None:
            if fn not in self.ctx.function.callees:
                self.ctx.function.callees.append(fn)
            if fn.varying_result:
                self.ctx.function.varying_result = True
        elif self.ctx.shader is not None and fn not in self.ctx.shader.functions:
            self.ctx.shader.functions.append(fn)



#: ``_choice_key(name, argument types, expected type)`` -> the built-in signature chosen
_BUILTIN_CHOICE: dict[tuple, object] = {}


def _choice_key(name: str, arg_types: list[Type], expected: Type | None) -> tuple:
    """(name, expected, argument types...), each type as its base name where it is a
    scalar (a ``str`` hashes without a Python call; no ``str`` equals a Type, so the key
    still tells every two lists of types apart), else as itself (an array)."""
    key = [name, expected if expected is None or expected.array is not None
           else expected.base]
    for t in arg_types:
        key.append(t.base if t.array is None else t)
    return tuple(key)


def _runs_in(kinds: set[str], contexts: tuple[str, ...]) -> bool:
    """``kinds & set(contexts)`` is not empty (without making the set)."""
    for kind in kinds:
        if kind in contexts:
            return True
    return False


def _takes_channel(name: str) -> bool:
    """Whether built-in ``name`` takes ``"file"[channel]`` as its first argument."""
    return any(sig.channel for sig in B.overloads(name))


def _shape(cand) -> tuple[list[tuple[Type, bool]], bool, Type]:
    """(params as (type, is_output), variadic, return type) of a user or builtin callee."""
    if isinstance(cand, FunctionSym):
        return [(p.type, p.output) for p in cand.params], False, cand.ret
    return [(p.type, p.output) for p in cand.params], cand.variadic, cand.ret


def _match_cost(params, variadic: bool, arg_types: list[Type], any_length: bool) -> int | None:
    """The cost of passing ``arg_types``; None when they do not fit.

    An output argument must have the parameter's type (point/vector/normal aside), except
    that an array of any length fits an output ``T[]`` (``attribute()``,
    ``textureinfo()`` fill a fixed-size array), unless ``any_length`` is False: the
    resizing built-ins (``push``, ``resize``...) need a resizable array."""
    if len(arg_types) < len(params) or (len(arg_types) > len(params) and not variadic):
        return None
    if variadic == "pairs":  # trailing "name", value pairs: an even count, names strings
        extra = arg_types[len(params):]
        if len(extra) % 2 or any(t != ERROR and t.base != "string" for t in extra[::2]):
            return None
    cost = 0
    for (pty, out), aty in zip(params, arg_types, strict=False):
        if aty.base == "<error>" and aty.array is None:  # aty == ERROR (no __eq__ call)
            continue
        if out:
            if aty == pty:
                c = 0
            elif aty.is_pointlike and pty.is_pointlike:
                c = 1
            elif (any_length and pty.array == 0 and aty.is_array and aty.base == pty.base):
                c = 3
            else:
                c = None
        else:
            c = conversion_cost(aty, pty)
        if c is None:
            return None
        cost += c
    return cost


def _signature_text(cand) -> str:
    params, variadic, ret = _shape(cand)
    name = cand.name
    parts = [("output " if o else "") + str(t) for t, o in params]
    if variadic == "pairs":  # getlights("category", c), texture(..., "blur", b)
        parts.append('..."name", value')
    elif variadic:
        parts.append("...")
    return f"{ret} {name}({', '.join(parts)})"
