"""records.record (and records.node) makes the classes dataclasses.dataclass makes: the
same repr, equality, hashing, fields, __init__, frozenness and pickling, for every kind of
record class the project declares (issue 16: the lighter classes must not change what
they do)."""

from __future__ import annotations

import copy
import dataclasses
import os
import pickle
import subprocess
import sys
from dataclasses import dataclass, fields, is_dataclass, replace
from pathlib import Path

import pytest

from rsl_bridge import records
from rsl_bridge.ir import nodes as N
from rsl_bridge.records import node, record
from rsl_bridge.sema.types import Type
from rsl_bridge.source import Span
from rsl_bridge.syntax import ast as A

ROOT = Path(__file__).resolve().parents[1]


def _pair(**kw):
    """The same two-level class family made by dataclass and by node."""
    made = []
    for deco in (dataclass, node):
        field = dataclasses.field if deco is dataclass else records.field

        @deco(**kw)
        class Base:
            span: int

        @deco(**kw)
        class Leaf(Base):
            name: str = ""
            kids: list = field(default_factory=list)
            hidden: int = field(default=0, repr=False, compare=False)

        made.append((Base, Leaf))
    return made


@pytest.mark.parametrize("kw", [{}, {"slots": True}, {"eq": False}])
def test_node_behaves_as_dataclass(kw):
    (_, dleaf), (_, nleaf) = _pair(**kw)
    d1, d2 = dleaf(1, "a", [dleaf(2)], hidden=5), dleaf(1, "a", [dleaf(2)], hidden=6)
    n1, n2 = nleaf(1, "a", [nleaf(2)], hidden=5), nleaf(1, "a", [nleaf(2)], hidden=6)
    assert repr(n1) == repr(d1).replace(dleaf.__qualname__, nleaf.__qualname__)
    assert (n1 == n2) == (d1 == d2)
    assert (n1 == nleaf(1, "b")) == (d1 == dleaf(1, "b"))
    assert n1.__eq__(3) is NotImplemented or kw.get("eq") is False
    assert [f.name for f in fields(nleaf)] == [f.name for f in fields(dleaf)]
    assert [(f.name, f.init, f.repr, f.compare) for f in records.fields(nleaf)] == \
        [(f.name, f.init, f.repr, f.compare) for f in fields(dleaf)]
    assert hasattr(nleaf, "__slots__") == hasattr(dleaf, "__slots__")
    assert (nleaf.__hash__ is None) == (dleaf.__hash__ is None)
    assert nleaf.__match_args__ == dleaf.__match_args__


def test_recursive_repr_is_cut():
    (_, dleaf), (_, nleaf) = _pair()
    d, n = dleaf(1), nleaf(1)
    d.kids.append(d)
    n.kids.append(n)
    assert repr(n) == repr(d).replace(dleaf.__qualname__, nleaf.__qualname__)
    assert "..." in repr(n)


def test_project_nodes_keep_their_behaviour():
    a, b = A.Name(Span(0, 1), "x"), A.Name(Span(0, 1), "x")
    assert a == b and a != A.Name(Span(0, 1), "y")
    assert repr(a) == "Name(span=Span(start=0, end=1), name='x')"
    with pytest.raises(TypeError):
        hash(a)  # an eq dataclass that is not frozen is unhashable
    # dataclasses' functions read the fields they make on first use
    assert [f.name for f in fields(a) if f.init] == ["span", "name"] and is_dataclass(A.Name)
    assert [f.name for f in fields(a)] == [f.name for f in records.fields(A.Name)]
    got = dataclasses.asdict(a)
    assert got["span"] == {"start": 0, "end": 1} and got["name"] == "x"
    f = Type("float")
    c1, c2 = N.Const(f, False, 1.0), N.Const(f, False, 1.0)
    assert c1 != c2 and c1 == c1  # the IR compares by identity (eq=False)
    assert repr(c1) == "Const(ty=Type(base='float', array=None), varying=False, value=1.0)"
    hash(c1)


def _frozen_pair(**kw):
    """The same frozen class made by dataclass and by record."""
    made = []
    for deco in (dataclass, record):
        field = dataclasses.field if deco is dataclass else records.field

        @deco(frozen=True, **kw)
        class Point:
            x: float
            y: float = 0.0
            tag: str = field(default="", compare=False)

        made.append(Point)
    return made


@pytest.mark.parametrize("kw", [{}, {"slots": True}])
def test_frozen_record_behaves_as_dataclass(kw):
    dp, rp = _frozen_pair(**kw)
    d, r = dp(1.0, 2.0, "a"), rp(1.0, 2.0, "a")
    assert repr(r) == repr(d).replace(dp.__qualname__, rp.__qualname__)
    assert hash(r) == hash(d) and r == rp(1.0, 2.0, "b") and r != rp(1.0, 3.0)
    assert hash(rp(5.0, tag="x")) == hash(dp(5.0, tag="y"))
    for obj, error in ((d, dataclasses.FrozenInstanceError),
                       (r, records.FrozenInstanceError)):
        with pytest.raises(error):
            obj.x = 3.0
        with pytest.raises(error):
            del obj.y
    assert replace(r, y=7.0) == rp(1.0, 7.0) and is_dataclass(r)  # dataclasses' functions
    assert records.replace(r, y=7.0) == rp(1.0, 7.0)  # and the project's own
    assert copy.deepcopy(r) == r and copy.copy(r).tag == "a"  # pickling's state protocol
    assert hasattr(rp, "__slots__") == hasattr(dp, "__slots__")
    assert rp.__match_args__ == dp.__match_args__ == ("x", "y", "tag")


def test_init_of_record_is_dataclasses_init():
    made = []
    for deco in (dataclass, record):
        field = dataclasses.field if deco is dataclass else records.field

        @deco(slots=True)
        class Leaf:
            name: str
            kids: list = field(default_factory=list)
            count: int = field(default=3, init=False)
            made: list = field(default_factory=list, init=False)

        @deco
        class Checked:
            text: str
            size: int = 0

            def __post_init__(self):
                self.size = len(self.text)

        made.append((Leaf, Checked))
    (dleaf, dchk), (rleaf, rchk) = made
    for leaf in (dleaf, rleaf):
        a, b = leaf("a"), leaf("b", kids=[1])
        assert (a.name, a.kids, a.count, a.made, b.kids) == ("a", [], 3, [], [1])
        assert a.kids is not leaf("c").kids  # a fresh list per instance
        with pytest.raises(TypeError):
            leaf("a", [], 4)  # count is not a parameter
        with pytest.raises(TypeError):
            leaf()
    assert rchk("abc").size == dchk("abc").size == 3
    assert rleaf.__init__.__qualname__ == "test_init_of_record_is_dataclasses_init.<locals>" \
        ".Leaf.__init__"


def test_record_refuses_what_dataclass_refuses():
    for deco in (dataclass, record):
        with pytest.raises(TypeError, match="non-default argument"):
            @deco
            class Bad:
                a: int = 0
                b: int

        with pytest.raises(ValueError, match="mutable default"):
            @deco
            class Mutable:
                a: list = []  # noqa: RUF012

        with pytest.raises(TypeError, match="frozen"):
            @deco
            class Thawed(_frozen_pair()[0] if deco is dataclass else _frozen_pair()[1]):
                z: int = 0


def test_project_frozen_records_hash_and_pickle():
    t = Type("float", 3)
    assert hash(t) == hash(Type("float", 3)) and {t: 1}[Type("float", 3)] == 1
    with pytest.raises(AttributeError):  # records.FrozenInstanceError
        t.base = "color"
    s = Span(2, 5)
    assert pickle.loads(pickle.dumps(s)) == s and repr(s) == "Span(start=2, end=5)"


def _child(code: str, cache: Path | str) -> str:
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=ROOT, env={**os.environ, "RSL_BRIDGE_CACHE": str(cache)})
    assert proc.returncode == 0, proc.stderr
    return proc.stdout.strip()


# a child that makes syntax-tree and IR records and says how many __init__ it compiled
_MAKES = ("from rsl_bridge import records; from rsl_bridge.syntax import ast as A; "
          "from rsl_bridge.source import Span; from rsl_bridge.ir import nodes as N; "
          "from rsl_bridge.sema.types import Type; "
          "n = A.Name(Span(0, 1), 'x'); c = N.Const(Type('float'), False, 1.0); "
          "assert (n.name, c.value, n == A.Name(Span(0, 1), 'x')) == ('x', 1.0, True); "
          "print(records._new_codes)")


def test_compiled_inits_are_cached_by_source(tmp_path: Path) -> None:
    """The first process compiles the records' __init__ and writes them at exit; the
    next one compiles none; a damaged file is not used (they are compiled again)."""
    assert int(_child(_MAKES, tmp_path)) > 0
    (cached,) = tmp_path.glob("record-inits-*.marshal")
    assert _child(_MAKES, tmp_path) == "0"
    cached.write_bytes(b"\x00garbage")
    assert int(_child(_MAKES, tmp_path)) > 0
    assert _child(_MAKES, tmp_path) == "0"  # (rewritten whole)
    assert _child(_MAKES, "off") != "0" and not list(tmp_path.glob(".*tmp"))


def test_fields_are_kept_per_class() -> None:
    """records.fields keeps a class's fields once read (keyed on the class itself): a
    subclass made by record() has its own, a plain subclass its record base's."""

    @records.record
    class Base:
        a: int = 0

    @records.record
    class More(Base):
        b: int = 1

    class Plain(Base):
        pass

    assert [f.name for f in records.fields(Base)] == ["a"]
    assert [f.name for f in records.fields(More())] == ["a", "b"]
    assert [f.name for f in records.fields(Base())] == ["a"]  # (not More's)
    assert records.fields(Plain) == records.fields(Base)
    assert records.replace(More(5, 6), b=7) == More(5, 7)
