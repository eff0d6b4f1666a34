"""The reference's pixel filter (reference/pixelfilter.py): Cycles' Blackman-Harris with
Blender's width doubled, applied to a supersampled picture; and that with it the matte
error against Cycles falls as the samples per pixel grow (tests/test_render_compare.py)."""

from __future__ import annotations

import numpy as np
import pytest

from rsl_bridge.reference import pixelfilter as pf
from rsl_bridge.scenes import get_scene, shade_scene


def test_blackman_harris_support_and_shape() -> None:
    d = np.linspace(-2, 2, 401)
    w = pf.blackman_harris(d, 1.5)
    assert w[np.abs(d) > 1.5].max() == 0.0  # support 2 * 1.5 = 3 pixels
    assert w.argmax() == 200 and w.max() == pytest.approx(1.0, abs=1e-12)
    assert np.allclose(w, w[::-1])
    assert pf.blackman_harris(np.array([1.5]), 1.5)[0] == pytest.approx(6e-5, abs=1e-4)


def test_filter_keeps_constants_and_smooths_an_edge() -> None:
    k = 8
    flat = np.full((10 * k, 12 * k, 3), 0.25)
    assert np.allclose(pf.filter_image(flat, k), 0.25)
    edge = np.zeros((4 * k, 16 * k))
    edge[:, 8 * k:] = 1.0  # the edge between pixel 7 and pixel 8
    row = pf.filter_image(edge, k)[0]
    assert np.all(np.diff(row) >= 0) and row[0] == 0 and row[-1] == 1
    assert row[7] + row[8] == pytest.approx(1.0, abs=1e-9)  # symmetric about the edge
    assert row[6] < 1e-3 < 0.05 < row[7] < 0.5  # the filter reaches 1.5 pixels


def test_exact_width_is_the_pixel_centre() -> None:
    assert not pf.needs_supersampling(pf.EXACT_WIDTH)
    assert pf.needs_supersampling(pf.DEFAULT_WIDTH)


def test_supersampled_scene_keeps_the_pixel_derivatives() -> None:
    sc = get_scene("sphere")
    base = shade_scene(sc, 16, 16)
    fine = shade_scene(sc, 16, 16, supersample=4)
    assert fine["P"].shape == (64, 64, 3)
    # the footprint is one pixel of the 16 px picture, not one sub-sample
    r_base = np.linalg.norm(base["DxP"][8, 8])
    r_fine = np.linalg.norm(fine["DxP"][33, 33])
    assert r_fine == pytest.approx(r_base, rel=0.02)
    cover = pf.filter_image(fine["hit"].astype(float), 4)
    assert cover.shape == (16, 16) and 0 < cover[8, 3] < 1  # a silhouette pixel
