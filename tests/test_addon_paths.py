"""Shader paths relative to the .blend: a project folder moved as a whole still reloads,
and a missing source gives a clear message (no traceback). One child bpy process runs
the session as an artist would (save, import, move the folder, reopen, reload, delete);
this process never imports bpy."""

from __future__ import annotations

import importlib.util
import shutil
from pathlib import Path

import pytest
from blender_session import OPERATOR_CALL, run_session

from rsl_bridge.blender.settings import blend_relative

ROOT = Path(__file__).resolve().parents[1]
SEED = ROOT / "tests" / "seed"

SESSION = r'''
import json, shutil, sys
ROOT, TMP = sys.argv[1:3]
sys.path.insert(0, ROOT)
import bpy
import rsl_bridge
rsl_bridge.register()

''' + OPERATOR_CALL + r'''

def select(name):
    obj = bpy.context.scene.objects[name]
    for o in bpy.context.scene.objects:
        o.select_set(o == obj)
    bpy.context.view_layer.objects.active = obj
    return obj

def rsl_node():
    mat = bpy.context.scene.objects["plane"].active_material
    return next(n for n in mat.node_tree.nodes if n.bl_idname == "ShaderNodeScript")

out = {}
proj = TMP + "/project"
bpy.ops.wm.open_mainfile(filepath=ROOT + "/sample_blends/plane.blend")
bpy.ops.wm.save_as_mainfile(filepath=proj + "/scene.blend")
select("plane")
out["import"] = op(bpy.ops.rsl_bridge.import_shader, filepath=proj + "/shaders/plastic.sl",
                   include_dirs=proj + "/inc;" + TMP + "/outside")
st = rsl_node().rsl_bridge
out["stored"] = [st.filepath, st.include_dirs]
bpy.ops.wm.save_mainfile()

# the whole project folder moves; the copy of the shader there gets a new Kd default
shutil.move(proj, TMP + "/moved")
src = TMP + "/moved/shaders/plastic.sl"
text = open(src).read().replace("Kd=.5", "Kd=.75")
open(src, "w").write(text)
bpy.ops.wm.open_mainfile(filepath=TMP + "/moved/scene.blend")
select("plane")
out["reload_moved"] = op(bpy.ops.rsl_bridge.reload_shader)
node = rsl_node()
out["kd_after_move"] = node.inputs["Kd"].default_value
text_before = node.script.as_string()

# the source is deleted: a clear message, nothing changes
import os
os.remove(src)
out["reload_missing"] = op(bpy.ops.rsl_bridge.reload_shader)
out["text_unchanged"] = rsl_node().script.as_string() == text_before

# saving elsewhere re-expresses the paths: absolute outside the new folder ...
bpy.ops.wm.save_as_mainfile(filepath=TMP + "/elsewhere/scene.blend")
out["saved_elsewhere"] = rsl_node().rsl_bridge.filepath
# ... and relative again when saved above the shader
bpy.ops.wm.save_as_mainfile(filepath=TMP + "/moved/scene2.blend")
out["saved_back"] = rsl_node().rsl_bridge.filepath
print("RESULT" + json.dumps(out))
'''


@pytest.fixture(scope="module")
def session(tmp_path_factory: pytest.TempPathFactory) -> dict:
    if importlib.util.find_spec("bpy") is None:
        pytest.skip("bpy is not installed in this Python")
    tmp = tmp_path_factory.mktemp("paths")
    (tmp / "project" / "shaders").mkdir(parents=True)
    (tmp / "project" / "inc").mkdir()
    (tmp / "outside").mkdir()
    (tmp / "elsewhere").mkdir()
    shutil.copy(SEED / "plastic.sl", tmp / "project" / "shaders" / "plastic.sl")
    out, proc = run_session(SESSION, ROOT, tmp, cwd=tmp)
    out["tmp"] = str(tmp)
    out["stderr"] = proc.stderr + proc.stdout
    return out


def test_blend_relative(tmp_path: Path) -> None:
    (tmp_path / "a").mkdir()
    assert blend_relative(str(tmp_path / "a" / "x.sl"), str(tmp_path)) == "//a/x.sl"
    assert blend_relative(str(tmp_path / "x.sl"), str(tmp_path / "a")) == str(tmp_path / "x.sl")
    assert blend_relative(str(tmp_path / "x.sl"), None) == str(tmp_path / "x.sl")
    assert blend_relative("//kept.sl", str(tmp_path)) == "//kept.sl"


@pytest.mark.bpy
def test_paths_below_the_blend_are_stored_relative(session) -> None:
    assert session["import"] == ["FINISHED"]
    path, dirs = session["stored"]
    assert path == "//shaders/plastic.sl"
    assert dirs.split(";") == ["//inc", str(Path(session["tmp"]) / "outside")]


@pytest.mark.bpy
def test_moved_project_folder_reloads(session) -> None:
    assert session["reload_moved"] == ["FINISHED"]
    assert session["kd_after_move"] == pytest.approx(0.75)  # read from the moved copy


@pytest.mark.bpy
def test_missing_source_is_a_clear_message(session) -> None:
    (message,) = session["reload_missing"]
    assert message.startswith("ERROR: ")
    assert "plastic.sl" in message and "does not exist" in message
    assert "Set the node's Source" in message
    assert session["text_unchanged"]
    assert "Traceback" not in session["stderr"]


@pytest.mark.bpy
def test_save_as_re_expresses_the_paths(session) -> None:
    tmp = Path(session["tmp"])
    assert session["saved_elsewhere"] == str((tmp / "moved" / "shaders" / "plastic.sl").resolve())
    assert session["saved_back"] == "//shaders/plastic.sl"
