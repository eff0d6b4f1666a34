"""How ``compare`` judges Cycles' picture against the reference: the tolerance, hard edges
and float32 overflow.

Contract (numpy only; the pictures are ``(H, W, 3)`` float arrays)
- Tolerance (OSL's test suite): a comparison passes when at most 0.02% of the values are
  off by more than 0.004 and none by more than 0.01. A value's error is
  ``|cycles - reference| / max(1, |reference|)``: absolute up to 1, relative above (a
  float32 value near 1e30 cannot agree to 0.004 absolute; to 1e-7 relative it can).
- Hard edges: where a shader thresholds (step, bands, comparisons, ``mod``), the pixel's
  value can depend on rounding. The reference is evaluated three times: in float64 (the
  judge), in float32 (the machine's dtype option, as Cycles computes) and in float64 on
  the inputs rounded to float32 (the shading points as Cycles holds them). An *edge
  pixel* is one where either variant differs from the float64 picture by more than the
  tolerance (0.004 on some channel). At an edge pixel Cycles is judged against the
  nearest of the three; edge pixels are counted (``edge_pixels``, and
  ``edge_pixels_unmatched``: those where none of the three is within 0.004) and drawn in
  compare.png, never left out silently.
- float32 overflow: a pixel where the float32 evaluation produced inf or NaN (a 1e39
  literal, ``(1e20 * s)^2``) while float64 stayed finite. Cycles writes 0 in the channels
  that overflowed (measured: ``color((1e20 s)^2 / 1e38, 0, 0.5)`` comes out (0, 0, 0.5)),
  as the float32 evaluation's sanitised outputs do. Such
  pixels are reported as ``float32_overflow_pixels`` (count and the first few (row,
  column)s) and judged against the float32 picture, and are not edge pixels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

FAIL_THRESHOLD = 0.004
FAIL_FRACTION = 0.0002
HARD_THRESHOLD = 0.01
#: How many overflow pixels the report names.
NAMED_PIXELS = 10


def errors(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Per-value error of ``a`` (Cycles) against ``b`` (reference): absolute up to
    |b| = 1, relative above."""
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    return np.abs(a - b) / np.maximum(1.0, np.abs(b))


def metrics(a: np.ndarray, b: np.ndarray, mask: np.ndarray | None = None,
            diff: np.ndarray | None = None) -> dict[str, Any]:
    """Error statistics of ``a`` against ``b`` (over ``mask``'s pixels when given);
    ``diff``: per-value errors already judged (else :func:`errors`)."""
    if diff is None:
        diff = errors(a, b)
    if mask is not None:
        diff = diff[mask]
    diff = diff.reshape(-1)
    if diff.size == 0:
        return {"rmse": 0.0, "max_abs_error": 0.0, "psnr": math.inf,
                "fraction_over_tolerance": 0.0, "values": 0, "passes": True}
    rmse = float(np.sqrt(np.mean(diff ** 2)))
    over = float(np.mean(diff > FAIL_THRESHOLD))
    worst = float(diff.max())
    return {
        "rmse": rmse,
        "max_abs_error": worst,
        "mean_abs_error": float(diff.mean()),
        "psnr": float(20 * math.log10(1.0 / rmse)) if rmse > 0 else math.inf,
        "fraction_over_tolerance": over,
        "fraction_over_hard": float(np.mean(diff > HARD_THRESHOLD)),
        "values": int(diff.size),
        "passes": bool(over <= FAIL_FRACTION and worst <= HARD_THRESHOLD),
    }


@dataclass
class Judgement:
    """The judged per-value errors and the pixel classes (``(H, W)`` masks)."""

    diff: np.ndarray
    edge: np.ndarray
    overflow: np.ndarray
    unmatched: np.ndarray

    def report(self) -> dict[str, Any]:
        rows, cols = np.nonzero(self.overflow)
        return {
            "edge_pixels": int(self.edge.sum()),
            "edge_pixels_unmatched": int(self.unmatched.sum()),
            "float32_overflow_pixels": int(self.overflow.sum()),
            "float32_overflow_examples": [[int(r), int(c)] for r, c in
                                          list(zip(rows, cols, strict=True))[:NAMED_PIXELS]],
            "edge_rule": "edge pixel: the float32 reference or the float64 reference on "
                         f"float32-rounded inputs differs by > {FAIL_THRESHOLD}; judged "
                         "against the nearest of the three",
        }


def judge(cycles: np.ndarray, ref64: np.ndarray, variants: list[np.ndarray],
          overflow: np.ndarray | None = None) -> Judgement:
    """Judge ``cycles`` against ``ref64`` with the edge and overflow rules (module
    docstring); ``variants``: the float32 and rounded-input pictures (float32 first);
    ``overflow``: the pixels where the float32 evaluation was not finite."""
    shape = ref64.shape[:2]
    base = errors(cycles, ref64)
    if overflow is None:
        overflow = np.zeros(shape, bool)
    overflow = overflow & (np.abs(ref64).max(axis=-1) > 0)
    edge = np.zeros(shape, bool)
    for v in variants:
        edge |= errors(v, ref64).max(axis=-1) > FAIL_THRESHOLD
    edge &= ~overflow
    best = base
    for v in variants:
        alt = errors(cycles, v)
        better = alt.max(axis=-1) < best.max(axis=-1)
        best = np.where(better[..., None], alt, best)
    diff = np.where((edge | overflow)[..., None], best, base)
    unmatched = edge & (diff.max(axis=-1) > FAIL_THRESHOLD)
    return Judgement(diff, edge, overflow, unmatched)
