"""Walks over the IR: statements, expressions, and the facts read off them.

The one place that knows the shape of every ``ir.nodes`` class; lowering, both back ends
and the analyses iterate the IR only through these functions, so a new node class is
added here once (docs/design.md).

- :func:`walk_stmts`: a statement and every statement nested in it, in source order.
- :func:`exprs_of`: the root expressions a statement holds (not those of nested ones).
- :func:`children`, :func:`walk_expr`: sub-expressions, and an expression with all of
  its sub-expressions.
- :func:`expressions`: every expression of a block (its nested statements too), in one
  list: what an analysis that reads every node iterates.
- :func:`calls_in`: every built-in ``Call`` of a block (not of the functions it calls);
  :func:`replace_calls` replaces some of them in place.
- :func:`copy_tree`: a statement or expression copied, node by node (its Vars once each).
- :func:`assigned_vars`, :func:`captured_vars`, :func:`root_var`,
  :func:`has_return`: facts the writer and the evaluator need.
- :func:`facts`: what several analyses ask of a body (the names of its built-in calls,
  the named spaces it uses), read off in one walk and kept on the body's ``Block`` until
  it changes: whatever rewrites a body in place (:func:`replace_calls`,
  ``coordsys.map_lightsource``) calls :func:`forget_facts` on it. A copy
  (:func:`copy_tree`) keeps the facts of what it copies: they are the same.
  :func:`plain_body`, :func:`plain_params`: a shader body (its parameter defaults) that
  lowering saw has neither, without a walk.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator

from ..records import record
from ..sema.lenient import SPACE_CALLS, STANDARD_SPACES
from ..sema.types import Type
from . import nodes as N


def root_var(e: N.Expr) -> N.Var | None:
    while isinstance(e, N.Index):
        e = e.base
    return e.var if isinstance(e, N.Ref) else None


# statements with a body (a tuple made once: ``A | B`` in the loop made a union each time)
_BODIED = (N.Loop, N.Illuminance, N.Illuminate, N.Solar)
_CALLS = (N.Call, N.CallUser)


# statements that hold no statement: walk_stmts yields them and goes on (exact types, so
# the common case skips the isinstance tests below)
_LEAVES = frozenset((N.Assign, N.Declare, N.Eval, N.Return, N.Break, N.Continue))


def walk_stmts(b: N.Stmt | None):
    if b is None:
        return
    stack: list[N.Stmt] = [b]
    pop, push, leaves = stack.pop, stack.append, _LEAVES
    while stack:
        s = pop()
        yield s
        if type(s) in leaves:
            continue
        if isinstance(s, N.Block):
            stack.extend(reversed(s.stmts))
        elif isinstance(s, N.If):
            push(s.then)
            if s.other is not None:
                push(s.other)
        elif isinstance(s, N.Gather):
            if s.other is not None:
                push(s.other)
            push(s.body)
        elif isinstance(s, _BODIED):
            push(s.body)
            sb = s.step_block if isinstance(s, N.Loop) else None
            if sb is not None:
                push(sb)


def _exprs_chain(s: N.Stmt) -> list[N.Expr | None]:
    if isinstance(s, N.Declare):
        return [s.init]
    if isinstance(s, N.Assign):
        return [s.target, s.value]
    if isinstance(s, N.Eval):
        return [s.expr]
    if isinstance(s, N.If):
        return [s.cond]
    if isinstance(s, N.Loop):
        return [s.cond, s.step]
    if isinstance(s, N.Return):
        return [s.value]
    if isinstance(s, N.Illuminance):
        return [s.category, s.position, s.axis, s.angle]
    if isinstance(s, N.Illuminate):
        return [s.position, s.axis, s.angle]
    if isinstance(s, N.Solar):
        return [s.axis, s.angle]
    if isinstance(s, N.Gather):
        return [s.position, s.direction, s.angle, s.samples, s.maxdist,
                *(target for _, target in s.outputs)]
    if isinstance(s, N.RunLight):
        return [s.L, s.Cl]
    return []


# the common statements by exact type (others go through the isinstance chain)
_EXPRS_OF: dict[type, Callable[[N.Stmt], list]] = {
    N.Block: lambda s: [],
    N.Declare: lambda s: [s.init] if s.init is not None else [],
    N.Assign: lambda s: [e for e in (s.target, s.value) if e is not None],
    N.Eval: lambda s: [s.expr] if s.expr is not None else [],
    N.If: lambda s: [s.cond] if s.cond is not None else [],
}


def exprs_of(s: N.Stmt) -> list[N.Expr]:
    fast = _EXPRS_OF.get(type(s))
    if fast is not None:
        return fast(s)
    return [e for e in _exprs_chain(s) if e is not None]


_SUB_FIELDS = ("value", "left", "right", "cond", "then", "other", "space", "base", "index",
               "channel")
_LIST_FIELDS = ("items", "args")
# an expression class -> the names of _SUB_FIELDS and _LIST_FIELDS it has (looked up once)
_FIELDS: dict[type, tuple[tuple[str, ...], tuple[str, ...]]] = {}


def _fields(cls: type) -> tuple[tuple[str, ...], tuple[str, ...]]:
    got = _FIELDS.get(cls)
    if got is None:
        declared = getattr(cls, "__record_fields__", None)  # records.record

        def has(name: str) -> bool:
            return declared is None or name in declared or hasattr(cls, name)

        got = (tuple(filter(has, _SUB_FIELDS)), tuple(filter(has, _LIST_FIELDS)))
        if cls is N.Const:  # its value is a literal, never an expression
            got = ((), ())
        _FIELDS[cls] = got
    return got


def children(e: N.Expr) -> list[N.Expr]:
    """The sub-expressions of an IR expression, in field order."""
    out: list[N.Expr] = []
    subs, lists = _fields(type(e))
    expr = N.Expr
    for name in subs:
        sub = getattr(e, name, None)
        if isinstance(sub, expr):
            out.append(sub)
    for name in lists:
        items = getattr(e, name, None)
        if isinstance(items, list):
            out.extend(s for s in items if isinstance(s, expr))
    return out


def walk_expr(e: N.Expr):
    """``e`` and every sub-expression, depth first, the last child's subtree first (the
    order of pushing each node's :func:`children` on a stack; ``children`` inlined: this
    loop runs over every node of every analysis)."""
    stack = [e]
    pop, push = stack.pop, stack.append
    expr, known = N.Expr, _FIELDS
    while stack:
        x = pop()
        yield x
        got = known.get(type(x))
        subs, lists = got if got is not None else _fields(type(x))
        for name in subs:
            sub = getattr(x, name, None)
            if isinstance(sub, expr):
                push(sub)
        for name in lists:
            items = getattr(x, name, None)
            if isinstance(items, list):
                for s in items:
                    if isinstance(s, expr):
                        push(s)


def expressions(body: N.Stmt | None) -> list[N.Expr]:
    """Every expression of ``body`` in one list: for each statement of
    :func:`walk_stmts`, each root of :func:`exprs_of` and all of its sub-expressions in
    :func:`walk_expr`'s order. One stack holds both: a statement pushes its nested
    statements as :func:`walk_stmts` does, then its roots above them, so that they and
    their sub-expressions come first (the analyses that read every node use this)."""
    out: list[N.Expr] = []
    if body is None:
        return out
    stack: list[N.Stmt | N.Expr] = [body]
    pop, push, extend, add = stack.pop, stack.append, stack.extend, out.append
    expr, known, leaves = N.Expr, _FIELDS, _LEAVES
    while stack:
        x = pop()
        if isinstance(x, expr):
            add(x)
            # walk_expr's child pushing, inlined again (as there): a helper would be one
            # more Python call on every node of every analysis
            got = known.get(type(x))
            subs, lists = got if got is not None else _fields(type(x))
            for name in subs:
                sub = getattr(x, name, None)
                if isinstance(sub, expr):
                    push(sub)
            for name in lists:
                items = getattr(x, name, None)
                if isinstance(items, list):
                    for i in items:
                        if isinstance(i, expr):
                            push(i)
            continue
        if type(x) not in leaves:
            _push_nested(x, stack)
        roots = exprs_of(x)
        if roots:
            extend(reversed(roots))
    return out


def _push_nested(s: N.Stmt, stack: list) -> None:
    """Push the statements nested in ``s`` as :func:`walk_stmts` does."""
    if isinstance(s, N.Block):
        stack.extend(reversed(s.stmts))
    elif isinstance(s, N.If):
        stack.append(s.then)
        if s.other is not None:
            stack.append(s.other)
    elif isinstance(s, N.Gather):
        if s.other is not None:
            stack.append(s.other)
        stack.append(s.body)
    elif isinstance(s, _BODIED):
        stack.append(s.body)
        sb = s.step_block if isinstance(s, N.Loop) else None
        if sb is not None:
            stack.append(sb)


def assigned_vars(body: N.Block) -> set[int]:
    """ids of the Vars a block assigns: targets of assignments and call arguments (which
    may be outputs)."""
    return assigned_in(walk_stmts(body))


def assigned_in(stmts: Iterable[N.Stmt]) -> set[int]:
    """:func:`assigned_vars` of the statements ``stmts`` (a body's ``walk_stmts``, walked
    already by the caller)."""
    out: set[int] = set()
    for st in stmts:
        for t in _targets(st):
            root = root_var(t)
            if root is not None:
                out.add(id(root))
    return out


def captured_vars(fn: N.Function, _seen: frozenset[int] = frozenset(),
                  memo: dict[int, list[tuple[N.Var, bool]]] | None = None
                  ) -> list[tuple[N.Var, bool]]:
    """The variables a function reads or writes without declaring them: class parameters
    and members read by a method, an enclosing function's variables reached through
    ``extern``, and those of the functions it calls. OSL functions see none of them, so
    the writer passes each one in (``written`` ones as outputs). Globals are not counted
    (they travel in RslGlobals). ``memo`` (id of a function -> its result) keeps the
    answers of one writer's calls (the IR does not change while it is written); where
    the call graph below ``fn`` has no cycle (lowering refuses recursion, E4006) the
    callees' answers come from it too: with no cycle, ``_seen`` never skips a callee."""
    if memo is not None and not _seen:
        got = memo.get(id(fn))
        if got is None:
            sub = memo if _acyclic(fn) else None
            got = memo[id(fn)] = _captured(fn, frozenset(), sub)
        return got
    return _captured(fn, _seen, None)


def _acyclic(fn: N.Function) -> bool:
    """Whether no function reachable from ``fn`` through ``callees`` reaches itself."""
    state: dict[int, int] = {}  # 1 = on the path, 2 = done
    stack: list[tuple[N.Function, int]] = [(fn, 0)]
    while stack:
        f, k = stack.pop()
        if k == 0:
            if state.get(id(f)) == 1:
                return False
            if state.get(id(f)) == 2:
                continue
            state[id(f)] = 1
        if k < len(f.callees):
            stack.append((f, k + 1))
            c = f.callees[k]
            if state.get(id(c)) == 1:
                return False
            if state.get(id(c)) != 2:
                stack.append((c, 0))
        else:
            state[id(f)] = 2
    return True


def _captured(fn: N.Function, _seen: frozenset[int],
              memo: dict[int, list[tuple[N.Var, bool]]] | None) -> list[tuple[N.Var, bool]]:
    own, written, refs = _own_written_refs(fn.body)
    own |= {id(p) for p in fn.params}
    found: dict[int, tuple[N.Var, bool]] = {}
    for var in refs:
        if var.kind != "global" and id(var) not in own:
            old = found.get(id(var), (var, False))[1]
            found[id(var)] = (var, old or id(var) in written)
    for callee in fn.callees:
        if id(callee) in _seen:
            continue
        for var, w in captured_vars(callee, memo=memo) if memo is not None else \
                captured_vars(callee, _seen | {id(fn)}):
            if id(var) not in own:
                old = found.get(id(var), (var, False))[1]
                found[id(var)] = (var, old or w)
    return sorted(found.values(), key=lambda vw: (vw[0].name, vw[0].uid))


def _own_written_refs(body: N.Block) -> tuple[set[int], set[int], list[N.Var]]:
    """In one walk of ``body``: the ids of the Vars it declares, those it assigns
    (:func:`assigned_vars`), and the Var of each Ref, in walk order."""
    own: set[int] = set()
    written: set[int] = set()
    ref = N.Ref
    for st in walk_stmts(body):
        if isinstance(st, N.Declare):
            own.add(id(st.var))
        for t in _targets(st):
            root = root_var(t)
            if root is not None:
                written.add(id(root))
    refs = [x.var for x in expressions(body) if type(x) is ref]
    return own, written, refs


def _targets(st: N.Stmt) -> list[N.Expr]:
    """The lvalues a statement may assign (targets, call arguments, gather outputs)."""
    if isinstance(st, N.Assign):
        return [st.target]
    if isinstance(st, N.Eval) and isinstance(st.expr, _CALLS):
        return st.expr.args
    if isinstance(st, N.Gather):
        return [target for _, target in st.outputs]
    if isinstance(st, N.RunLight):
        return [st.L, st.Cl]
    return []


def calls_in(body: N.Block | None) -> Iterator[N.Call]:
    """The built-in calls of ``body`` (its own statements, not its callees')."""
    call = N.Call
    for x in expressions(body):
        if isinstance(x, call):
            yield x


@record(frozen=True)
class Facts:
    """What :func:`facts` reads off a body: the names of its built-in ``Call``s (its own
    statements', not its callees'), and the named spaces it uses (``coordsys``: a string
    constant, not a standard space, in a space position), each once, in the order of
    :func:`expressions`."""

    calls: frozenset[str]
    spaces: tuple[str, ...]


_NO_FACTS = Facts(frozenset(), ())


def facts(body: N.Block | None) -> Facts:
    """The :class:`Facts` of ``body``: kept on it from the first walk (see the module
    docstring), so the analyses of one translation walk it once."""
    if body is None:
        return _NO_FACTS
    got = body.facts
    if got is None:
        got = body.facts = read_facts(body)
    return got


def read_facts(body: N.Block | None) -> Facts:
    """The :class:`Facts` of ``body`` from a walk now (what :func:`facts` keeps)."""
    calls: set[str] = set()
    spaces: dict[str, None] = {}
    call, space_to, const, standard = N.Call, N.SpaceTo, N.Const, STANDARD_SPACES
    for x in expressions(body):
        if isinstance(x, call):
            calls.add(x.name)
            if x.name not in SPACE_CALLS:
                continue
            found = [a for a in x.args if a.ty.base == "string"]
        elif isinstance(x, space_to):
            found = [x.space]
        else:
            continue
        for e in found:  # coordsys.space_name(e)
            if isinstance(e, const) and isinstance(e.value, str) and e.value not in standard:
                spaces.setdefault(e.value, None)
    return Facts(frozenset(calls), tuple(spaces))


def plain_body(sh: N.Shader) -> bool:
    """Whether ``sh``'s body is the one lowering vouched for (``Shader.plain_body``):
    then its :class:`Facts` hold no named space and no call of ``coordsys``'s space
    built-ins or ``passing``'s messages, unread. (Lowering makes every ``Call`` and
    ``SpaceTo`` of a shader's body; the passes after it add none to a body in place.)"""
    return sh.plain_body is not None and sh.plain_body is sh.body


def plain_params(sh: N.Shader) -> bool:
    """Whether ``sh``'s parameter list is the one lowering vouched for with its body
    (``Shader.plain_params``): no default of it names a space."""
    return sh.plain_params is not None and sh.plain_params is sh.params


def forget_facts(body: N.Block | None) -> None:
    """Drop the :class:`Facts` kept on ``body`` and on every block nested in it (a pass
    that changed it in place calls this)."""
    for st in walk_stmts(body):
        if isinstance(st, N.Block):
            st.facts = None


def has_return(body: N.Block) -> bool:
    """Whether ``body`` holds a ``return`` statement (at any depth)."""
    return any(isinstance(s, N.Return) for s in walk_stmts(body))


_STMT_EXPRS = ("init", "target", "value", "expr", "cond", "step", "category", "position",
               "axis", "angle")
_SUB_EXPRS = ("value", "left", "right", "cond", "then", "other", "space", "base", "index",
              "channel")


def replace_calls(body: N.Block,
                  new: Callable[[N.Call, N.Stmt], N.Expr | None]) -> None:
    """Replace, in place, each built-in ``Call`` of ``body`` (its own statements, not its
    callees') for which ``new(call, statement)`` gives an expression (None keeps it)."""
    st: N.Stmt = body

    def visit(e: N.Expr) -> N.Expr:
        if isinstance(e, N.Call):
            got = new(e, st)
            if got is not None:
                return got
        for name in _SUB_EXPRS:
            sub = getattr(e, name, None)
            if isinstance(sub, N.Expr):
                setattr(e, name, visit(sub))
        for name in ("items", "args"):
            subs = getattr(e, name, None)
            if isinstance(subs, list):
                subs[:] = [visit(x) if isinstance(x, N.Expr) else x for x in subs]
        return e

    for st in walk_stmts(body):  # (visit() reads st, the statement being walked)
        if not isinstance(st, N.Block):
            for name in _STMT_EXPRS:
                sub = getattr(st, name, None)
                if isinstance(sub, N.Expr):
                    setattr(st, name, visit(sub))
    forget_facts(body)


_NODES = (N.Expr, N.Stmt)
#: field values a copy shares as they are (immutable): names, lines, flags, types
_PLAIN = frozenset((str, int, float, bool, type(None), Type))


def copy_var(v: N.Var, copies: dict[int, N.Var]) -> N.Var:
    """``copies[id(v)]``, else a new Var like ``v`` (remembered there)."""
    got = copies.get(id(v))
    if got is None:
        got = copies[id(v)] = N.Var(v.name, v.ty, v.kind, v.varying, v.output, v.uid)
    return got


def copy_tree(x: N.Stmt | N.Expr, copies: dict[int, N.Var]) -> N.Stmt | N.Expr:
    """A copy of the statement or expression ``x``: every nested statement and expression
    new, each Var replaced by :func:`copy_var` (``copies`` holds those already decided:
    the caller's own Vars, for instance), other field values (types, names, a call's
    signature) shared. A Function reached (a user call) is not copied: TypeError."""
    new = object.__new__(type(x))
    fields = new.__dict__
    plain = _PLAIN
    for name, value in x.__dict__.items():
        fields[name] = value if type(value) in plain else _copy_value(value, copies)
    return new


def _copy_value(v: object, copies: dict[int, N.Var]) -> object:
    if isinstance(v, _NODES):
        return copy_tree(v, copies)
    if isinstance(v, N.Var):
        return copy_var(v, copies)
    if isinstance(v, list):
        return [_copy_value(i, copies) for i in v]
    if isinstance(v, tuple):  # a Gather's (name, lvalue) outputs; a constant's value
        return tuple(_copy_value(i, copies) for i in v)
    if isinstance(v, N.Function):
        raise TypeError(f"copy_tree reached the function {v.name}()")
    return v
