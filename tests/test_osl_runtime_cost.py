"""What Cycles' OSL runtime optimiser leaves of a translation (docs/cycles.md, "What a
shader costs per render"): one render with OSL's debug listing on (``OSL_OPTIONS=debug=2``)
prints every layer of the shader group after optimisation, which OSL's JIT compiles again
on every render. Checks the forms the writer emits so that less is left: no
``transparent()`` closure where Oi folds to 1, and no conversion layer between the UV Map
node and the shader's UV input; a shader with Oi below 1 keeps its closure."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from blender_session import run_session

from rsl_bridge.api import translate_file, translate_text

ROOT = Path(__file__).resolve().parents[1]

RENDER = r"""
import json, sys
import bpy
from rsl_bridge.blender import render
from rsl_bridge.rig import Rig
render.setup_osl_path()
scene = render.open_scene("sphere", Rig.from_toml(sys.argv[2]), 8)
render.set_passes(scene, False)
scene.render.threads_mode, scene.render.threads = "FIXED", 1  # listings not interleaved
obj = render.shaded_object(scene)
mat, node = render.make_script_material("probe", open(sys.argv[1]).read())
linked = render.link_uv_maps(mat, node, [obj])
render.assign_material(obj, mat)
bpy.ops.render.render(write_still=False, scene=scene.name)
print("RESULT" + json.dumps({"linked": linked}))
"""


def optimised_layers(osl: str, rig_toml: str, tmp_path: Path) -> tuple[dict, dict[str, str]]:
    """Render ``osl`` on the sphere; the session's result and, per layer name, the
    listing OSL printed after optimising it (every group of the render)."""
    (tmp_path / "probe.osl").write_text(osl)
    (tmp_path / "rig.toml").write_text(rig_toml)
    env = dict(os.environ, OSL_OPTIONS="debug=2")
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])
    result, proc = run_session(RENDER, tmp_path / "probe.osl", tmp_path / "rig.toml",
                               cwd=tmp_path, env=env)
    layers: dict[str, str] = {}
    name = None
    for line in (proc.stderr + proc.stdout).splitlines():
        if line.startswith(("After optimizing layer", "Before optimizing layer")):
            after = line.startswith("After")
            name = line.split('"')[1] if after else None
            if after:
                layers[name] = ""
        elif name is not None:
            layers[name] += line + "\n"
    return result, layers


def _closures(listing: str) -> list[str]:
    return [ln.split('("')[1].split('")')[0] for ln in listing.splitlines()
            if ": closure " in ln and '("' in ln]


@pytest.mark.bpy
def test_an_opaque_uv_shader_leaves_no_transparency_and_no_conversion(tmp_path: Path
                                                                       ) -> None:
    tr = translate_file(ROOT / "tests" / "seed" / "band.sl")
    result, layers = optimised_layers(tr.osl, tr.rig.to_toml(), tmp_path)
    assert result["linked"], "the sphere's UV map should be linked to rsl_uv_in"
    assert any(n.startswith("node_uvmap") for n in layers), list(layers)
    assert not [n for n in layers if n.startswith("node_convert")], list(layers)
    ours = [listing for listing in layers.values() if listing.startswith("Shader Band\n")]
    assert len(ours) == 1, list(layers)
    assert _closures(ours[0]) == ["emission"]


@pytest.mark.bpy
def test_a_translucent_shader_keeps_its_transparent_closure(tmp_path: Path) -> None:
    tr = translate_text("surface half() { Oi = 0.25 + 0.5 * s; Ci = Oi * Cs; }\n",
                        "half.sl")
    assert tr.ok and tr.osl is not None
    _, layers = optimised_layers(tr.osl, tr.rig.to_toml(), tmp_path)
    ours = [listing for listing in layers.values() if listing.startswith("Shader half\n")]
    assert len(ours) == 1, list(layers)
    assert sorted(_closures(ours[0])) == ["emission", "transparent"]
