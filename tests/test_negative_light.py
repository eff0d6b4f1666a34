"""Negative light: with the exact-comparison settings (1 sample, the 0.01-pixel filter,
float EXR) a negative Ci passes through ``emission()`` to the picture unchanged, channel
by channel (measured; docs/numerics.md). An earlier note said Cycles changed such pixels;
these probes are why it no longer does."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from rsl_bridge.api import translate_text

CASES = {"red": (-0.5, 0.25, 0.1), "green": (0.3, -0.2, 0.6), "blue": (0.2, 0.4, -0.7),
         "all": (-0.3, -0.2, -0.1), "large": (-5.0, 2.0, 1.0)}


@pytest.mark.bpy
@pytest.mark.skipif(importlib.util.find_spec("bpy") is None, reason="needs the bpy module")
@pytest.mark.parametrize("name", sorted(CASES))
def test_negative_channels_reach_the_exr_unchanged(name: str, tmp_path: Path) -> None:
    from rsl_bridge.blender.client import render_subprocess

    c = CASES[name]
    tr = translate_text(f"surface n() {{ Ci = color({c[0]}, {c[1]}, {c[2]}); Oi = 1; }}", "n.sl")
    out = render_subprocess(tr.osl, "plane", tr.rig, resolution=16, samples=1,
                            out_dir=tmp_path, passes=False)
    img = np.asarray(out["combined"])[..., :3]
    np.testing.assert_allclose(img[8, 8], c, rtol=0, atol=1e-6)
