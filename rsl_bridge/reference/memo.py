"""Results of pure functions of the reference evaluator's values, kept for one run.

The values are never changed in place (``values.py``), so a function of them that
depends on nothing else (``normalize``, a cone test, a negation) gives the same result
for the same argument objects. ``diffuse()`` and ``specular()`` of one shader run each
light once (the light cache in ``lighting.py``) and then compute the same ``-L``, cone
test and ``normalize(L)`` of it: a :class:`Memo` computes each once.

Contract: :meth:`Memo.get` ``(name, fn, *args)`` returns ``fn(*args)``; an array or list
argument is matched by identity (the memo holds it, so its id is not reused), any other
by type and value. At most ``size`` results are kept, the oldest dropped first.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any


def _key(value: Any) -> tuple:
    if isinstance(value, str | int | float | bool | type(None)):
        return (type(value), value)
    return (id(value),)


class Memo:
    """The last ``size`` results of pure functions, by function name and arguments."""

    def __init__(self, size: int = 16) -> None:
        self.size = size
        self._results: dict[tuple, tuple[tuple, Any]] = {}

    def get(self, name: str, fn: Callable[..., Any], *args: Any) -> Any:
        """``fn(*args)``, computed once for the same ``name`` and arguments."""
        key = (name, *(_key(a) for a in args))
        hit = self._results.get(key)
        if hit is not None:
            return hit[1]
        value = fn(*args)
        if len(self._results) >= self.size:
            del self._results[next(iter(self._results))]
        self._results[key] = (args, value)
        return value
