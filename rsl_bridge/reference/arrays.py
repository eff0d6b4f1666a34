"""The reference evaluator's resizable arrays (RSL 2.0 ``resize``, ``reserve``, ``push``,
``pop``; ``reference/builtins_np.py`` registers the kernels): an array value is a list,
whose length is the RSL length, uniform over the lanes as RSL requires.

Same semantics as the OSL back end (``osl/arrays.py``), bound included: at most
``sema.types.RESIZABLE_BOUND`` elements; a ``push`` beyond it is dropped and a
``resize`` beyond it clamped, each with warning W5007; ``resize`` adds zeros; ``pop``
of an empty array returns 0. A resizing call that only some of the lanes holding the
array run (inside a varying condition narrower than the declaration's: some lanes would
change the length, others not) or with a varying length is E5002.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..sema.types import RESIZABLE_BOUND
from .values import full, zero


def _uniform(m: Any, e: Any, value: Any = None) -> None:
    """E5002 unless every lane that holds the array (those active at its declaration)
    runs this call, and ``value`` is the same on all of them."""
    holders = full(m.array_masks.get(id(getattr(e.args[0], "var", None))), m.n)
    active = full(m.mask, m.n)
    partial = bool(np.any(holders & ~active))
    if isinstance(value, np.ndarray) and value.ndim >= 1:
        value = value[holders & active]
    varying = isinstance(value, np.ndarray) and value.size > 0 and np.ptp(value) != 0
    if partial or varying:
        from .machine import EvalError

        why = "inside a varying condition" if partial else "with a varying length"
        d = m.rep.report("E5002", construct=f"{e.name}() of a resizable array {why}")
        m.locate(d)
        raise EvalError([d])


def _name(e: Any) -> str:
    arg = e.args[0]
    return getattr(getattr(arg, "var", None), "name", "<array>")


def push(m: Any, e: Any, a: list) -> None:
    _uniform(m, e)
    old = list(a[0])
    if len(old) >= RESIZABLE_BOUND:
        m.warn("W5007", name=_name(e), bound=RESIZABLE_BOUND, call="push")
        return None
    m.store(e.args[0], old + [a[1]], None)
    return None


def pop(m: Any, e: Any, a: list) -> Any:
    _uniform(m, e)
    old = list(a[0])
    if not old:
        return zero(e.ty, m.dtype)
    m.store(e.args[0], old[:-1], None)
    return old[-1]


def resize(m: Any, e: Any, a: list) -> None:
    size = a[1]
    _uniform(m, e, size)
    n = int(np.floor(np.asarray(size).reshape(-1)[0]))
    if n > RESIZABLE_BOUND:
        m.warn("W5007", name=_name(e), bound=RESIZABLE_BOUND, call="resize")
    n = min(max(n, 0), RESIZABLE_BOUND)
    old = list(a[0])
    new = old[:n] + [zero(e.args[0].ty.element, m.dtype) for _ in range(n - len(old))]
    m.store(e.args[0], new, None)
    return None


def reserve(m: Any, e: Any, a: list) -> None:
    _uniform(m, e)
    return None
