"""An uberlight-style light shader (tests/shaders/lights/barnlight.sl: a smooth-edged
cone, barn doors, a near cut-on, a distance falloff) in both modes: in exact mode Cycles
runs it inside the surface as the reference does; in physical mode the Blender lamp's
node tree runs it (rsl_bridge/osl/lamp.py) and Cycles' closures see it."""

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


def test_physical_mode_drops_nothing_of_the_barn_doors(tmp_path: Path) -> None:
    """The lamp runs the light's own code (rsl_bridge/osl/lamp.py): no W4003."""
    tr = translate_file(MATTE, Options(mode="physical"), lights=_rig(tmp_path))
    assert tr.ok and [d.code for d in tr.diagnostics] == []
    assert "diffuse(Nf)" in tr.osl and "rsl_light_barnlight" not in tr.osl


@pytest.mark.bpy
def test_physical_mode_lights_the_closures_with_the_barn_doors(tmp_path: Path) -> None:
    """Physical mode: Cycles' diffuse closure lit by the lamp whose node tree runs
    barnlight.sl agrees with the reference (exact RSL semantics) as closely as exact
    mode does: measured max 3.6e-6 at 1 sample, 64 x 64 (bound 1e-4)."""
    from rsl_bridge.compare import compare

    cmp = compare(MATTE, "plane", "physical", 1, 64, lights=_rig(tmp_path), out_dir=tmp_path)
    assert cmp.report["passes"] and cmp.report["max_abs_error"] < 1e-4, cmp.report
    assert cmp.reference.max() > 0.2 and (cmp.reference.max(axis=-1) < 1e-6).sum() > 500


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
