"""Transparency in the reference (reference/composite.py): surfaces behind a shader's
``Oi < 1`` composited front to back along the eye ray, as Cycles' transparent() closure
and RenderMan's hider do; against Cycles in tests/test_render_compare.py."""

from __future__ import annotations

import numpy as np
import pytest

from rsl_bridge.api import translate_text
from rsl_bridge.reference.composite import composite
from rsl_bridge.reference.images import evaluate_image
from rsl_bridge.scenes import get_scene, shade_scene

SPHERE = get_scene("sphere")


def _layers(body: str, size: int = 24, max_layers: int = 8):
    tr = translate_text(f"surface see()\n{{\n{body}\n}}\n", "see.sl")
    assert tr.shader is not None
    first = shade_scene(SPHERE, size, size)

    def shade(p):
        return evaluate_image(tr.shader, [], p)

    def behind(p):
        return shade_scene(SPHERE, size, size, behind=p)

    return composite(shade, first, behind, max_layers), first, behind(first)


def test_half_transparent_sphere_shows_its_far_side() -> None:
    # front faces red, back faces (seen through the front) green, each half opaque
    (img, layers), first, back = _layers(
        "float front = (N . I) < 0;\nOi = 0.5;\nCi = Oi * color(front, 1 - front, 0);")
    assert layers == 2
    hit = first["hit"]
    assert back["hit"][hit].all() and not back["hit"][~hit].any()
    np.testing.assert_allclose(img["Ci"][hit], np.array([[0.5, 0.25, 0.0]]).repeat(hit.sum(), 0), atol=1e-9)
    assert not img["Ci"][~hit].any()


def test_opaque_shaders_shade_one_layer() -> None:
    (img, layers), first, _ = _layers("Ci = color(1, 0, 0);")
    assert layers == 1 and np.all(img["Ci"][first["hit"]] == [1, 0, 0])


def test_colour_opacity_and_the_depth_limit() -> None:
    body = "Oi = color(0, 0.5, 1);\nCi = Oi * 0.8;"
    (img, _), first, _ = _layers(body)
    hit = first["hit"]
    # red: transparent, nothing behind the far side; green: 0.4 + 0.5 * 0.4; blue: opaque
    np.testing.assert_allclose(img["Ci"][hit], np.array([[0.0, 0.6, 0.8]]).repeat(hit.sum(), 0), atol=1e-9)
    (one, layers), _, _ = _layers(body, max_layers=1)
    assert layers == 1
    np.testing.assert_allclose(one["Ci"][hit], np.array([[0.0, 0.4, 0.8]]).repeat(hit.sum(), 0), atol=1e-9)


def test_back_surfaces_keep_their_own_orientation_and_derivatives() -> None:
    first = shade_scene(SPHERE, 16, 16)
    back = shade_scene(SPHERE, 16, 16, behind=first)
    h = back["hit"]
    assert np.all(np.sum(back["N"][h] * back["I"][h], -1) > 0)  # facing away from the eye
    far = np.linalg.norm(back["I"][h], axis=-1) > np.linalg.norm(first["I"][h], axis=-1)
    assert far.all()
    # the ray differential grows with the distance from the eye
    ratio = np.linalg.norm(back["DxP"][h], axis=-1) / np.linalg.norm(first["DxP"][h], axis=-1)
    dist = np.linalg.norm(back["I"][h], axis=-1) / np.linalg.norm(first["I"][h], axis=-1)
    assert ratio == pytest.approx(dist, rel=1e-9)
