"""Transparency in the reference: surfaces composited front to back along each eye ray.

Contract
- The OSL writer emits ``Ci * emission() + (1 - Oi) * transparent()``: where a surface's
  ``Oi`` is below 1, Cycles' camera ray goes on through it with its throughput times
  ``1 - Oi`` and adds what the next surface emits; the film is transparent (black)
  behind the last one. RenderMan's hider composites the same way ("over", front to
  back, Ci premultiplied by Oi): ``C = sum_k T_k Ci_k``, ``T_0 = 1``,
  ``T_(k+1) = T_k (1 - Oi_k)``, per colour channel.
- :func:`composite` shades the first surface, then the next surface behind it along the
  same eye ray (``scenes.shade_scene(..., behind=...)``) wherever the transmittance is
  not yet 0, up to ``max_layers`` surfaces (Cycles' transparent bounce limit: Blender's
  default ``transparent_max_bounces`` = 8; the built-in scenes never need more than 2).
  An opaque shader (``Oi = 1`` everywhere) costs nothing extra: one layer is shaded.
- A back surface is shaded with its own globals: the eye ray's hit P, RSL's N and Ng in
  the surface's own orientation (facing away from the eye on a sphere's far side), and
  derivatives seeded at its distance from the eye (Cycles' ray differential grows along
  the ray through transparent surfaces the same way).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

#: Blender's default Cycles ``transparent_max_bounces`` (the render harness keeps it).
TRANSPARENT_MAX_BOUNCES = 8


def composite(evaluate: Callable[[dict], dict], first: dict,
              behind: Callable[[dict], dict],
              max_layers: int = TRANSPARENT_MAX_BOUNCES) -> tuple[dict[str, Any], int]:
    """Front-to-back composite (module docstring). ``evaluate(points)`` -> images with
    ``Ci``, ``Oi``, ``nonfinite`` (``images.evaluate_image``); ``behind(points)`` -> the
    next surfaces' points. Returns ({"Ci", "nonfinite"}, the number of layers shaded).
    Where a ray leaves the scene behind a transparent surface the film adds nothing."""
    points = first
    got = evaluate(points)
    total = np.asarray(got["Ci"], np.float64).copy()
    trans = 1.0 - np.asarray(got["Oi"], np.float64)
    trans[~np.asarray(points["hit"], bool)] = 0.0
    bad = np.asarray(got["nonfinite"], bool).copy()
    layers = 1
    while layers < max_layers:
        open_ = np.abs(trans).max(axis=-1) > 0
        if not open_.any():
            break
        points = behind(points)
        live = np.asarray(points["hit"], bool) & open_
        if not live.any():
            break
        got = evaluate({**points, "hit": live})
        total += trans * np.asarray(got["Ci"], np.float64)
        bad |= np.asarray(got["nonfinite"], bool)
        trans = np.where(live[..., None], trans * (1.0 - np.asarray(got["Oi"], np.float64)),
                         0.0)
        layers += 1
    return {"Ci": total, "nonfinite": bad}, layers
