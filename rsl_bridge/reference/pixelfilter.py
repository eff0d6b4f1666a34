"""Cycles' pixel filter for the reference evaluator's images.

Contract
- With more than one sample per pixel, Cycles integrates each pixel over its pixel filter:
  the sample offsets from the pixel centre are drawn, x and y independently, from the
  filter's 1D importance table, so a pixel converges to the integral of the picture under
  the separable filter ``w(dx) w(dy)`` (Cycles' film.cpp; its first sample sits at the
  pixel centre). The default is Blackman-Harris with Blender's "filter width" 1.5 pixels,
  which Cycles doubles for this filter: the support is ``W = 2 * 1.5 = 3`` pixels,
  ``w(d) = 0.35875 - 0.48829 cos(a) + 0.14128 cos(2a) - 0.01168 cos(3a)``,
  ``a = 2 pi (d / W + 1/2)`` for ``|d| <= W / 2``, 0 beyond. Measured (bpy 5.0.1, matte
  on the sphere, 32 px, 1024 spp): this filter leaves an RMSE of 6e-4 against Cycles;
  supports of 2.8 or 3.2 pixels leave 2e-3, the undoubled 1.5 leaves 1.7e-2.
- :func:`filter_image` does the same integral by quadrature: the reference evaluates the
  picture at ``K x K`` sub-pixel sample points per pixel (``scenes.shade_scene(...,
  supersample=K)``: sub-pixel centres, the derivatives still those of one whole pixel)
  and each output pixel is the ``w``-weighted mean of the sub-samples within the filter's
  support, its own and its neighbours'. Sub-samples outside the picture are left out (the
  weights are renormalised), unlike Cycles, whose rays there see the scene; the built-in
  scenes have empty borders.
- A width below one sub-pixel (the exact comparisons' 0.01) is the pixel centre:
  :func:`needs_supersampling` says whether to supersample at all.
"""

from __future__ import annotations

import math

import numpy as np

#: Cycles' default pixel filter and width (pixels).
DEFAULT_FILTER = "BLACKMAN_HARRIS"
DEFAULT_WIDTH = 1.5
#: The filter width the exact comparisons render with (samples at the pixel centre).
EXACT_WIDTH = 0.01
#: Sub-samples per pixel and axis for the filtered reference.
DEFAULT_SUPERSAMPLE = 8


def support(width: float) -> float:
    """The Blackman-Harris filter's full support for Blender's filter width (doubled)."""
    return 2.0 * width


def blackman_harris(d: np.ndarray, width: float) -> np.ndarray:
    """Cycles' Blackman-Harris weight at offsets ``d`` (pixels) for Blender's filter
    ``width`` (support ``2 width``), 0 outside."""
    full = support(width)
    a = 2.0 * math.pi * (np.asarray(d, np.float64) / full + 0.5)
    w = 0.35875 - 0.48829 * np.cos(a) + 0.14128 * np.cos(2 * a) - 0.01168 * np.cos(3 * a)
    return np.where(np.abs(d) <= 0.5 * full, w, 0.0)


def needs_supersampling(width: float, supersample: int = DEFAULT_SUPERSAMPLE) -> bool:
    """Whether the filter reaches past one sub-sample (else: the pixel centre)."""
    return support(width) * supersample > 1.0


def _taps(k: int, width: float) -> tuple[np.ndarray, np.ndarray]:
    """Sub-pixel indices relative to the pixel's first sub-sample, and their weights."""
    reach = int(math.ceil(0.5 * support(width))) + 1
    idx = np.arange(-reach * k, (reach + 1) * k)
    offsets = (idx + 0.5) / k - 0.5  # sub-sample centre - pixel centre, in pixels
    w = blackman_harris(offsets, width)
    keep = w > 0
    return idx[keep], w[keep]


def filter_axis(img: np.ndarray, k: int, width: float, axis: int) -> np.ndarray:
    """Filter and downsample ``img`` by ``k`` along ``axis`` (0 or 1)."""
    img = np.moveaxis(img, axis, 0)
    n = img.shape[0] // k
    idx, w = _taps(k, width)
    out = np.zeros((n,) + img.shape[1:])
    norm = np.zeros(n)
    base = np.arange(n) * k
    for i, wi in zip(idx, w, strict=True):
        src = base + i
        ok = (src >= 0) & (src < img.shape[0])
        out[ok] += wi * img[src[ok]]
        norm[ok] += wi
    shape = (n,) + (1,) * (img.ndim - 1)
    out /= np.where(norm > 0, norm, 1.0).reshape(shape)
    return np.moveaxis(out, 0, axis)


def filter_image(img: np.ndarray, k: int, width: float = DEFAULT_WIDTH) -> np.ndarray:
    """``(H k, W k[, C])`` sub-sample picture -> ``(H, W[, C])`` filtered one."""
    return filter_axis(filter_axis(np.asarray(img, np.float64), k, width, 0), k, width, 1)
