"""rsl_bridge.reference.memo: a pure function's result is computed once per argument
objects (arrays by identity, numbers by value), and the memo stays bounded."""

from __future__ import annotations

import numpy as np

from rsl_bridge.reference.memo import Memo


def test_same_objects_compute_once_and_equal_copies_again() -> None:
    calls: list[int] = []

    def neg(v: np.ndarray) -> np.ndarray:
        calls.append(1)
        return -v

    memo = Memo()
    a = np.arange(3.0)
    first = memo.get("neg", neg, a)
    assert memo.get("neg", neg, a) is first and len(calls) == 1
    assert np.array_equal(memo.get("neg", neg, a.copy()), first) and len(calls) == 2
    assert memo.get("other", neg, a) is not first and len(calls) == 3


def test_numbers_match_by_value_and_the_memo_is_bounded() -> None:
    memo = Memo(size=4)
    a = np.ones(2)
    assert memo.get("scale", np.multiply, a, 0.5) is memo.get("scale", np.multiply, a, 0.5)
    assert not np.array_equal(memo.get("scale", np.multiply, a, 2.0),
                              memo.get("scale", np.multiply, a, 0.5))
    for k in range(10):
        memo.get("scale", np.multiply, a, float(k))
    assert len(memo._results) == 4
