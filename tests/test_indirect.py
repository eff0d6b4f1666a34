"""Indirect light, which only physical mode models: on the ``wall`` scene a narrow spot
lights the wall alone; the floor in front of it is lit by light bounced off the wall.
Exact mode and the reference evaluator compute direct light only (RSL's illuminance
loops see lights, not other surfaces): their floor is black. Physical mode's floor is
lit. The difference is the indirect light, labelled so in bench/trade.py, not an error
of either mode."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rsl_bridge.compare import compare
from rsl_bridge.scenes import get_scene, shade_scene, wall_rig

pytestmark = pytest.mark.bpy
MATTE = Path(__file__).parent / "shaders" / "matte.sl"
SIZE = 32


def test_only_physical_mode_lights_the_floor_by_the_wall(tmp_path: Path) -> None:
    points = shade_scene(get_scene("wall"), SIZE, SIZE)
    floor = points["hit"] & (np.abs(points["P"][..., 2]) < 1e-6)
    wall = points["hit"] & (np.abs(points["P"][..., 1] - 1.0) < 1e-6)
    assert floor.sum() > 100 and wall.sum() > 50
    exact = compare(MATTE, "wall", "exact", 1, SIZE, lights=wall_rig(), out_dir=tmp_path / "e")
    assert exact.report["passes"]
    assert exact.reference[floor].max() < 1e-6, "the spot reaches the wall only"
    assert exact.reference[wall].max() > 0.5
    phys = compare(MATTE, "wall", "physical", 64, SIZE, lights=wall_rig(),
                   out_dir=tmp_path / "p", filter_width=0.01)
    lum = phys.cycles.mean(axis=-1)
    assert lum[floor].mean() > 0.01, lum[floor].mean()  # the bounce off the wall
    # the wall's own light is the same light in both modes (its brightest pixels)
    top = exact.reference[wall].mean(axis=-1) > 0.5
    ratio = lum[wall][top].mean() / exact.reference[wall].mean(axis=-1)[top].mean()
    assert 0.9 < ratio < 1.2, ratio
