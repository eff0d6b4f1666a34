"""Runtime values of the reference evaluator, and execution masks.

Contract (one lane per shading point, ``n`` lanes)
- float: a Python float (uniform) or an ``(n,)`` array (varying);
- point, vector, normal, color: a ``(3,)`` array (uniform) or ``(n, 3)`` (varying);
- matrix: ``(4, 4)`` or ``(n, 4, 4)``, row-vector convention (mathlib);
- string: a Python str (uniform only: a string that would differ per lane is reported);
- array (fixed length): a Python list of element values (each uniform or varying).
Arrays hold the evaluator's dtype (float64 by default, float32 on request). Values are
never changed in place: every operation makes a new array, so two names may share one.

A mask is ``None`` (every lane active) or a bool ``(n,)`` array. ``where_mask(mask, new,
old, ty)`` is the masked assignment: lanes outside ``mask`` keep ``old``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..sema.types import Type
from .lanes import select3

Value = Any  # float | np.ndarray | str | list
Mask = np.ndarray | None


class VaryingString(TypeError):
    """A string value that would differ between lanes (not representable)."""


def zero(ty: Type, dtype: type = np.float64) -> Value:
    """The value of an uninitialised variable of type ``ty`` (0, as the OSL writer does)."""
    if ty.is_array:
        return [zero(ty.element, dtype) for _ in range(max(ty.array or 0, 0))]
    base = ty.base
    if base == "float":
        return 0.0
    if base in ("point", "vector", "normal", "color"):
        return np.zeros(3, dtype)
    if base == "matrix":
        return np.zeros((4, 4), dtype)
    if base == "string":
        return ""
    return 0.0


def const(value: Any, ty: Type, dtype: type = np.float64) -> Value:
    """An IR constant (float, str, 3-tuple, 16-tuple, list) as a runtime value."""
    if isinstance(value, list):
        return [const(v, ty.element, dtype) for v in value]
    if isinstance(value, str):
        return value
    if isinstance(value, tuple):
        arr = np.asarray(value, dtype=dtype)
        return arr.reshape(4, 4) if arr.size == 16 else arr
    if ty.is_triple:
        return np.full(3, float(value), dtype)
    if ty.base == "matrix":
        return float(value) * np.eye(4, dtype=dtype)
    return float(value)


def coerce(value: Any, ty: Type, n: int, dtype: type = np.float64) -> Value:
    """A user-given value (parameter override, light value, input) as type ``ty``.

    Numbers broadcast to triples and matrices (``f`` -> ``f * identity``); a sequence of
    3 or 16 numbers is a uniform triple or matrix; an array whose first axis is ``n`` is
    varying. Raises ``ValueError`` when the value does not fit."""
    if ty.is_array:
        if not isinstance(value, list | tuple):
            raise ValueError(f"expected a list for {ty}")
        return [coerce(v, ty.element, n, dtype) for v in value]
    if ty.base == "string":
        if not isinstance(value, str):
            raise ValueError(f"expected a string for {ty}")
        return value
    if isinstance(value, bool):
        value = float(value)
    if isinstance(value, int | float | np.floating | np.integer):
        return const(float(value), ty, dtype)
    arr = np.asarray(value, dtype=dtype)
    if ty.is_float:
        if arr.ndim == 0:
            return float(arr)
        if arr.shape == (n,):
            return arr
    elif ty.is_triple:
        if arr.shape in ((3,), (n, 3)):
            return arr
        if arr.shape == (n,):
            return np.repeat(arr[:, None], 3, axis=1)
    elif ty.base == "matrix":
        if arr.size == 16 and arr.ndim <= 2:
            return arr.reshape(4, 4)
        if arr.shape == (n, 4, 4):
            return arr
    raise ValueError(f"a value of shape {arr.shape} does not fit {ty}")




def fl(x: Value) -> Value:
    """A float lined up with triples: ``(n,)`` -> ``(n, 1)``; uniform stays."""
    if isinstance(x, np.ndarray) and x.ndim == 1:
        return x[:, None]
    return x


def fl_m(x: Value) -> Value:
    """A float lined up with matrices: ``(n,)`` -> ``(n, 1, 1)``."""
    if isinstance(x, np.ndarray) and x.ndim == 1:
        return x[:, None, None]
    return x


def to_triple(x: Value, n: int | None = None) -> Value:
    """Float -> triple with equal components (uniform ``(3,)`` or ``(n, 3)``)."""
    if isinstance(x, np.ndarray) and x.ndim == 1:
        return np.repeat(x[:, None], 3, axis=1)
    a = np.asarray(x)
    return np.full(3, float(a), a.dtype if a.dtype.kind == "f" else np.float64)


def shape_mask(mask: np.ndarray, ty: Type) -> np.ndarray:
    """``mask`` broadcastable against a value of type ``ty``."""
    if ty.is_triple:
        return mask[:, None]
    if ty.base == "matrix":
        return mask[:, None, None]
    return mask


def where_mask(mask: Mask, new: Value, old: Value, ty: Type, dtype: type = np.float64) -> Value:
    """Masked assignment: ``new`` on the lanes of ``mask``, ``old`` elsewhere."""
    if mask is None:
        return new
    if ty.is_array:
        return [where_mask(mask, a, b, ty.element, dtype) for a, b in zip(new, old, strict=True)]
    if ty.base == "string":
        if new == old:
            return new
        raise VaryingString("a string assigned under varying control flow")
    if ty.is_triple:
        out = select3(mask, new, old)
    else:
        out = np.where(shape_mask(mask, ty), new, old)
    return out if out.dtype == dtype else out.astype(dtype)




# -- masks -------------------------------------------------------------------------------


def m_and(base: Mask, cond: np.ndarray) -> Mask:
    """Lanes of ``base`` (None = all) where ``cond``; None when that is every lane."""
    if base is None:
        return None if cond.all() else cond
    return base & cond


def m_andnot(base: Mask, off: Mask, n: int) -> Mask:
    """Lanes of ``base`` not in ``off`` (``off`` None = no lane)."""
    if off is None:
        return base
    keep = ~off
    return keep if base is None else base & keep






def full(mask: Mask, n: int) -> np.ndarray:
    """``mask`` as an explicit bool array."""
    return np.ones(n, bool) if mask is None else mask


def truth(v: Value) -> bool | np.ndarray:
    """RSL truth of a float: a Python bool (uniform) or a bool array."""
    if isinstance(v, np.ndarray) and v.ndim >= 1:
        return v != 0
    return bool(v != 0)


def finite(v: Value) -> Value:
    """Non-finite numbers (NaN, +-inf) replaced by 0: the evaluator's outputs never hold
    them (OSL's arithmetic would not produce NaN where RSL defines a result)."""
    if isinstance(v, np.ndarray):
        if v.dtype.kind == "f" and not np.isfinite(v).all():
            return np.where(np.isfinite(v), v, 0.0).astype(v.dtype)
        return v
    if isinstance(v, float) and not np.isfinite(v):
        return 0.0
    return v
