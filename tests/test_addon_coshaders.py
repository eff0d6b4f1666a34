"""Co-shaders chosen in the add-on (rsl_bridge/blender/coshader_files.py), headless, in one
child bpy process (this one never imports bpy): tests/shaders/coshaders/patterned.sl is
imported into sample_blends/plane.blend with the real operators; Add Co-shader names
stripes.sl "pattern" on the node and re-translates (the stripes appear, as the reference
evaluates them); bad input changes nothing; the panel lists it; the list survives saving
and reopening the project in another folder (the file is stored '//'-relative); Remove
makes the surface plain again."""

from __future__ import annotations

import importlib.util
import shutil
from pathlib import Path

import numpy as np
import pytest
from blender_session import OPERATOR_CALL, PANEL_RECORDER, run_session

ROOT = Path(__file__).resolve().parents[1]
COSHADERS = ROOT / "tests" / "shaders" / "coshaders"

SESSION = r'''
import json, shutil, sys
ROOT, TMP = sys.argv[1:3]
sys.path.insert(0, ROOT)
import bpy
import numpy as np
import rsl_bridge
rsl_bridge.register()
from rsl_bridge.blender import scenes as S
from rsl_bridge.blender import ui
from rsl_bridge.blender.coshader_files import stored
from rsl_bridge.blender.lights import rig_from_scene

''' + PANEL_RECORDER + r'''

''' + OPERATOR_CALL + r'''

def the_node():
    mat = bpy.context.scene.objects["plane"].active_material
    return mat, next(n for n in mat.node_tree.nodes if n.bl_idname == "ShaderNodeScript")

def render(tag):
    np.save(f"{TMP}/{tag}.npy", S.render_passes(f"{TMP}/{tag}.exr")["Combined"])

def add(mat, node, handle, path):
    return op(bpy.ops.rsl_bridge.add_coshader, material=mat.name, node=node.name,
              handle=handle, filepath=path)

out = {}
PROJ = TMP + "/project"
bpy.ops.wm.open_mainfile(filepath=ROOT + "/sample_blends/plane.blend")
scene = bpy.context.scene
scene.render.resolution_x = scene.render.resolution_y = 32
plane = scene.objects["plane"]
for o in scene.objects:
    o.select_set(o == plane)
bpy.context.view_layer.objects.active = plane
bpy.ops.wm.save_as_mainfile(filepath=PROJ + "/project.blend")
out["import"] = op(bpy.ops.rsl_bridge.import_shader, filepath=PROJ + "/patterned.sl")
mat, node = the_node()
out["plain_osl"] = node.script.as_string()
render("plain")
out["add"] = add(mat, node, "pattern", PROJ + "/co/stripes.sl")
mat, node = the_node()
out["stored"] = stored(node)
out["sockets"] = [s.identifier for s in node.inputs]
out["osl"] = node.script.as_string()
out["bad_handle"] = add(mat, node, "2 x", PROJ + "/co/stripes.sl")
out["bad_file"] = add(mat, node, "other", PROJ + "/co/nothing.sl")
out["twice"] = add(mat, node, "pattern", PROJ + "/co/stripes.sl")
out["no_class"] = add(mat, node, "other", PROJ + "/patterned.sl")  # E3031: no class
mat, node = the_node()
out["stored_after_bad"] = stored(node)
out["osl_after_bad"] = node.script.as_string()
Layout.calls = []
ui.draw_coshaders(Layout(), bpy.context, mat, node)
out["drawn"] = Layout.calls
out["rig"] = rig_from_scene(scene)[0].to_toml()
render("with")
bpy.ops.wm.save_mainfile()
# the project folder moves: the '//'-relative co-shader is found in its new place
shutil.copytree(PROJ, TMP + "/moved")
shutil.rmtree(PROJ)
bpy.ops.wm.open_mainfile(filepath=TMP + "/moved/project.blend")
mat, node = the_node()
out["reopened"] = stored(node)
out["reload"] = op(bpy.ops.rsl_bridge.reload_shader, material=mat.name, node=node.name)
mat, node = the_node()
out["reloaded_osl"] = node.script.as_string()
render("moved")
out["remove"] = op(bpy.ops.rsl_bridge.remove_coshader, material=mat.name, node=node.name,
                   index=0)
mat, node = the_node()
out["after_remove"] = stored(node)
out["removed_osl"] = node.script.as_string()
render("removed")
print("RESULT" + json.dumps(out, default=str))
'''


@pytest.fixture(scope="module")
def session(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, Path]:
    if importlib.util.find_spec("bpy") is None:
        pytest.skip("bpy is not installed in this Python")
    tmp = tmp_path_factory.mktemp("coshaders")
    (tmp / "project" / "co").mkdir(parents=True)
    shutil.copy(COSHADERS / "patterned.sl", tmp / "project" / "patterned.sl")
    shutil.copy(COSHADERS / "stripes.sl", tmp / "project" / "co" / "stripes.sl")
    result, _proc = run_session(SESSION, ROOT, tmp, cwd=tmp)
    return result, tmp


pytestmark = pytest.mark.bpy


def test_add_coshader_retranslates_with_it(session) -> None:
    out, _ = session
    assert out["import"] == ["FINISHED"] and "pattern_tint" not in out["plain_osl"]
    assert out["add"] == ["FINISHED"]
    assert out["stored"] == {"pattern": "//co/stripes.sl"}  # relative to the .blend
    assert "pattern_tint" in out["osl"]  # the co-shader's method, compiled in
    assert {"pattern_freq", "pattern_ink"} <= set(out["sockets"])  # its parameters


def test_bad_input_is_an_error_that_changes_nothing(session) -> None:
    out, tmp = session
    assert out["bad_handle"][0].startswith("ERROR") and "is not a name" in out["bad_handle"][0]
    assert "nothing.sl is not a file" in out["bad_file"][0]
    assert "already present" in out["twice"][0]
    assert out["no_class"][0].startswith("ERROR") and "E3031" in out["no_class"][0]
    assert out["stored_after_bad"] == out["stored"] and out["osl_after_bad"] == out["osl"]


def test_the_panel_lists_the_coshader_with_add_and_remove(session) -> None:
    out, _ = session
    labels = [c[1] for c in out["drawn"] if c[0] == "label"]
    assert "Co-shaders" in labels and "pattern: //co/stripes.sl (found)" in labels
    ops = [c[1] for c in out["drawn"] if c[0] == "operator"]
    assert ops == ["rsl_bridge.remove_coshader", "rsl_bridge.add_coshader"]


def test_the_list_survives_saving_and_a_moved_project(session) -> None:
    out, tmp = session
    assert out["reopened"] == {"pattern": "//co/stripes.sl"}
    assert out["reload"] == ["FINISHED"] and "pattern_tint" in out["reloaded_osl"]
    assert np.array_equal(np.load(tmp / "moved.npy"), np.load(tmp / "with.npy"))


def test_remove_makes_the_handle_null_again(session) -> None:
    out, tmp = session
    assert out["remove"] == ["FINISHED"] and out["after_remove"] == {}
    assert "pattern_tint" not in out["removed_osl"]
    assert np.allclose(np.load(tmp / "removed.npy"), np.load(tmp / "plain.npy"), atol=1e-6)


@pytest.mark.parametrize(("tag", "coshaders"), [("with", True), ("plain", False)])
def test_the_render_is_what_the_reference_evaluates(session, tag: str, coshaders: bool) -> None:
    """The add-on's renders (plane.blend, 32 x 32, 1 sample) against the reference run
    with the scene's rig and the same co-shaders (tests/test_coshaders.py does this for
    rsl2osl --coshader); the stripes part the two pictures."""
    from rsl_bridge.api import Options, translate_file
    from rsl_bridge.compare import metrics
    from rsl_bridge.diagnostics import Reporter
    from rsl_bridge.pipeline import light_shaders
    from rsl_bridge.reference.images import evaluate_image, scene_info
    from rsl_bridge.rig import Rig
    from rsl_bridge.scenes import get_scene, shade_scene

    out, tmp = session
    rig = Rig.from_toml_text(out["rig"])
    opts = Options(coshaders={"pattern": COSHADERS / "stripes.sl"} if coshaders else {})
    tr = translate_file(COSHADERS / "patterned.sl", opts, lights=rig)
    assert tr.ok and tr.shader is not None
    scene = get_scene("plane")
    points = shade_scene(scene, 32, 32)
    ref = evaluate_image(tr.shader, light_shaders(rig, Reporter()), points,
                         scene=scene_info(scene, 32, 32))["Ci"]
    picture = np.load(tmp / f"{tag}.npy")[..., :3]
    m = metrics(picture, ref)
    assert m["passes"] and m["max_abs_error"] < 1e-4, m
    other = np.load(tmp / f"{'plain' if coshaders else 'with'}.npy")[..., :3]
    assert np.abs(picture - other).max() > 0.05
