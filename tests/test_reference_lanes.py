"""rsl_bridge.reference.lanes: float-triple arithmetic with long inner loops gives
numpy's own result, bit for bit and dtype for dtype."""

from __future__ import annotations

import numpy as np
import pytest

from rsl_bridge.reference.lanes import binary, dot3, repeat3, select3

N = 257
RNG = np.random.default_rng(7)
SHAPES = {"float": (N, 1), "triple": (N, 3), "uniform": (3,), "scalar": ()}
UFUNCS = [np.add, np.subtract, np.multiply, np.divide]


def _value(kind: str, dtype: type) -> np.ndarray | float:
    if kind == "scalar":
        return 0.75
    v = RNG.standard_normal(SHAPES[kind]).astype(dtype)
    v.reshape(-1)[:2] = 0.0  # zeros: 0 / 0, x / 0 and signed zeros
    return v


@pytest.mark.parametrize("ufunc", UFUNCS)
@pytest.mark.parametrize("left", sorted(SHAPES))
@pytest.mark.parametrize("right", sorted(SHAPES))
@pytest.mark.parametrize("dtypes", [(np.float64, np.float64), (np.float32, np.float64),
                                    (np.float32, np.float32)])
def test_binary_is_numpys_result(ufunc: np.ufunc, left: str, right: str,
                                 dtypes: tuple[type, type]) -> None:
    a, b = _value(left, dtypes[0]), _value(right, dtypes[1])
    with np.errstate(all="ignore"):
        want, got = ufunc(a, b), binary(ufunc, a, b)
    assert np.shape(got) == np.shape(want)
    assert np.asarray(got).dtype == np.asarray(want).dtype
    assert np.array_equal(got, want, equal_nan=True)


def test_repeat3_and_select3() -> None:
    t = RNG.standard_normal(N)
    assert np.array_equal(repeat3(t), np.repeat(t[:, None], 3, axis=1))
    assert repeat3(t).flags.c_contiguous
    mask = t > 0
    new, old = RNG.standard_normal((N, 3)), np.array([1.0, 2.0, 3.0])
    assert np.array_equal(select3(mask, new, old), np.where(mask[:, None], new, old))
    assert np.array_equal(select3(mask, old, new), np.where(mask[:, None], old, new))


def test_dot3_sums_x_plus_z_then_y_and_agrees_with_einsum() -> None:
    a, b = RNG.standard_normal((N, 3)), RNG.standard_normal((N, 3))
    p = a * b
    assert np.array_equal(dot3(a, b), (p[:, 0] + p[:, 2]) + p[:, 1])
    # einsum's own order may differ on another SIMD width: agreement to rounding
    scale = np.abs(p).sum(axis=1)
    assert np.all(np.abs(dot3(a, b) - np.einsum("ij,ij->i", a, b)) <= 4e-16 * scale)
    a32, b32 = a.astype(np.float32), b.astype(np.float32)
    assert np.array_equal(dot3(a32, b32), np.einsum("ij,ij->i", a32, b32))

