"""Record classes that cost less to create at import: :func:`record` (and :func:`node`).

Contract: ``@record(...)`` takes the arguments of ``dataclasses.dataclass`` that the
project uses (``init``, ``repr``, ``eq``, ``frozen``, ``slots``) and makes the same class
with the same behaviour: the same fields (``dataclasses.fields``, ``replace``,
``is_dataclass`` and pickling work as on a dataclass), the same ``__init__`` (defaults,
``default_factory``, ``init=False`` fields, ``__post_init__``), ``__repr__`` (the fields
with ``repr=True`` under the class's qualified name, ``...`` for a recursive one),
``__eq__`` (the tuples of ``compare=True`` fields of instances of exactly the same class,
``NotImplemented`` otherwise), ``__hash__`` (an ``eq`` class that is not frozen is
unhashable, a frozen one hashes its compared fields), ``__match_args__`` and, for a
frozen class, ``FrozenInstanceError`` on assignment; a class's own methods are kept. A
class without a docstring gets a short one instead of the text dataclasses computes
with ``inspect.signature``. tests/test_records.py checks this against dataclasses.

Why: ``dataclass`` compiles generated source (``exec``) for every method of every class,
and ``rsl2osl`` imports about 115 record classes: most of what it spent on start-up
before translating anything (bench/translate_speed.py, cold start). Here ``__repr__``,
``__eq__`` and ``__hash__`` are shared functions (or closures) that read each class's
field names once, and the one generated method, ``__init__``, is compiled on the
class's first instantiation (a translation makes instances of about half the classes).
The fields are real ``dataclasses.Field`` objects, registered the way dataclasses
registers them (Python 3.11, which the package requires).
"""

from __future__ import annotations

import _thread
import dataclasses
import re
import types
from operator import attrgetter
from typing import Any

MISSING = dataclasses.MISSING
_FIELD = dataclasses._FIELD  # type: ignore[attr-defined]  # dataclasses' own markers
_FIELD_CLASSVAR = dataclasses._FIELD_CLASSVAR  # type: ignore[attr-defined]
_CLASSVAR_RE = re.compile(r"\s*(?:typing\s*\.\s*)?ClassVar\b")

_REPR_FIELDS: dict[type, tuple[str, ...]] = {}
_EQ_FIELDS: dict[type, tuple[str, ...]] = {}
_REPR_RUNNING: set[tuple[int, int]] = set()


class _HasDefaultFactory:
    def __repr__(self) -> str:
        return "<factory>"


_HAS_DEFAULT_FACTORY = _HasDefaultFactory()


def _names(cache: dict[type, tuple[str, ...]], cls: type, flag: str) -> tuple[str, ...]:
    got = cache.get(cls)
    if got is None:
        got = cache[cls] = tuple(f.name for f in dataclasses.fields(cls) if getattr(f, flag))
    return got


def _repr(self: Any) -> str:
    key = id(self), _thread.get_ident()
    if key in _REPR_RUNNING:
        return "..."
    _REPR_RUNNING.add(key)
    try:
        names = _names(_REPR_FIELDS, self.__class__, "repr")
        body = ", ".join(f"{n}={getattr(self, n)!r}" for n in names)
        return f"{self.__class__.__qualname__}({body})"
    finally:
        _REPR_RUNNING.discard(key)


def _eq(self: Any, other: Any) -> Any:
    if other.__class__ is self.__class__:
        names = _names(_EQ_FIELDS, self.__class__, "compare")
        return tuple(getattr(self, n) for n in names) == tuple(getattr(other, n)
                                                               for n in names)
    return NotImplemented


def _hash_of(names: tuple[str, ...]):
    """``__hash__`` hashing the tuple of the fields ``names`` (as dataclasses does)."""
    if not names:
        return lambda self: hash(())
    get = attrgetter(*names)
    if len(names) == 1:
        return lambda self: hash((get(self),))
    return lambda self: hash(get(self))


def _frozen_methods(cls: type, names: frozenset[str]) -> None:
    """dataclasses' ``__setattr__``/``__delattr__`` of a frozen class."""
    error = dataclasses.FrozenInstanceError

    def __setattr__(self: Any, name: str, value: Any) -> None:
        if type(self) is cls or name in names:
            raise error(f"cannot assign to field {name!r}")
        super(cls, self).__setattr__(name, value)

    def __delattr__(self: Any, name: str) -> None:
        if type(self) is cls or name in names:
            raise error(f"cannot delete field {name!r}")
        super(cls, self).__delattr__(name)

    for fn in (__setattr__, __delattr__):
        if fn.__name__ in cls.__dict__:
            raise TypeError(f"Cannot overwrite attribute {fn.__name__} in class "
                            f"{cls.__name__}")
        fn.__qualname__ = f"{cls.__qualname__}.{fn.__name__}"
        setattr(cls, fn.__name__, fn)


# ----------------------------------------------------------------------- fields


def _field(cls: type, name: str, annotation: Any) -> dataclasses.Field:
    default = getattr(cls, name, MISSING)
    if isinstance(default, dataclasses.Field):
        f = default
    else:
        if isinstance(default, types.MemberDescriptorType):  # a slot of a base class
            default = MISSING
        f = dataclasses.field(default=default)
    f.name, f.type = name, annotation
    f._field_type = _FIELD  # type: ignore[attr-defined]
    if isinstance(annotation, str) and _CLASSVAR_RE.match(annotation):
        f._field_type = _FIELD_CLASSVAR  # type: ignore[attr-defined]
        if f.default_factory is not MISSING:
            raise TypeError(f"field {name} cannot have a default factory")
    elif f.default is not MISSING and f.default.__class__.__hash__ is None:
        raise ValueError(f"mutable default {type(f.default)} for field {name} is not "
                         "allowed: use default_factory")
    if f.kw_only is MISSING:
        f.kw_only = False
    return f


def _collect_fields(cls: type) -> dict[str, dataclasses.Field]:
    """The class's fields, the bases' first, as dataclasses orders them; a field's
    ``field(...)`` class attribute becomes its plain default (or goes)."""
    fields: dict[str, dataclasses.Field] = {}
    for base in cls.__mro__[-1:0:-1]:
        for f in getattr(base, "__dataclass_fields__", {}).values():
            fields[f.name] = f
    annotations = cls.__dict__.get("__annotations__", {})
    for name, annotation in annotations.items():
        f = fields[name] = _field(cls, name, annotation)
        if isinstance(getattr(cls, name, None), dataclasses.Field):
            if f.default is MISSING:
                delattr(cls, name)
            else:
                setattr(cls, name, f.default)
    for name, value in cls.__dict__.items():
        if isinstance(value, dataclasses.Field) and name not in annotations:
            raise TypeError(f"{name!r} is a field but has no type annotation")
    return fields


# ----------------------------------------------------------------------- __init__


def _init_source(cls: type, fields: list[dataclasses.Field], frozen: bool,
                 space: dict[str, Any]) -> str:
    """The source of dataclasses' ``__init__`` for ``fields``; the defaults and factories
    it names are put in ``space`` (its globals)."""
    params, body = ["self"], []
    slots = "__slots__" in cls.__dict__
    for f in fields:
        dflt = f"__dflt_{f.name}__"
        if f.default_factory is not MISSING:
            space[dflt] = f.default_factory
            value = (f"{dflt}() if {f.name} is __HAS_DEFAULT_FACTORY__ else {f.name}"
                     if f.init else f"{dflt}()")
        elif f.init:
            value = f.name
            if f.default is not MISSING:
                space[dflt] = f.default
        elif slots and f.default is not MISSING:  # no class attribute holds it
            space[dflt], value = f.default, dflt
        else:
            value = None
        if f.init:
            params.append(f.name if f.default is MISSING and f.default_factory is MISSING
                          else f"{f.name}={dflt}" if f.default_factory is MISSING
                          else f"{f.name}=__HAS_DEFAULT_FACTORY__")
        if value is not None:
            body.append(f"__setattr__(self, {f.name!r}, {value})" if frozen
                        else f"self.{f.name} = {value}")
    if hasattr(cls, "__post_init__"):
        body.append("self.__post_init__()")
    lines = "\n".join(f"    {line}" for line in body or ["pass"])
    return f"def __init__({', '.join(params)}):\n{lines}\n"


def _check_defaults(cls: type, fields: list[dataclasses.Field]) -> None:
    seen_default = False
    for f in fields:
        if f.init:
            if f.default is MISSING and f.default_factory is MISSING:
                if seen_default:
                    raise TypeError(f"non-default argument {f.name!r} follows default "
                                    "argument")
            else:
                seen_default = True


def _compile_init(cls: type, frozen: bool):
    fields = [f for f in cls.__dataclass_fields__.values() if f._field_type is _FIELD]
    space: dict[str, Any] = {"__HAS_DEFAULT_FACTORY__": _HAS_DEFAULT_FACTORY,
                             "__setattr__": object.__setattr__,
                             "__name__": cls.__module__}
    exec(_init_source(cls, fields, frozen, space), space)  # noqa: S102
    fn = space["__init__"]
    fn.__qualname__ = f"{cls.__qualname__}.__init__"
    return fn


def _lazy_init(cls: type, frozen: bool) -> None:
    """``cls.__init__``: compiles the real one on the first call and puts it in place."""

    def __init__(self: Any, *args: Any, **kwargs: Any) -> None:
        real = _compile_init(cls, frozen)
        type.__setattr__(cls, "__init__", real)
        real(self, *args, **kwargs)

    __init__.__qualname__ = f"{cls.__qualname__}.__init__"
    cls.__init__ = __init__  # type: ignore[misc]


# ----------------------------------------------------------------------- the decorator


def _hash_method(cls: type, fields: dict[str, dataclasses.Field], eq: bool,
                 frozen: bool) -> None:
    """dataclasses' ``__hash__`` rule for ``unsafe_hash=False``."""
    own = cls.__dict__.get("__hash__", MISSING)
    explicit = not (own is MISSING or (own is None and "__eq__" in cls.__dict__))
    if not eq or explicit:
        return
    if not frozen:
        cls.__hash__ = None  # type: ignore[assignment]
        return
    names = tuple(f.name for f in fields.values() if f._field_type is _FIELD
                  and (f.compare if f.hash is None else f.hash))
    fn = _hash_of(names)
    fn.__qualname__ = f"{cls.__qualname__}.__hash__"
    cls.__hash__ = fn  # type: ignore[assignment]


def _make(cls: type, init: bool, repr: bool, eq: bool, frozen: bool, slots: bool) -> type:
    for base in cls.__mro__[1:]:
        params = base.__dict__.get("__dataclass_params__")
        if params is not None and params.frozen != frozen:
            raise TypeError("cannot inherit frozen dataclass from a non-frozen one"
                            if frozen else
                            "cannot inherit non-frozen dataclass from a frozen one")
    fields = _collect_fields(cls)
    own = set(cls.__dict__)
    cls.__dataclass_fields__ = fields  # type: ignore[attr-defined]
    cls.__dataclass_params__ = dataclasses._DataclassParams(  # type: ignore[attr-defined]
        init, repr, eq, False, False, frozen)
    if not cls.__dict__.get("__doc__"):
        cls.__doc__ = f"The {cls.__name__} record."
    plain = [f for f in fields.values() if f._field_type is _FIELD]
    if init:
        _check_defaults(cls, plain)
    if repr and "__repr__" not in own:
        cls.__repr__ = _repr  # type: ignore[assignment]
    if eq and "__eq__" not in own:
        cls.__eq__ = _eq  # type: ignore[assignment]
    _hash_method(cls, fields, eq, frozen)
    if "__match_args__" not in own:
        cls.__match_args__ = tuple(f.name for f in plain if f.init)  # type: ignore
    if slots:
        cls = dataclasses._add_slots(cls, frozen, False)  # type: ignore[attr-defined]
    if frozen:
        _frozen_methods(cls, frozenset(f.name for f in fields.values()))
    if init and "__init__" not in own:
        _lazy_init(cls, frozen)
    return cls


def record(cls: type | None = None, /, *, init: bool = True, repr: bool = True,
           eq: bool = True, frozen: bool = False, slots: bool = False):
    """``dataclasses.dataclass`` made cheaply (module docstring)."""

    def wrap(cls: type) -> type:
        return _make(cls, init, repr, eq, frozen, slots)

    return wrap if cls is None else wrap(cls)


node = record  # the syntax tree's and the IR's classes


def method_of(obj: object, prefix: str, node: object,
              cache: dict[tuple[type, type], Any]) -> Any:
    """``getattr(obj, prefix + type(node).__name__)`` as a plain function of the class
    (called ``fn(obj, node, ...)``), remembered in ``cache`` under (type(obj),
    type(node)): visitors dispatch on the node's class name once per class, not once per
    node (callers look ``cache`` up first). A missing method raises getattr's error."""
    name = prefix + type(node).__name__
    getattr(obj, name)  # an instance's AttributeError where there is none
    fn = cache[(type(obj), type(node))] = getattr(type(obj), name)
    return fn
