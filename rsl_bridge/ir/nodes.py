"""The typed IR: what an RSL shader means, with every implicit thing made explicit.

Contract
- Built by ``ir.lower`` from a checked AST; read by the OSL writer (``osl.writer``) and
  the reference evaluator (``reference.machine``). Nothing after lowering reads the AST.
- Every expression has ``ty`` (a ``sema.types.Type``) and ``varying``. Implicit
  conversions are ``Convert`` nodes; ``point "shader" (x,y,z)`` is ``Construct`` inside a
  ``SpaceTo`` (from that space to ``current``); colour spaces likewise (``ColorFrom``).
- Variables are ``Var`` objects shared by reference: the same object everywhere it is
  used. Globals (``P``, ``N``, ``I``, ``Cs``, ``Ci``, ``L``, ``Cl``, ...) are Vars of
  kind ``global`` with their RSL names; back ends map them (docs/design.md "Globals").
- Built-in lighting functions (``diffuse``, ``specular``, ``phong``) are lowered to their
  RISpec definitions (``ir/stdlib.sl``): user functions holding ``Illuminance`` loops.
  ``ambient()`` stays a ``Call``: the back ends sum the ambient lights of the rig.
- Compound assignment is lowered (``a += b`` -> ``a = a + b``); ``for`` init is a
  statement before the ``Loop``. Each statement keeps the RSL ``line`` it came from.

Non-goals: no optimisation beyond constant folding of literals; no knowledge of lights
(the rig is applied by the back ends, which unroll ``Illuminance`` over it).
"""

from __future__ import annotations

from typing import Any

from ..records import field, node
from ..sema.types import Type


@node(eq=False)
class Var:
    name: str  # the RSL name
    ty: Type
    kind: str  # "param" | "local" | "global" | "formal" | "temp"
    varying: bool = True
    output: bool = False
    uid: int = 0

    def __repr__(self) -> str:
        return f"Var({self.name}#{self.uid}:{self.ty})"


# ------------------------------------------------------------------ expressions


@node(eq=False)
class Expr:
    ty: Type
    varying: bool


@node(eq=False)
class Const(Expr):
    """A literal: float, str, a 3-tuple (triple), a 16-tuple (matrix) or a list (array)."""

    value: Any = 0.0


@node(eq=False)
class Ref(Expr):
    var: Var = None  # type: ignore[assignment]


@node(eq=False)
class Convert(Expr):
    """Implicit or explicit conversion of ``value`` to ``ty`` (float -> triple/matrix,
    point <-> vector <-> normal)."""

    value: Expr = None  # type: ignore[assignment]


@node(eq=False)
class Unary(Expr):
    op: str = "-"  # "-" | "!"
    value: Expr = None  # type: ignore[assignment]


@node(eq=False)
class Binary(Expr):
    """op: + - * / . (dot) ^ (cross) == != < > <= >= && ||"""

    op: str = "+"
    left: Expr = None  # type: ignore[assignment]
    right: Expr = None  # type: ignore[assignment]


@node(eq=False)
class Select(Expr):
    cond: Expr = None  # type: ignore[assignment]
    then: Expr = None  # type: ignore[assignment]
    other: Expr = None  # type: ignore[assignment]


@node(eq=False)
class Construct(Expr):
    """A triple from 3 floats or a matrix from 16 floats, in the current space."""

    items: list[Expr] = field(default_factory=list)


@node(eq=False)
class SpaceTo(Expr):
    """``value`` (point/vector/normal/matrix) given in ``space``, expressed in current."""

    space: Expr = None  # type: ignore[assignment]
    value: Expr = None  # type: ignore[assignment]


@node(eq=False)
class ColorFrom(Expr):
    """``value`` given in colour space ``space`` ("hsv", ...), converted to rgb."""

    space: Expr = None  # type: ignore[assignment]
    value: Expr = None  # type: ignore[assignment]


@node(eq=False)
class Call(Expr):
    """A built-in call. ``sig`` is the chosen ``builtins.Signature`` (name, params)."""

    name: str = ""
    args: list[Expr] = field(default_factory=list)
    sig: Any = None
    channel: Expr | None = None  # texture("map"[channel], ...)


@node(eq=False)
class CallUser(Expr):
    func: Function = None  # type: ignore[assignment]
    args: list[Expr] = field(default_factory=list)


@node(eq=False)
class Index(Expr):
    """Array element, or a triple's component (``P[0]``)."""

    base: Expr = None  # type: ignore[assignment]
    index: Expr = None  # type: ignore[assignment]


@node(eq=False)
class ArrayLit(Expr):
    items: list[Expr] = field(default_factory=list)


# ------------------------------------------------------------------ statements


@node(eq=False)
class Stmt:
    line: int  # RSL source line (1-based), 0 when synthesised
    file: str


@node(eq=False)
class Block(Stmt):
    stmts: list[Stmt] = field(default_factory=list)
    # what ``walk.facts`` read off this block as a body, kept until it changes (walk.py)
    facts: Any = field(default=None, repr=False, compare=False)


@node(eq=False)
class Declare(Stmt):
    var: Var = None  # type: ignore[assignment]
    init: Expr | None = None


@node(eq=False)
class Assign(Stmt):
    """``target = value``; target is a Ref, or an Index of a Ref (element/component)."""

    target: Expr = None  # type: ignore[assignment]
    value: Expr = None  # type: ignore[assignment]


@node(eq=False)
class Eval(Stmt):
    """An expression evaluated for its effect (a call with output arguments)."""

    expr: Expr = None  # type: ignore[assignment]


@node(eq=False)
class If(Stmt):
    cond: Expr = None  # type: ignore[assignment]
    then: Block = None  # type: ignore[assignment]
    other: Block | None = None


@node(eq=False)
class Loop(Stmt):
    """``while (cond) { body; step }``; ``continue`` runs the step before the next test.
    The step is an expression (``step``) or, for an assignment step such as ``i += 1``,
    the statements of ``step_block``."""

    cond: Expr | None = None
    body: Block = None  # type: ignore[assignment]
    step: Expr | None = None
    step_block: Block | None = None


@node(eq=False)
class Break(Stmt):
    level: int = 1


@node(eq=False)
class Continue(Stmt):
    level: int = 1


@node(eq=False)
class Return(Stmt):
    value: Expr | None = None


@node(eq=False)
class Illuminance(Stmt):
    """Loop over the rig's lights that reach ``position`` within the cone (axis, angle);
    ``L`` and ``Cl`` (and ``Ol``) are the Vars the body reads."""

    category: Expr | None = None
    position: Expr = None  # type: ignore[assignment]
    axis: Expr | None = None
    angle: Expr | None = None
    body: Block = None  # type: ignore[assignment]
    L: Var = None  # type: ignore[assignment]
    Cl: Var = None  # type: ignore[assignment]


@node(eq=False)
class Illuminate(Stmt):
    """In a light shader: light from ``position`` (cone axis/angle optional)."""

    position: Expr = None  # type: ignore[assignment]
    axis: Expr | None = None
    angle: Expr | None = None
    body: Block = None  # type: ignore[assignment]


@node(eq=False)
class Solar(Stmt):
    """In a light shader: light from directions within (axis, angle), or everywhere."""

    axis: Expr | None = None
    angle: Expr | None = None
    body: Block = None  # type: ignore[assignment]


@node(eq=False)
class Gather(Stmt):
    """``gather("illuminance", P, dir, angle, samples, ...)``: k x k rays (k =
    ceil(sqrt(samples))) over the cone (dir, angle); for each ray that hits, the
    ``outputs`` (query name, lvalue; ``ir/gather.py``) are set and ``body`` runs, for
    each that escapes ``other`` runs. A loop: break/continue act on it."""

    position: Expr = None  # type: ignore[assignment]
    direction: Expr = None  # type: ignore[assignment]
    angle: Expr = None  # type: ignore[assignment]
    samples: Expr = None  # type: ignore[assignment]
    maxdist: Expr | None = None
    outputs: list[tuple[str, Expr]] = field(default_factory=list)
    body: Block = None  # type: ignore[assignment]
    other: Block | None = None


@node(eq=False)
class RunLight(Stmt):
    """A light handle's ``light(L, Cl)`` (``ir/coshaders.py``): the rig light named
    ``light`` run at the shading point ``P`` as an illuminance loop at ``P`` runs it
    (its shadow ray too; a sampled light at its point 0). Where it lights ``P``, the
    lvalue ``L`` gets the direction from the surface to the light and ``Cl`` its colour;
    elsewhere both get 0. An ambient light (no illuminate/solar) sets ``Cl`` to its
    light and ``L`` to 0."""

    light: str = ""
    L: Expr = None  # type: ignore[assignment]
    Cl: Expr = None  # type: ignore[assignment]


# ------------------------------------------------------------------ definitions


@node(eq=False)
class Function:
    name: str
    ret: Type
    params: list[Var] = field(default_factory=list)
    body: Block = None  # type: ignore[assignment]
    globals_read: set[str] = field(default_factory=set)  # transitively, via callees
    globals_written: set[str] = field(default_factory=set)
    uses_lights: bool = False
    callees: list[Function] = field(default_factory=list)
    line: int = 0
    file: str = ""
    stdlib: bool = False  # a RISpec definition of a built-in (ir/stdlib.sl)


@node(eq=False)
class Param:
    var: Var
    default: Expr | None
    line: int = 0
    help: str = ""


@node(eq=False)
class Shader:
    kind: str  # surface | light | displacement | volume | imager
    name: str
    params: list[Param] = field(default_factory=list)
    body: Block = None  # type: ignore[assignment]
    functions: list[Function] = field(default_factory=list)  # callees first
    globals: dict[str, Var] = field(default_factory=dict)  # every global the code uses
    globals_read: set[str] = field(default_factory=set)
    globals_written: set[str] = field(default_factory=set)
    builtins: set[str] = field(default_factory=set)  # built-ins called, transitively
    uses_lights: bool = False
    source: str = ""
    span: Any = None  # the shader's name in the source (a syntax Span), for diagnostics
    # ``body`` and ``params`` as lowering made them, where lowering made no SpaceTo and no
    # call of a space or message built-in for the shader: they name no space and ask no
    # message (no walk needed to know: walk.plain_body), while they are still the body
    # and the parameter list
    plain_body: Block | None = field(default=None, repr=False, compare=False)
    plain_params: list[Param] | None = field(default=None, repr=False, compare=False)
