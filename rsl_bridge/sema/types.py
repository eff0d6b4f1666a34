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

    # Types are compared tens of thousands of times per translation: these two say what
    # the record's generic tuple comparison and hash say, with no tuples built
    def __eq__(self, other: object) -> bool:
        if self is other:
            return True
        if other.__class__ is not Type:
            return NotImplemented  # type: ignore[return-value]
        return self.base == other.base and self.array == other.array  # type: ignore[attr-defined]

    def __hash__(self) -> int:
        return hash((self.base, self.array))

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
    ab, bb = a.base, b.base
    if (ab == "<error>" and a.array is None) or (bb == "<error>" and b.array is None):
        return ERROR  # (a or b == ERROR, without Type's __eq__: see conversion_cost)
    if a.array is not None or b.array is not None:
        return None
    # both scalars from here: is_float is base == "float", is_triple base in TRIPLES...
    if op in ("&&", "||"):
        return FLOAT if ab == "float" and bb == "float" else None
    if op in ("==", "!="):
        if a == b or can_convert(a, b) or can_convert(b, a):
            return FLOAT
        return None
    if op in ("<", ">", "<=", ">="):
        return FLOAT if ab == "float" and bb == "float" else None
    if op == ".":
        if ab in TRIPLES and bb in TRIPLES and (ab == "color") == (bb == "color"):
            return FLOAT
        return None
    if op == "^":
        if ab in POINTLIKE and bb in POINTLIKE:
            return VECTOR
        if ab == "color" and bb == "color":
            return COLOR
        return None
    if ab == "string" or bb == "string":
        return None
    if ab == "matrix" or bb == "matrix":
        if op in ("*", "/") and ab in ("matrix", "float") and bb in ("matrix", "float"):
            return MATRIX
        if op in ("+", "-") and ab in ("matrix", "float") and bb in ("matrix", "float"):
            return MATRIX
        return None
    if op in ("+", "-", "*", "/"):
        return unify_arith(a, b)
    return None


def unify_arith(a: Type, b: Type) -> Type | None:
    """Common type of two arithmetic operands (float promotes to the triple)."""
    # (on the fields: the checker asks this for most mixed arithmetic, e.g. float * color)
    ab, aa, bb, ba = a.base, a.array, b.base, b.array
    if ab == bb and aa == ba:  # a == b
        return a
    if aa is not None or ba is not None:  # (every test below needs two scalars)
        return None
    if ab == "float" and bb in TRIPLES:
        return b
    if bb == "float" and ab in TRIPLES:
        return a
    if ab in POINTLIKE and bb in POINTLIKE:
        # point - point is a vector; point +/- vector is a point; else vector
        if "point" in (ab, bb):
            return POINT
        return VECTOR
    return None
