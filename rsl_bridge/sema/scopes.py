"""Symbols and lexical scopes.

A ``Symbol`` is one declared thing: a shader parameter, a local, a function formal, a
global variable of the shader type, a class member, a user function or a constant. Scopes
nest as RSL blocks do (C rules); a function's scope does not see the enclosing shader's
locals except through ``extern`` (RISpec 3.2 section 11.4).
"""

from __future__ import annotations

from typing import Any

from ..records import field, node
from ..source import Span
from .types import Type


@node(eq=False)
class Symbol:
    name: str
    kind: str  # "param" | "local" | "formal" | "global" | "member" | "function" | "constant"
    type: Type
    varying: bool = True
    output: bool = False
    writable: bool = True
    span: Span | None = None
    node: Any = None  # the declaring AST node (Declarator, FunctionDef, ...)
    only_in: str | None = None  # globals such as L, Cl: "illuminance" | "illuminate"
    extern: bool = False
    default: Any = None  # a parameter's default expression
    owner: Any = None  # the function or shader that declares it
    uid: int = 0  # unique across the program: lowering names clashing symbols apart


@node(eq=False)
class FunctionSym:
    """A user function (possibly one of several overloads of a name)."""

    name: str
    node: Any  # ast.FunctionDef
    ret: Type
    params: list[Symbol] = field(default_factory=list)
    # filled while checking: builtins and user functions it calls, globals it reads
    calls: set[str] = field(default_factory=set)
    callees: list[FunctionSym] = field(default_factory=list)
    uses_lights: bool = False
    # the body reads varying state that is not its own (globals, externs, members) or
    # calls an always-varying built-in: its result is varying even for uniform arguments
    varying_result: bool = False


_NO_FUNCTIONS: dict[str, list[FunctionSym]] = {}  # (shared, never changed: see below)


class Scope:
    __slots__ = ("parent", "kind", "names", "functions", "lazy", "lazy_base")

    def __init__(self, parent: Scope | None = None, kind: str = "block") -> None:
        self.parent = parent
        self.kind = kind  # "global" | "shader" | "function" | "block"
        self.names: dict[str, Symbol] = {}
        # the user functions declared here: a shared empty dict until the first is
        # (most scopes are blocks that declare none)
        self.functions: dict[str, list[FunctionSym]] = _NO_FUNCTIONS
        # symbols declared but made on first use: name -> (their attributes, uid less
        # ``lazy_base``). A shader's ~30 globals are declared so (``declare_globals``:
        # one dict per shader kind, shared, never changed) and only the few it uses are
        # made; a name made is in ``names``, which every lookup reads first.
        self.lazy: dict[str, tuple[dict[str, Any], int]] | None = None
        self.lazy_base = 0

    def declare_lazy_all(self, lazy: dict[str, tuple[dict[str, Any], int]],
                         base: int) -> None:
        """Declare, in a new scope, a Symbol per entry of ``lazy`` (its fields but the
        uid, and the uid less ``base``), each made the first time it is looked up.
        ``lazy`` is kept (not copied): the caller never changes it."""
        assert self.lazy is None and not self.names
        self.lazy, self.lazy_base = lazy, base

    def declare_lazy(self, name: str, attrs: dict[str, Any], uid: int) -> None:
        """Declare a Symbol of ``attrs`` (all its fields but ``uid``) and ``uid``, made
        the first time it is looked up; a name already declared here stays."""
        base, self.lazy_base = self.lazy_base, 0  # (a shared dict is copied first)
        self.lazy = {n: (a, k + base) for n, (a, k) in (self.lazy or {}).items()}
        if name not in self.names:
            self.lazy.setdefault(name, (attrs, uid))

    def _make_lazy(self, name: str) -> Symbol | None:
        """The lazily declared symbol ``name``, made now (None when there is none)."""
        entry = self.lazy.get(name) if self.lazy else None
        if entry is None or name in self.names:
            return None
        sym = object.__new__(Symbol)  # Symbol's fields without its __init__ (all given)
        fields = sym.__dict__
        fields.update(entry[0])
        fields["uid"] = entry[1] + self.lazy_base
        self.names[name] = sym
        return sym

    def declare(self, sym: Symbol) -> Symbol | None:
        """Declare ``sym``; returns the clashing symbol of this scope, if any."""
        old = self.names.get(sym.name)
        if old is None and self.lazy:
            old = self._make_lazy(sym.name)
        if old is not None:
            return old
        self.names[sym.name] = sym
        return None

    def declare_function(self, fn: FunctionSym) -> None:
        if self.functions is _NO_FUNCTIONS:
            self.functions = {}
        self.functions.setdefault(fn.name, []).append(fn)

    def lookup(self, name: str, stop_at_function: bool = False) -> Symbol | None:
        """Find a variable; with ``stop_at_function`` the search ends at the nearest
        function scope (globals are then reached only through ``extern``)."""
        scope: Scope | None = self
        while scope is not None:
            sym = scope.names.get(name)
            if sym is not None:
                return sym
            if scope.lazy:
                sym = scope._make_lazy(name)
                if sym is not None:
                    return sym
            if stop_at_function and scope.kind == "function":
                return None
            scope = scope.parent
        return None

    def function_scope(self) -> Scope:
        """The nearest enclosing function scope (this scope when there is none)."""
        scope: Scope | None = self
        while scope is not None:
            if scope.kind == "function":
                return scope
            scope = scope.parent
        return self

    def lookup_functions(self, name: str) -> list[FunctionSym]:
        found: list[FunctionSym] = []
        scope: Scope | None = self
        while scope is not None:
            found.extend(scope.functions.get(name, ()))
            scope = scope.parent
        return found

    def visible_names(self) -> set[str]:
        out: set[str] = set()
        scope: Scope | None = self
        while scope is not None:
            out.update(scope.names)
            if scope.lazy:
                out.update(scope.lazy)
            scope = scope.parent
        return out


def edit_distance(a: str, b: str) -> int:
    """Levenshtein distance, counting look-alike characters (1/l, 0/O) as half."""
    confusable = {("1", "l"), ("l", "1"), ("0", "O"), ("O", "0"), ("1", "I"), ("I", "1")}
    prev = list(range(len(b) + 1))
    for i, ca in enumerate(a, 1):
        cur = [i]
        for j, cb in enumerate(b, 1):
            sub = 0 if ca == cb else (0.5 if (ca, cb) in confusable else 1)
            cur.append(min(prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + sub))
        prev = cur
    return prev[-1]  # type: ignore[return-value]


def suggest(name: str, candidates: set[str]) -> str | None:
    """The closest candidate name, if one is close enough to be a likely typo."""
    best: tuple[float, str] | None = None
    limit = max(1, len(name) // 3)
    for cand in candidates:
        if cand == name or abs(len(cand) - len(name)) > limit:
            continue
        d = edit_distance(name, cand)
        if d <= limit and (best is None or (d, cand) < best):
            best = (d, cand)
    return best[1] if best else None
