"""The checker's leniencies: constructs RenderMan's compilers accepted and our rules do not.

Policy (docs/compat.md has the table): the checker accepts every construct that at least
one of PRMan (3.x to 16), BMRT, Aqsis or Pixie accepted, and translates it with the meaning
those compilers gave it, reporting a W-code that says what was assumed. Constructs every
compiler rejected stay errors.

A mixin of ``typecheck.Checker`` (it uses the checker's scopes, context and reporter).
Decisions are made before lowering and recorded where later stages read them:
- a ``uniform`` local that receives a varying value (directly, under varying control
  flow or through an output argument) is varying: ``Symbol.varying`` is True from its
  declaration on. A store found after earlier uses were checked as uniform reruns the
  checker (``check_with_leniency``) with the decision known at the declaration, so every
  ``Expr.varying`` agrees with it; only the last run's diagnostics are kept;
- AST edits (an over-long array initialiser truncated, an assignment to a light's ``L``
  outside ``illuminate`` reduced to its value) are collected during a run and applied
  after the last one, so each run checks the same tree;
- built-in calls the table lacks a form for (``comp(P, 0)``, ``pow(color, float)``,
  ``mix(c1, c2, ct)``) resolve to a Signature derived from the table's own entry, with
  the argument types widened; the writer and the reference reach the same OSL helper or
  numpy kernel by name.
"""

from __future__ import annotations

from collections.abc import Callable

from ..diagnostics import Reporter
from ..records import field, node, replace
from ..source import Span
from ..syntax import ast as A
from . import builtins as B
from .calls import _choice_key
from .scopes import Symbol, suggest
from .types import COLOR, FLOAT, Type, conversion_cost

# built-ins whose colour form takes a point, vector or normal as well (W3006)
COMPONENT_CALLS = frozenset(("comp", "setcomp"))
# built-ins applied component by component to colours (W3007): name -> the argument
# positions that may be colours (the others stay as the table has them)
COLORWISE_CALLS: dict[str, tuple[int, ...]] = {"pow": (0, 1), "mix": (0, 1, 2)}
# built-ins whose string arguments name spaces ("eye" is the camera space, W3011)
SPACE_CALLS = frozenset(("transform", "vtransform", "ntransform"))
#: RSL's standard spaces (RISpec 3.2 section 15.1), OSL's "common", PRMan's "eye"; any
#: other constant name is a named coordinate system (rsl_bridge.ir.coordsys).
STANDARD_SPACES = frozenset(("current", "world", "common", "object", "shader", "camera",
                             "eye", "screen", "raster", "NDC"))
MAX_RUNS = 16  # each rerun makes at least one more variable varying


@node
class Leniency:
    """What one checker run decided, kept for the next run."""

    promoted: dict[int, Span] = field(default_factory=dict)  # id(Declarator) -> store


class LenientMixin:
    lenient: Leniency
    rerun: bool
    edits: list[Callable[[], None]]

    def init_leniency(self, lenient: Leniency | None) -> None:
        self.lenient = lenient if lenient is not None else Leniency()
        self.space_uses: dict[str, Span] = {}  # named coordinate systems: first use
        self.rerun = False
        self.edits = []

    # ----------------------------------------------------------------- uniform -> varying
    def declared_promoted(self, d: A.Declarator) -> bool:
        """A ``uniform`` local an earlier run made varying: report it at its declaration."""
        span = self.lenient.promoted.get(id(d))
        if span is None:
            return False
        self.rep.report("W3004", span, name=d.name)
        return True

    def promote_init(self, sym: Symbol, d: A.Declarator, kind: str) -> bool:
        """``uniform color c = random();``: a local becomes varying (W3004)."""
        if kind != "local" or d.init is None:
            return False
        self.lenient.promoted[id(d)] = d.init.span
        sym.varying = True
        self.rep.report("W3004", d.init.span, name=d.name)
        return True

    def promote_store(self, sym: Symbol, span: Span) -> bool:
        """A varying store into a ``uniform`` local: the local is varying from its
        declaration on, which the next run sees (the uses checked so far saw a uniform)."""
        if sym.kind != "local" or not isinstance(sym.node, A.Declarator):
            return False
        if id(sym.node) not in self.lenient.promoted:
            self.lenient.promoted[id(sym.node)] = span
            self.rerun = True
        sym.varying = True
        return True

    # ----------------------------------------------------------------- declarations
    def shadow_parameter(self, sym: Symbol, old: Symbol, span: Span) -> bool:
        """``float Kd = 2;`` in a shader with a parameter ``Kd``: the local hides it."""
        if not (old.kind == "param" and sym.kind == "local" and self.scope.kind == "shader"):
            return False
        self.rep.report("W3012", span, name=sym.name)
        self.scope.names[sym.name] = sym
        return True

    def truncate_init(self, init: A.ArrayLit, ty: Type, name: str) -> bool:
        """More initialiser values than the array holds: the rest are dropped (aqsl)."""
        if ty.array is None or len(init.items) <= ty.array:
            return False
        n = ty.array
        self.rep.report("W3013", init.span, name=name, got=len(init.items),
                        extra=len(init.items) - n, expected=n)

        def edit() -> None:
            del init.items[n:]
            init.ty = ty

        self.edits.append(edit)
        return True

    # ----------------------------------------------------------------- light globals
    def light_L_outside(self, s: A.ExprStmt) -> bool:
        """``L = 0;`` in a light, outside illuminate/solar: no direction to set (W3008);
        the value is still evaluated (it may call functions)."""
        e = s.expr
        if not (isinstance(e, A.Assign) and isinstance(e.target, A.Name)
                and e.target.name == "L" and self.ctx.kind == "light"
                and self.ctx.light_loop != B.ILLUMINATE):
            return False
        sym = self.scope.lookup("L")
        if sym is None or sym.kind != "global" or sym.only_in != B.ILLUMINATE:
            return False
        got = self.check_expr(e.value, None)
        if e.op == "=":
            self.require_convertible(e.value, got, sym.type)
        self.rep.report("W3008", e.target.span)
        value = e.value
        self.edits.append(lambda: setattr(s, "expr", value))
        return True

    def writable_global(self, sym: Symbol, span: Span) -> bool:
        """``L`` inside illuminate (uberlight-style lights) is assignable, as PRMan's
        compiler allowed. (``alpha`` in an imager is writable in the table itself: RISpec's
        ``background`` imager sets it, and the reference runs imagers.)"""
        if sym.kind != "global":
            return False
        if sym.name == "L" and self.ctx.kind == "light" and self.ctx.light_loop == B.ILLUMINATE:
            self.rep.report("W3009", span, where="illuminate or solar")
            return True
        return False

    # ----------------------------------------------------------------- casts and spaces
    def color_pointlike_cast(self, got: Type, target: Type, span: Span) -> bool:
        """``color(N)``, ``point(Cs)``: the components are copied (W3005)."""
        if (target.base == "color" and got.is_pointlike) or (
            target.is_pointlike and got.base == "color" and not got.is_array
        ):
            self.rep.report("W3005", span, src=str(got), dst=str(target))
            return True
        return False

    def named_space(self, space: A.StringLit) -> None:
        """A space name that is not standard is a named coordinate system (resolved when
        rendering, ir/coordsys.py); one close to a standard name may be a typo: W3016."""
        if space.value in STANDARD_SPACES:
            return
        self.space_uses.setdefault(space.value, space.span)
        close = suggest(space.value, set(STANDARD_SPACES) - {"eye", "common"})
        if close is not None:
            self.rep.report("W3016", space.span, space=space.value, suggestion=close)

    def eye_space(self, space: A.StringLit, target: Type) -> bool:
        if space.value == "eye" and (target.is_pointlike or target.base == "matrix"):
            self.rep.report("W3011", space.span)
            return True
        return False

    # ----------------------------------------------------------------- built-in calls
    #: the names ``choose`` may answer for itself (any other goes to calls.py's choose)
    lenient_call_names = SPACE_CALLS | COMPONENT_CALLS | frozenset(COLORWISE_CALLS)

    def choose(self, e: A.Call, user: list, sigs: list, arg_types: list[Type],
               expected: Type | None):
        if e.name in SPACE_CALLS:
            for arg in e.args:
                if isinstance(arg, A.StringLit) and arg.value == "eye":
                    self.rep.report("W3011", arg.span)
                elif isinstance(arg, A.StringLit):
                    self.named_space(arg)
        lenient_name = e.name in COMPONENT_CALLS or e.name in COLORWISE_CALLS
        if (lenient_name and not user and not _has_error(arg_types)
                and not _table_fits(e.name, sigs, arg_types)):
            derived = self.derived_signature(e, sigs, arg_types)
            if derived is not None:
                return derived
        return super().choose(e, user, sigs, arg_types, expected)  # type: ignore[misc]

    def derived_signature(self, e: A.Call, sigs: list[B.Signature],
                          arg_types: list[Type]) -> B.Signature | None:
        span = e.name_span or e.span
        if e.name in COMPONENT_CALLS and arg_types and arg_types[0].is_pointlike:
            for sig in sigs:
                if sig.params and sig.params[0].type == COLOR:
                    first = replace(sig.params[0], type=arg_types[0])
                    cand = replace(sig, params=(first, *sig.params[1:]))
                    if _fits(cand, arg_types):
                        self.rep.report("W3006", span, name=e.name, type=str(arg_types[0]))
                        return cand
        slots = COLORWISE_CALLS.get(e.name)
        if slots is not None and any(arg_types[i].base == "color" for i in slots
                                     if i < len(arg_types)):
            for sig in sigs:
                params = tuple(replace(p, type=COLOR) if i in slots else p
                               for i, p in enumerate(sig.params))
                cand = replace(sig, ret=COLOR, params=params)
                if sig.ret in (COLOR, FLOAT) and _fits(cand, arg_types):
                    self.rep.report("W3007", span, name=e.name)
                    return cand
        return None


def _has_error(types: list[Type]) -> bool:
    """``ERROR in types``, on the fields (``in`` calls Type's ``__eq__`` per item)."""
    for t in types:
        if t.base == "<error>" and t.array is None:
            return True
    return False


#: ``calls._choice_key(name, argument types, None)`` -> whether one of the table's
#: signatures of ``name`` takes them (``_table_fits``)
_TABLE_FITS: dict[tuple, bool] = {}


def _table_fits(name: str, sigs: tuple[B.Signature, ...], arg_types: list[Type]) -> bool:
    """Whether one of ``sigs`` (the table's signatures of built-in ``name``: ``choose``
    is given them when no user function has the name) takes ``arg_types``; remembered
    per name and argument types, as the table does not change."""
    key = _choice_key(name, arg_types, None)
    got = _TABLE_FITS.get(key)
    if got is None:
        got = _TABLE_FITS[key] = any(_fits(s, arg_types) for s in sigs)
    return got


def _fits(sig: B.Signature, arg_types: list[Type]) -> bool:
    """Whether a fixed-arity signature takes ``arg_types`` (outputs need their type)."""
    if sig.variadic is not None or len(arg_types) != len(sig.params):
        return sig.variadic is not None and sig.accepts_count(len(arg_types))
    for p, a in zip(sig.params, arg_types, strict=True):
        if p.output:
            if not (a == p.type or (a.is_pointlike and p.type.is_pointlike)):
                return False
        elif conversion_cost(a, p.type) is None:
            return False
    return True


def check_with_leniency(program: A.Program, reporter: Reporter, make_checker):
    """Run the checker until its uniform -> varying decisions settle; keep the last run's
    diagnostics and apply its AST edits. ``make_checker(reporter, leniency)``."""
    lenient = Leniency()
    for _ in range(MAX_RUNS):
        scratch = Reporter()
        checker = make_checker(scratch, lenient)
        checked = checker.check_program(program)
        if not checker.rerun:
            break
    reporter.extend(scratch.items)
    for edit in checker.edits:
        edit()
    return checked
