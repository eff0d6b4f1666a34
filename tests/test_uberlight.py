"""An uberlight-style light shader (tests/shaders/lights/barnlight.sl: a smooth-edged
cone, barn doors, a near cut-on, a distance falloff) in both modes: in exact mode Cycles
runs it as the reference does; in physical mode its lamp cannot, and W4003 says so."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rsl_bridge.api import Options, translate_file

TESTS = Path(__file__).parent
BARN = TESTS / "shaders" / "lights" / "barnlight.sl"
MATTE = TESTS / "shaders" / "matte.sl"


def _rig(tmp_path: Path) -> Path:
    rig = tmp_path / "rig.toml"
    rig.write_text(f'[[light]]\nname = "barn"\nshader = "{BARN}"\n')
    return rig


def test_physical_mode_names_the_dropped_light(tmp_path: Path) -> None:
    tr = translate_file(MATTE, Options(mode="physical"), lights=_rig(tmp_path))
    assert tr.ok
    (w,) = [d for d in tr.diagnostics if d.code == "W4003"]
    assert w.args["light"] == "barn" and "barnlight.sl" in w.args["dropped"]


@pytest.mark.bpy
def test_exact_mode_renders_the_barn_doors_as_the_reference(tmp_path: Path) -> None:
    from rsl_bridge.compare import compare

    cmp = compare(MATTE, "plane", "exact", 1, 64, lights=_rig(tmp_path), out_dir=tmp_path)
    assert cmp.report["passes"], cmp.report
    from rsl_bridge.scenes import get_scene, shade_scene

    plane = shade_scene(get_scene("plane"), 64, 64)["hit"].any(axis=0)
    lit = (cmp.reference.max(axis=-1) > 0.02).any(axis=0)
    # the barn doors cut the beam narrower than the plane, on both sides
    on = np.flatnonzero(lit)
    assert lit.sum() < plane.sum() - 6
    assert on.min() > np.flatnonzero(plane).min() and on.max() < np.flatnonzero(plane).max()
    assert np.abs(cmp.cycles - cmp.reference).max() < 1e-4
