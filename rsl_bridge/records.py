"""Record classes that cost less to create at import: :func:`record` (and :func:`node`).

Contract: ``@record(...)`` takes the arguments of ``dataclasses.dataclass`` that the
project uses (``init``, ``repr``, ``eq``, ``frozen``, ``slots``), and :func:`field`,
:func:`fields` and :func:`replace` those of dataclasses' functions; the class made is a
dataclass with the same behaviour: the same ``__init__`` (defaults, ``default_factory``,
``init=False`` fields, ``__post_init__``), ``__repr__`` (the fields with ``repr=True``
under the class's qualified name, ``...`` for a recursive one), ``__eq__`` (the tuples of
``compare=True`` fields of instances of exactly the same class, ``NotImplemented``
otherwise), ``__hash__`` (an ``eq`` class that is not frozen is unhashable, a frozen one
hashes its compared fields), ``__match_args__``, ``__slots__``, pickling and, for a frozen
class, ``FrozenInstanceError`` on assignment; a class's own methods are kept.
``dataclasses.fields``, ``replace``, ``is_dataclass`` and ``asdict`` work on it too: its
``__dataclass_fields__`` are made (importing dataclasses) the first time anything reads
them. A class without a docstring gets a short one instead of the text dataclasses
computes with ``inspect.signature``. tests/test_records.py checks all this against
dataclasses.

Why: ``dataclass`` compiles generated source (``exec``) for every method of every class,
and importing it imports ``inspect`` (with ``ast``, ``dis``, ``tokenize``); ``rsl2osl``
imports about 115 record classes, which was most of what it spent on start-up before
translating anything (bench/translate_speed.py, cold start). Here ``__repr__``,
``__eq__`` and ``__hash__`` are shared functions (or closures) that read each class's
field names once, and the one generated method, ``__init__``, is made on the class's
first instantiation (a translation makes instances of about half the classes), from a
code object cached in the user's cache folder (see "the code cache" below).
The project's own code uses this module's ``fields``/``replace``, never dataclasses',
so the translation path does not import dataclasses (tests/test_cli.py checks).
"""

from __future__ import annotations

import _thread
import atexit
import contextlib
import marshal
import os
import re
import sys
from operator import attrgetter
from pathlib import Path
from typing import Any


class _Missing:
    def __repr__(self) -> str:
        return "MISSING"


MISSING: Any = _Missing()  # no default (dataclasses.MISSING, for these records)


class _HasDefaultFactory:
    def __repr__(self) -> str:
        return "<factory>"


_HAS_DEFAULT_FACTORY = _HasDefaultFactory()
_CLASSVAR_RE = re.compile(r"\s*(?:typing\s*\.\s*)?ClassVar\b")


class FrozenInstanceError(AttributeError):
    """Assignment to a field of a frozen record (dataclasses' error of that name)."""


class Field:
    """One field of a record: ``dataclasses.Field``'s attributes."""

    __slots__ = ("name", "type", "default", "default_factory", "init", "repr", "hash",
                 "compare", "metadata", "kw_only", "classvar")

    def __init__(self, default: Any, default_factory: Any, init: bool, repr: bool,
                 hash: bool | None, compare: bool, metadata: Any, kw_only: Any) -> None:
        self.name: str = ""
        self.type: Any = None
        self.default, self.default_factory = default, default_factory
        self.init, self.repr, self.hash, self.compare = init, repr, hash, compare
        self.metadata, self.kw_only = metadata, kw_only
        self.classvar = False

    def __repr__(self) -> str:
        return (f"Field(name={self.name!r},type={self.type!r},default={self.default!r},"
                f"default_factory={self.default_factory!r},init={self.init!r},"
                f"repr={self.repr!r},hash={self.hash!r},compare={self.compare!r})")


def field(*, default: Any = MISSING, default_factory: Any = MISSING, init: bool = True,
          repr: bool = True, hash: bool | None = None, compare: bool = True,
          metadata: Any = None, kw_only: Any = MISSING) -> Any:
    """``dataclasses.field`` for a record class."""
    if default is not MISSING and default_factory is not MISSING:
        raise ValueError("cannot specify both default and default_factory")
    return Field(default, default_factory, init, repr, hash, compare, metadata, kw_only)


def _record_fields(class_or_instance: Any) -> dict[str, Field]:
    cls = class_or_instance if isinstance(class_or_instance, type) else type(class_or_instance)
    got = cls.__dict__.get("__record_fields__")
    if got is None:
        got = getattr(cls, "__record_fields__", None)
    if got is None:
        raise TypeError("must be called with a record type or instance")
    return got


#: record class -> its fields (``fields``): a class's fields are fixed once it is made
_FIELDS: dict[type, tuple[Field, ...]] = {}


def fields(class_or_instance: Any) -> tuple[Field, ...]:
    """The fields of a record class or instance, in order (``dataclasses.fields``)."""
    cls = class_or_instance if isinstance(class_or_instance, type) else type(class_or_instance)
    got = _FIELDS.get(cls)
    if got is None:  # (replace() asks on every call: pipeline.with_rig_coshaders, sema)
        got = tuple(f for f in _record_fields(cls).values() if not f.classvar)
        if "__record_fields__" in cls.__dict__:  # (a class made by record(), not a
            _FIELDS[cls] = got  # subclass that record() may still make)
    return got


def replace(obj: Any, /, **changes: Any) -> Any:
    """A copy of the record ``obj`` with ``changes`` (``dataclasses.replace``)."""
    for f in fields(obj):
        if not f.init:
            if f.name in changes:
                raise ValueError(f"field {f.name} is declared with init=False, it cannot "
                                 "be specified with replace()")
        elif f.name not in changes:
            changes[f.name] = getattr(obj, f.name)
    return obj.__class__(**changes)


# ----------------------------------------------------------------------- shared methods

_REPR_FIELDS: dict[type, tuple[str, ...]] = {}
_EQ_FIELDS: dict[type, tuple[str, ...]] = {}
_STATE_FIELDS: dict[type, tuple[str, ...]] = {}
_REPR_RUNNING: set[tuple[int, int]] = set()


def _names(cache: dict[type, tuple[str, ...]], cls: type, flag: str) -> tuple[str, ...]:
    got = cache.get(cls)
    if got is None:
        got = cache[cls] = tuple(f.name for f in fields(cls) if getattr(f, flag))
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


def _field_names(cls: type) -> tuple[str, ...]:
    got = _STATE_FIELDS.get(cls)
    if got is None:
        got = _STATE_FIELDS[cls] = tuple(f.name for f in fields(cls))
    return got


def _getstate(self: Any) -> list[Any]:  # a frozen slotted record's pickled state
    return [getattr(self, n) for n in _field_names(self.__class__)]


def _setstate(self: Any, state: list[Any]) -> None:
    for name, value in zip(_field_names(self.__class__), state, strict=False):
        object.__setattr__(self, name, value)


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

    def __setattr__(self: Any, name: str, value: Any) -> None:
        if type(self) is cls or name in names:
            raise FrozenInstanceError(f"cannot assign to field {name!r}")
        super(cls, self).__setattr__(name, value)

    def __delattr__(self: Any, name: str) -> None:
        if type(self) is cls or name in names:
            raise FrozenInstanceError(f"cannot delete field {name!r}")
        super(cls, self).__delattr__(name)

    for fn in (__setattr__, __delattr__):
        if fn.__name__ in cls.__dict__:
            raise TypeError(f"Cannot overwrite attribute {fn.__name__} in class "
                            f"{cls.__name__}")
        fn.__qualname__ = f"{cls.__qualname__}.{fn.__name__}"
        setattr(cls, fn.__name__, fn)


# ----------------------------------------------------------------------- fields


def _field(cls: type, name: str, annotation: Any) -> Field:
    default = getattr(cls, name, MISSING)
    if isinstance(default, Field):
        f = default
    else:
        if type(default).__name__ == "member_descriptor":  # a slot of a base class
            default = MISSING
        f = field(default=default)
    f.name, f.type = name, annotation
    if isinstance(annotation, str) and _CLASSVAR_RE.match(annotation):
        f.classvar = True
        if f.default_factory is not MISSING:
            raise TypeError(f"field {name} cannot have a default factory")
    elif f.default is not MISSING and f.default.__class__.__hash__ is None:
        raise ValueError(f"mutable default {type(f.default)} for field {name} is not "
                         "allowed: use default_factory")
    if f.kw_only is MISSING:
        f.kw_only = False
    return f


def _collect_fields(cls: type) -> dict[str, Field]:
    """The class's fields, the bases' first, as dataclasses orders them; a field's
    ``field(...)`` class attribute becomes its plain default (or goes)."""
    found: dict[str, Field] = {}
    for base in cls.__mro__[-1:0:-1]:
        found.update(base.__dict__.get("__record_fields__", {}))
    annotations = cls.__dict__.get("__annotations__", {})
    for name, annotation in annotations.items():
        f = found[name] = _field(cls, name, annotation)
        if isinstance(cls.__dict__.get(name), Field):
            if f.default is MISSING:
                delattr(cls, name)
            else:
                setattr(cls, name, f.default)
    for name, value in cls.__dict__.items():
        if isinstance(value, Field) and name not in annotations:
            raise TypeError(f"{name!r} is a field but has no type annotation")
    return found


class _DataclassView:
    """``__dataclass_fields__``/``__dataclass_params__`` of a record class, made with
    dataclasses' own objects the first time they are read (dataclasses.fields, replace,
    is_dataclass, asdict then work on records), then put in place of this object."""

    def __init__(self, attr: str, params: tuple[bool, ...]) -> None:
        self.attr, self.params = attr, params

    def __get__(self, obj: Any, owner: type) -> Any:
        import dataclasses

        real = {}
        for f in owner.__record_fields__.values():
            d = dataclasses.field(
                default=dataclasses.MISSING if f.default is MISSING else f.default,
                default_factory=(dataclasses.MISSING if f.default_factory is MISSING
                                 else f.default_factory),
                init=f.init, repr=f.repr, hash=f.hash, compare=f.compare,
                metadata=f.metadata, kw_only=f.kw_only)
            d.name, d.type = f.name, f.type
            d._field_type = (dataclasses._FIELD_CLASSVAR if f.classvar  # type: ignore
                             else dataclasses._FIELD)  # type: ignore[attr-defined]
            real[f.name] = d
        type.__setattr__(owner, "__dataclass_fields__", real)
        type.__setattr__(owner, "__dataclass_params__",
                         dataclasses._DataclassParams(*self.params))  # type: ignore
        return getattr(owner, self.attr)


# ----------------------------------------------------------------------- __init__


def _init_source(cls: type, plain: list[Field], frozen: bool, space: dict[str, Any]) -> str:
    """The source of dataclasses' ``__init__`` for the fields ``plain``; the defaults and
    factories it names are put in ``space`` (its globals)."""
    params, body = ["self"], []
    slots = "__slots__" in cls.__dict__
    for f in plain:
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


def _check_defaults(plain: list[Field]) -> None:
    seen_default = False
    for f in plain:
        if f.init:
            if f.default is MISSING and f.default_factory is MISSING:
                if seen_default:
                    raise TypeError(f"non-default argument {f.name!r} follows default "
                                    "argument")
            else:
                seen_default = True


def _compile_init(cls: type, frozen: bool):
    space: dict[str, Any] = {"__HAS_DEFAULT_FACTORY__": _HAS_DEFAULT_FACTORY,
                             "__setattr__": object.__setattr__,
                             "__name__": cls.__module__}
    source = _init_source(cls, list(fields(cls)), frozen, space)
    exec(_init_code(source), space)  # noqa: S102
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


# ----------------------------------------------------------------------- the code cache
# The compiled __init__ of every record class a process made, by its source text, kept
# in the user's cache folder (defcache.cache_dir: where the built-in definitions are
# cached, ``RSL_BRIDGE_CACHE=off`` turns both off) as one marshal file per Python: an
# ``rsl2osl`` start then compiles none (compiling them cost it ~4 ms). Keyed by the
# exact source, an entry can never be wrong for a class; a damaged or foreign file is
# not used; the file is written (atomically) at exit when the process compiled new ones.

_CODE_FORMAT = f"rsl_bridge-record-inits-1 {sys.version}"
_CODE_LIMIT = 2000  # entries; past it the file is rewritten with this process's only
_codes: dict[str, Any] | None = None  # (None: the file not read yet)
_code_path: Path | None = None
_new_codes = 0


def _read_codes(path: Path | None) -> dict[str, Any]:
    if path is None:
        return {}
    try:
        found = marshal.loads(path.read_bytes())
    except (OSError, ValueError, EOFError, TypeError):
        return {}
    if (isinstance(found, tuple) and len(found) == 2 and found[0] == _CODE_FORMAT
            and isinstance(found[1], dict)):
        return found[1]
    return {}


def _write_codes() -> None:
    if _code_path is None or _codes is None:
        return
    merged = {**_read_codes(_code_path), **_codes}  # another process's entries stay
    if len(merged) > _CODE_LIMIT:
        merged = _codes
    tmp = _code_path.with_name(f".{_code_path.name}.{os.getpid()}.tmp")
    try:
        _code_path.parent.mkdir(parents=True, exist_ok=True)
        tmp.write_bytes(marshal.dumps((_CODE_FORMAT, merged)))
        os.replace(tmp, _code_path)
    except OSError:  # only the cache is lost
        with contextlib.suppress(OSError):
            tmp.unlink()


def _init_code(source: str):
    """The code object of ``source`` (an ``__init__``'s definition): from the cache file,
    else compiled now (and the file written at exit)."""
    global _codes, _code_path, _new_codes
    if _codes is None:
        from .defcache import cache_dir

        try:
            folder = cache_dir()
        except RuntimeError:  # no home folder
            folder = None
        if folder is not None:
            _code_path = folder / f"record-inits-{sys.implementation.cache_tag}.marshal"
        _codes = _read_codes(_code_path)
    code = _codes.get(source)
    if code is None:
        code = _codes[source] = compile(source, "<record __init__>", "exec")
        if not _new_codes and _code_path is not None:
            atexit.register(_write_codes)
        _new_codes += 1
    return code


# ----------------------------------------------------------------------- the decorator


def _hash_method(cls: type, plain: list[Field], eq: bool, frozen: bool) -> None:
    """dataclasses' ``__hash__`` rule for ``unsafe_hash=False``."""
    own = cls.__dict__.get("__hash__", MISSING)
    explicit = not (own is MISSING or (own is None and "__eq__" in cls.__dict__))
    if not eq or explicit:
        return
    if not frozen:
        cls.__hash__ = None  # type: ignore[assignment]
        return
    names = tuple(f.name for f in plain if (f.compare if f.hash is None else f.hash))
    fn = _hash_of(names)
    fn.__qualname__ = f"{cls.__qualname__}.__hash__"
    cls.__hash__ = fn  # type: ignore[assignment]


def _slots_of(cls: type) -> tuple[str, ...]:
    slots = cls.__dict__.get("__slots__", ())
    return (slots,) if isinstance(slots, str) else tuple(slots)


def _with_slots(cls: type, names: list[str], frozen: bool) -> type:
    """The class made again with ``__slots__`` for the fields (as dataclasses does)."""
    body = dict(cls.__dict__)
    inherited = {s for base in cls.__mro__[1:-1] for s in _slots_of(base)}
    body["__slots__"] = tuple(n for n in names if n not in inherited)
    for name in (*names, "__dict__", "__weakref__"):
        body.pop(name, None)
    new = type(cls)(cls.__name__, cls.__bases__, body)
    new.__qualname__ = cls.__qualname__
    if frozen:  # the default state protocol would assign through __setattr__
        for name, fn in (("__getstate__", _getstate), ("__setstate__", _setstate)):
            if name not in body:
                setattr(new, name, fn)
    return new


def _check_frozen_bases(cls: type, frozen: bool) -> None:
    for base in cls.__mro__[1:]:
        base_frozen = base.__dict__.get("__record_frozen__")
        if base_frozen is not None and base_frozen != frozen:
            raise TypeError("cannot inherit frozen dataclass from a non-frozen one"
                            if frozen else
                            "cannot inherit non-frozen dataclass from a frozen one")


def _make(cls: type, init: bool, repr: bool, eq: bool, frozen: bool, slots: bool) -> type:
    _check_frozen_bases(cls, frozen)
    found = _collect_fields(cls)
    own = set(cls.__dict__)
    cls.__record_fields__ = found  # type: ignore[attr-defined]
    cls.__record_frozen__ = frozen  # type: ignore[attr-defined]
    params = (init, repr, eq, False, False, frozen)
    for attr in ("__dataclass_fields__", "__dataclass_params__"):
        setattr(cls, attr, _DataclassView(attr, params))
    if not cls.__dict__.get("__doc__"):
        cls.__doc__ = f"The {cls.__name__} record."
    plain = [f for f in found.values() if not f.classvar]
    if init:
        _check_defaults(plain)
    if repr and "__repr__" not in own:
        cls.__repr__ = _repr  # type: ignore[assignment]
    if eq and "__eq__" not in own:
        cls.__eq__ = _eq  # type: ignore[assignment]
    _hash_method(cls, plain, eq, frozen)
    if "__match_args__" not in own:
        cls.__match_args__ = tuple(f.name for f in plain if f.init)  # type: ignore
    if slots:
        cls = _with_slots(cls, [f.name for f in plain], frozen)
    if frozen:
        _frozen_methods(cls, frozenset(found))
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
