"""Elementwise arithmetic between triples and floats over lanes, without numpy's short
inner loops.

A varying triple is an ``(n, 3)`` array and a float lined up with it an ``(n, 1)`` one
(``values.fl``); a uniform triple is ``(3,)``. numpy broadcasts ``(n, 1)`` against
``(3,)`` or ``(n, 3)`` with an inner loop over the last axis, three elements long, and
runs it ``n`` times: two to five times slower, per element, than the same operation on
two ``(n, 3)`` arrays (measured with numpy 1.26 on 60,000 lanes); so is a uniform triple
``(3,)`` against a varying one. The functions here give the same values, bit for bit,
with long inner loops: a float times a uniform triple is three column loops of ``n``
elements; a varying float or a uniform triple against a varying triple is first
repeated (tiled) into an ``(n, 3)`` array, which then takes the result.

Contract: :func:`binary` ``(ufunc, a, b)`` returns ``ufunc(a, b)`` (numpy's broadcasting
and type promotion, the same bits) for every pair of values; it is only faster for the
shapes above. :func:`select3` is ``np.where(mask[:, None], new, old)`` for a triple,
:func:`dot3` ``np.einsum("ij,ij->i", a, b)``.
"""

from __future__ import annotations

from typing import Any

import numpy as np


def repeat3(t: np.ndarray, dtype: Any = None) -> np.ndarray:
    """``(n,)`` or ``(n, 1)`` -> a new C-contiguous ``(n, 3)`` array of its values."""
    col = t.reshape(-1)
    out = np.empty((col.shape[0], 3), dtype if dtype is not None else col.dtype)
    for k in range(3):
        out[:, k] = col
    return out


def _column(t: np.ndarray) -> bool:
    return t.ndim == 2 and t.shape[1] == 1 and t.shape[0] > 1


def _outer(ufunc: np.ufunc, t: np.ndarray, x: np.ndarray, float_left: bool) -> np.ndarray:
    """``ufunc(t, x)`` (``float_left``) or ``ufunc(x, t)`` of a float column ``t``
    ``(n, 1)`` and a uniform triple ``x`` ``(3,)``, one column at a time."""
    col = t.reshape(-1)
    out = np.empty((col.shape[0], 3), np.result_type(t, x))
    for k in range(3):
        xk = x[k:k + 1]  # a 1-element array: array promotion, as for the whole of x
        if float_left:
            ufunc(col, xk, out=out[:, k])
        else:
            ufunc(xk, col, out=out[:, k])
    return out


def _spread(ufunc: np.ufunc, t: np.ndarray, v: np.ndarray, float_left: bool) -> np.ndarray:
    """``ufunc`` of a float column ``t`` ``(n, 1)`` and a varying triple ``v``
    ``(n, 3)``: the float repeated into a new array that takes the result."""
    rep = repeat3(t, np.result_type(t, v))
    return ufunc(rep, v, out=rep) if float_left else ufunc(v, rep, out=rep)


def _rows(ufunc: np.ufunc, v: np.ndarray, x: np.ndarray, uniform_left: bool) -> np.ndarray:
    """``ufunc`` of a varying triple ``v`` ``(n, 3)`` and a uniform one ``x`` ``(3,)``:
    ``x`` tiled into a new ``(n, 3)`` array (a fast row copy) that takes the result."""
    rep = np.tile(x.astype(np.result_type(v, x), copy=False), (v.shape[0], 1))
    return ufunc(rep, v, out=rep) if uniform_left else ufunc(v, rep, out=rep)


def binary(ufunc: np.ufunc, a: Any, b: Any) -> Any:
    """``ufunc(a, b)``: the same values, faster where a float column or a uniform triple
    meets a triple over lanes."""
    if not (isinstance(a, np.ndarray) and isinstance(b, np.ndarray)) or a.shape == b.shape:
        return ufunc(a, b)
    if a.shape == (3,) and b.ndim == 2 and b.shape[1] == 3:
        return _rows(ufunc, b, a, True)
    if b.shape == (3,) and a.ndim == 2 and a.shape[1] == 3:
        return _rows(ufunc, a, b, False)
    if _column(a):
        if b.shape == (3,):
            return _outer(ufunc, a, b, True)
        if b.shape == (a.shape[0], 3):
            return _spread(ufunc, a, b, True)
    elif _column(b):
        if a.shape == (3,):
            return _outer(ufunc, b, a, False)
        if a.shape == (b.shape[0], 3):
            return _spread(ufunc, b, a, False)
    return ufunc(a, b)


def dot3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Per-lane dot product of two ``(n, 3)`` arrays. In float64 summed ``(x + z) + y``:
    the order of numpy 1.26's ``einsum("ij,ij->i")`` on x86-64 (measured bit for bit), in
    two passes of long inner loops (2.2x faster than einsum on 15,000 lanes); other
    dtypes (einsum's float32 order differs) by einsum itself."""
    if a.dtype != np.float64 or b.dtype != np.float64:
        return np.einsum("ij,ij->i", a, b)
    prod = a * b
    out = prod[:, 0] + prod[:, 2]
    out += prod[:, 1]
    return out


def select3(mask: np.ndarray, new: Any, old: Any) -> np.ndarray:
    """``np.where(mask[:, None], new, old)`` for triples (``mask`` ``(n,)``), with the
    mask repeated into ``(n, 3)`` first (a long inner loop)."""
    return np.where(repeat3(mask), new, old)
