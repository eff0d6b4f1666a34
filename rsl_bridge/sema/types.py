"""RSL types and the conversion rules between them (RISpec 3.2 chapter 11).

- scalar: ``float``; triples: ``point``, ``vector``, ``normal``, ``color``; ``matrix``;
  ``string``; ``void``; ``shader`` (RSL 2.0 co-shader handle); structs by name.
- arrays: ``Type(base, array=n)`` (n > 0 fixed, 0 resizable).
- promotions: float -> any triple and matrix (a matrix from a float is that value times
  the identity); among point/vector/normal each converts to the others implicitly (RSL
  allows it; the spaces do not change); color <-> point-like triples do NOT convert.
"""

from __future__ import annotations

from ..records import record

TRIPLES = ("point", "vector", "normal", "color")
POINTLIKE = ("point", "vector", "normal")
#: The most elements a resizable array (``T a[]``) holds once translated: OSL arrays
#: have a fixed length (osl/arrays.py); the reference evaluator keeps the same bound.
RESIZABLE_BOUND = 64


@record(frozen=True, slots=True)
class Type:
    base: str
    array: int | None = None  # None scalar; 0 resizable; n fixed length

    def __str__(self) -> str:
        if self.array is None:
            return self.base
        return f"{self.base}[{self.array if self.array else ''}]"

    @property
    def is_array(self) -> bool:
        return self.array is not None

    @property
    def element(self) -> Type:
        return BY_NAME.get(self.base) or Type(self.base)

    @property
    def is_triple(self) -> bool:
        return self.array is None and self.base in TRIPLES

    @property
    def is_pointlike(self) -> bool:
        return self.array is None and self.base in POINTLIKE

    @property
    def is_float(self) -> bool:
        return self.array is None and self.base == "float"

    @property
    def is_numeric(self) -> bool:
        return self.array is None and self.base in ("float", *TRIPLES, "matrix")

    def array_of(self, n: int) -> Type:
        return Type(self.base, n)


FLOAT = Type("float")
POINT = Type("point")
VECTOR = Type("vector")
NORMAL = Type("normal")
COLOR = Type("color")
MATRIX = Type("matrix")
STRING = Type("string")
VOID = Type("void")
SHADER = Type("shader")
ERROR = Type("<error>")  # the type of an expression that already reported an error

#: the scalar types by name. Types are values (frozen, compared by ``==``), so the checker
#: hands out these shared ones where it can: an ``is`` test then settles most comparisons
#: before the dataclass ``__eq__`` runs (``conversion_cost``).
BY_NAME = {t.base: t for t in (FLOAT, POINT, VECTOR, NORMAL, COLOR, MATRIX, STRING, VOID, SHADER)}


def conversion_cost(src: Type, dst: Type) -> int | None:
    """Cost of an implicit conversion src -> dst; None when it is not allowed.

    0 exact, 1 among point/vector/normal, 2 float promotion, 3 resizable/fixed array.
    """
    if src is dst:  # (a quick exact match: types are shared where they can be)
        return 0
    # the fields compared directly, not through Type's __eq__ and properties: the checker
    # asks this for every argument, initialiser and assignment
    sb, sa, db, da = src.base, src.array, dst.base, dst.array
    if (sb == "<error>" and sa is None) or (db == "<error>" and da is None):  # == ERROR
        return 0
    if sb == db and sa == da:  # src == dst
        return 0
    if sa is not None or da is not None:  # an array
        if sb == db and sa is not None and da is not None:
            if da == 0 or sa == 0:
                return 3
        return None
    if sb in POINTLIKE and db in POINTLIKE:
        return 1
    if sb == "float" and db in _FROM_FLOAT:
        return 2
    return None


_FROM_FLOAT = frozenset((*TRIPLES, "matrix"))


def can_convert(src: Type, dst: Type) -> bool:
    return conversion_cost(src, dst) is not None


def binary_result(op: str, a: Type, b: Type) -> Type | None:
    """The result type of ``a op b``; None when the operator does not apply."""
    if (a.base == "<error>" and a.array is None) or (b.base == "<error>" and b.array is None):
        return ERROR  # (a or b == ERROR, without Type's __eq__: see conversion_cost)
    if a.array is not None or b.array is not None:
        return None
    if op in ("&&", "||"):
        return FLOAT if a.is_float and b.is_float else None
    if op in ("==", "!="):
        if a == b or can_convert(a, b) or can_convert(b, a):
            return FLOAT
        return None
    if op in ("<", ">", "<=", ">="):
        return FLOAT if a.is_float and b.is_float else None
    if op == ".":
        if a.is_triple and b.is_triple and (a.base == "color") == (b.base == "color"):
            return FLOAT
        return None
    if op == "^":
        if a.is_pointlike and b.is_pointlike:
            return VECTOR
        if a.base == "color" and b.base == "color":
            return COLOR
        return None
    if a.base == "string" or b.base == "string":
        return None
    if a.base == "matrix" or b.base == "matrix":
        if op in ("*", "/") and a.base in ("matrix", "float") and b.base in ("matrix", "float"):
            return MATRIX
        if op in ("+", "-") and a.base in ("matrix", "float") and b.base in ("matrix", "float"):
            return MATRIX
        return None
    if op in ("+", "-", "*", "/"):
        return unify_arith(a, b)
    return None


def unify_arith(a: Type, b: Type) -> Type | None:
    """Common type of two arithmetic operands (float promotes to the triple)."""
    if a == b:
        return a
    if a.is_float and b.is_triple:
        return b
    if b.is_float and a.is_triple:
        return a
    if a.is_pointlike and b.is_pointlike:
        # point - point is a vector; point +/- vector is a point; else vector
        if "point" in (a.base, b.base):
            return POINT
        return VECTOR
    return None
