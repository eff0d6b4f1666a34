"""Renderer profiles (rsl_bridge/profiles.py): ``specular()``'s exponent follows the
renderer a shader was tuned on, in the CLI, the OSL, the reference and the add-on."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rsl_bridge.api import Options, translate_file
from rsl_bridge.cli import rsl2osl_main
from rsl_bridge.profiles import PROFILES
from rsl_bridge.reference.images import evaluate_scene

SEED = Path(__file__).resolve().parent / "seed"
PLASTIC = SEED / "plastic.sl"
HAS_BPY = importlib.util.find_spec("bpy") is not None


def test_profiles_table() -> None:
    assert {n: p.specular_exponent for n, p in PROFILES.items()} == {
        "rispec": 1.0, "prman": 1.0, "bmrt": 8.0, "aqsis": 8.0, "pixie": 10.0}


def test_cli_profile_changes_the_specular_exponent(capsys) -> None:
    assert rsl2osl_main(["--profile", "pixie", "-o", "-", str(PLASTIC)]) == 0
    osl = capsys.readouterr().out
    assert "roughness_local / 10.0" in osl or "roughness / 10.0" in osl, osl[-3000:]
    assert rsl2osl_main(["--profile", "nope", "-o", "-", str(PLASTIC)]) == 2


def test_the_reference_follows_the_profile() -> None:
    """bmrt's specular(N, V, r) is RISpec's with roughness r / 8: the reference under
    the profile equals the RISpec reference with the roughness given as r / 8."""
    bmrt = evaluate_scene(translate_file(PLASTIC, Options(profile="bmrt")), "sphere", 32)
    spec = evaluate_scene(translate_file(PLASTIC), "sphere", 32,
                          params={"roughness": 0.1 / 8})
    rispec = evaluate_scene(translate_file(PLASTIC), "sphere", 32)
    np.testing.assert_allclose(bmrt["Ci"], spec["Ci"], rtol=0, atol=1e-12)
    # a tighter, dimmer-edged highlight: the profiles give visibly different pictures
    assert np.abs(bmrt["Ci"] - rispec["Ci"]).max() > 0.05


@pytest.mark.bpy
@pytest.mark.skipif(not HAS_BPY, reason="needs the bpy module")
def test_cycles_agrees_with_the_reference_under_a_profile(tmp_path: Path) -> None:
    from rsl_bridge.compare import compare

    cmp = compare(PLASTIC, "sphere", "exact", 1, 48, out_dir=tmp_path,
                  options=Options(profile="aqsis"))
    assert cmp.report["passes"], cmp.report["max_abs_error"]
    assert np.ptp(cmp.reference) > 0.1


_ADDON = r"""
import json, sys
import bpy
import rsl_bridge
rsl_bridge.register()
bpy.ops.mesh.primitive_uv_sphere_add()
out = {}
for profile in ("rispec", "bmrt"):
    bpy.ops.rsl_bridge.import_shader(filepath=sys.argv[1], profile=profile, target="NEW")
    mat = bpy.context.active_object.active_material
    node = next(n for n in mat.node_tree.nodes if n.bl_idname == "ShaderNodeScript")
    out[profile] = [node.rsl_bridge.profile, node.script.as_string()]
print("RESULT " + json.dumps(out))
"""


@pytest.mark.bpy
@pytest.mark.skipif(not HAS_BPY, reason="needs the bpy module")
def test_the_add_on_node_keeps_its_profile() -> None:
    proc = subprocess.run([sys.executable, "-c", _ADDON, str(PLASTIC)], capture_output=True,
                          text=True, timeout=300)
    line = next((ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT ")), None)
    assert line is not None, proc.stdout[-2000:] + proc.stderr[-2000:]
    out = json.loads(line[7:])
    assert out["bmrt"][0] == "bmrt" and out["rispec"][0] == "rispec"
    assert "/ 8.0" in out["bmrt"][1] and "/ 8.0" not in out["rispec"][1]
