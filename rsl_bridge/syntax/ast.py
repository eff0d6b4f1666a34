"""The RSL abstract syntax tree: one slotted dataclass (records.node) per construct, a span on every node.

Contract
- Built by ``syntax.parser``; read by ``sema`` (which fills the ``ty``/``varying``/``sym``
  annotations on expressions) and by ``ir.lower``. Nothing after lowering reads the AST.
- Names are kept as written. Literal numbers are Python floats (RSL has no integers).
- ``TypeSpec`` carries the storage words as written (``uniform``/``varying``/None,
  ``output``, ``extern``); defaults (parameters uniform, locals varying) are sema's job.

Grammar references: RenderMan Interface Specification 3.2, chapters 11-15 (RSL 1), and
the RSL 2.0 notes (shader objects, co-shaders, structs, resizable arrays).
"""

from __future__ import annotations

from typing import Any

from ..kinds import DECLARED_KINDS
from ..records import field, fields, node
from ..source import Span

SHADER_KINDS = DECLARED_KINDS  # the keywords that declare a shader (the parser reads it)
BASE_TYPES = ("float", "point", "vector", "normal", "color", "matrix", "string", "void", "shader")


@node(slots=True)
class Node:
    span: Span


# --------------------------------------------------------------------------- types


@node(slots=True)
class TypeSpec(Node):
    """``[extern] [output] [uniform|varying] base`` as written.

    ``base`` is one of BASE_TYPES or a struct name.
    """

    base: str
    detail: str | None = None  # "uniform" | "varying" | None (unspecified)
    output: bool = False
    extern: bool = False


# ----------------------------------------------------------------------- expressions


@node(slots=True)
class Expr(Node):
    # filled by sema: the RSL type, whether the value is varying, and the symbol named
    ty: Any = field(default=None, init=False, compare=False, repr=False)
    varying: bool = field(default=True, init=False, compare=False, repr=False)


@node(slots=True)
class FloatLit(Expr):
    value: float = 0.0
    text: str = ""


@node(slots=True)
class StringLit(Expr):
    value: str = ""


@node(slots=True)
class Name(Expr):
    name: str = ""
    sym: Any = field(default=None, init=False, compare=False, repr=False)


@node(slots=True)
class Unary(Expr):
    op: str = "-"  # "-" | "!" | "+"
    operand: Expr | None = None


@node(slots=True)
class Binary(Expr):
    """``op`` is one of + - * / . ^ == != < > <= >= && ||"""

    op: str = "+"
    left: Expr | None = None
    right: Expr | None = None


@node(slots=True)
class Ternary(Expr):
    cond: Expr | None = None
    then: Expr | None = None
    other: Expr | None = None


@node(slots=True)
class Assign(Expr):
    """``target op value`` with op one of = += -= *= /= ; an expression, as in C."""

    op: str = "="
    target: Expr | None = None
    value: Expr | None = None


@node(slots=True)
class Tuple(Expr):
    """``(a, b, c)`` (a triple) or ``(m00, ..., m33)`` (a matrix): RSL's tuple literal."""

    items: list[Expr] = field(default_factory=list)


@node(slots=True)
class ArrayLit(Expr):
    """``{a, b, c}``: an array initialiser."""

    items: list[Expr] = field(default_factory=list)


@node(slots=True)
class Cast(Expr):
    """``type ["space"] operand``: a type cast / constructor (``color "hsv" (h,s,v)``,
    ``point "shader" (s,t,0)``, ``float texture(...)``, ``color noise(P)``)."""

    type_name: str = "float"
    space: Expr | None = None  # a string expression naming the space
    operand: Expr | None = None


@node(slots=True)
class Call(Expr):
    name: str = ""
    args: list[Expr] = field(default_factory=list)
    name_span: Span | None = None
    # filled by sema: the chosen overload (a builtins.Signature or a FunctionDef)
    target: Any = field(default=None, init=False, compare=False, repr=False)


@node(slots=True)
class Index(Expr):
    """``base[index]``: array element, or a texture channel inside a texture call."""

    base: Expr | None = None
    index: Expr | None = None


@node(slots=True)
class Arrow(Expr):
    """``obj->name`` (member or struct field) or ``obj->name(args)`` (method call)."""

    obj: Expr | None = None
    member: str = ""
    args: list[Expr] | None = None  # None: member access; a list: method call
    # filled by sema on a co-shader handle: [(CoShader, method or member symbol)]
    target: Any = field(default=None, init=False, compare=False, repr=False)


# ------------------------------------------------------------------------ statements


@node(slots=True)
class Stmt(Node):
    pass


@node(slots=True)
class Declarator(Node):
    name: str
    array: int | None = None  # None: scalar; 0: resizable ``[]``; n: fixed length n
    init: Expr | None = None
    name_span: Span | None = None
    sym: Any = field(default=None, init=False, compare=False, repr=False)  # filled by sema


@node(slots=True)
class VarDecl(Stmt):
    """``[class] type name [= init], ...;`` (also shader/function parameters)."""

    type: TypeSpec
    declarators: list[Declarator] = field(default_factory=list)


@node(slots=True)
class Block(Stmt):
    stmts: list[Stmt] = field(default_factory=list)


@node(slots=True)
class ExprStmt(Stmt):
    expr: Expr


@node(slots=True)
class Empty(Stmt):
    pass


@node(slots=True)
class If(Stmt):
    cond: Expr
    then: Stmt
    other: Stmt | None = None


@node(slots=True)
class While(Stmt):
    cond: Expr
    body: Stmt


@node(slots=True)
class For(Stmt):
    init: Expr | None
    cond: Expr | None
    step: Expr | None
    body: Stmt


@node(slots=True)
class Break(Stmt):
    level: int = 1


@node(slots=True)
class Continue(Stmt):
    level: int = 1


@node(slots=True)
class Return(Stmt):
    value: Expr | None = None


@node(slots=True)
class Illuminance(Stmt):
    """``illuminance ([category,] position [, axis, angle]) body``."""

    category: Expr | None
    position: Expr
    axis: Expr | None
    angle: Expr | None
    body: Stmt


@node(slots=True)
class Illuminate(Stmt):
    """``illuminate (position [, axis, angle]) body``."""

    position: Expr
    axis: Expr | None
    angle: Expr | None
    body: Stmt


@node(slots=True)
class Solar(Stmt):
    """``solar ([axis, angle]) body``."""

    axis: Expr | None
    angle: Expr | None
    body: Stmt


@node(slots=True)
class Gather(Stmt):
    """``gather (category, P, dir, angle, samples, "name", var, ...) body [else body]``."""

    category: Expr
    position: Expr
    direction: Expr
    angle: Expr
    samples: Expr
    options: list[Expr] = field(default_factory=list)
    body: Stmt | None = None
    other: Stmt | None = None


@node(slots=True)
class FunctionDef(Stmt):
    """A function (top level, nested in a body, or a class method).

    ``formals`` are VarDecls (a type applies to several names: ``vector L, N, V``).
    """

    return_type: TypeSpec
    name: str
    formals: list[VarDecl] = field(default_factory=list)
    body: Block | None = None
    public: bool = False
    name_span: Span | None = None


# ---------------------------------------------------------------------- definitions


@node(slots=True)
class ShaderDef(Node):
    """``surface name (params) { body }`` and the other shader types."""

    kind: str
    name: str
    params: list[VarDecl] = field(default_factory=list)
    body: Block | None = None
    name_span: Span | None = None


@node(slots=True)
class ClassDef(Node):
    """RSL 2.0 shader object: ``class name (params) { members; methods }``."""

    name: str
    params: list[VarDecl] = field(default_factory=list)
    members: list[VarDecl] = field(default_factory=list)
    methods: list[FunctionDef] = field(default_factory=list)
    name_span: Span | None = None


@node(slots=True)
class StructDef(Node):
    name: str
    fields: list[VarDecl] = field(default_factory=list)


@node(slots=True)
class Program(Node):
    """A translation unit: functions, structs, global declarations and shaders in order."""

    items: list[Node] = field(default_factory=list)

    @property
    def shaders(self) -> list[ShaderDef | ClassDef]:
        return [i for i in self.items if isinstance(i, ShaderDef | ClassDef)]

    @property
    def functions(self) -> list[FunctionDef]:
        return [i for i in self.items if isinstance(i, FunctionDef)]


def walk(node: Any):
    """Yield ``node`` and every node below it, depth first, in source order."""
    stack = [node]
    while stack:
        n = stack.pop()
        if n is None:
            continue
        if isinstance(n, list):
            stack.extend(reversed(n))
            continue
        if not isinstance(n, Node):
            continue
        yield n
        kids = []
        for f in node_fields(type(n)):
            v = getattr(n, f)
            if isinstance(v, Node | list):
                kids.append(v)
        stack.extend(reversed(kids))


_FIELD_CACHE: dict[type, tuple[str, ...]] = {}


def field_cache() -> dict[type, tuple[str, ...]]:
    """The classes :func:`node_fields` has answered for, and its answers (for loops that
    look the common classes up without a call; ask ``node_fields`` on a miss)."""
    return _FIELD_CACHE


def node_fields(cls: type) -> tuple[str, ...]:
    """The names of a node class's child fields (every init field but the span)."""
    got = _FIELD_CACHE.get(cls)
    if got is None:
        got = tuple(f.name for f in fields(cls) if f.name != "span" and f.init)
        _FIELD_CACHE[cls] = got
    return got
