"""Small things an artist meets in the add-on, and the ambient rule, each seen in a real
bpy session (a child process; this one never imports bpy):

- several files imported at once onto a selection keep every material on the objects;
- the sample .blend files open with their mesh selected and active (an import right
  after opening fills its material, no orphan);
- the extension and a source checkout registered together: disabling either never raises;
- a disk area light in exact mode gives a visible warning (import log and the node's panel:
  it is sampled as the square of its area), and becomes an `arealight`;
- RSL ``time`` follows the frame (the node's ``rsl_time_in`` input is driven);
- the world: exact mode takes its colour as RSL's ambient light; physical mode lets the
  world light the closures and the ambient term is 0 (rendered both ways).
"""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from blender_session import OPERATOR_CALL

ROOT = Path(__file__).resolve().parents[1]
SEED = ROOT / "tests" / "seed"
SAMPLES = ("plane", "patch", "sphere", "lights", "displace")

AMBIENT_SL = """\
surface ambdiff(float Kd = 1)
{
    Oi = Os;
    Ci = Os * Cs * (ambient() + Kd * diffuse(faceforward(normalize(N), I)));
}
"""
TIME_OSL = """\
shader timed(float rsl_time_in = 0, output closure color Cout = 0)
{
    Cout = color(rsl_time_in, 0.25, 0) * emission();
}
"""

SESSION = r'''
import json, sys
ROOT, SEED, TMP = sys.argv[1:4]
sys.path.insert(0, ROOT)
import bpy
import numpy as np
import rsl_bridge
rsl_bridge.register()
from rsl_bridge.blender import scenes as S
from rsl_bridge.blender import ui
from rsl_bridge.blender.lights import drive_time
from rsl_bridge.blender.shader_node import apply_osl

''' + OPERATOR_CALL + r'''

def orphans():
    return sorted(m.name for m in bpy.data.materials if m.users == 0)

def script_node(mat):
    return next(n for n in mat.node_tree.nodes if n.bl_idname == "ShaderNodeScript")

def hit_mean(tag):
    c = S.render_passes(f"{TMP}/{tag}.exr")["Combined"]
    np.save(f"{TMP}/{tag}.npy", c)
    hit = c[..., 3] > 0.5
    return [float(c[..., :3][hit].mean()), int(hit.sum())]

out = {}
# the sample files open with their mesh selected and active
out["samples"] = {}
for name in ("plane", "patch", "sphere", "lights", "displace"):
    bpy.ops.wm.open_mainfile(filepath=f"{ROOT}/sample_blends/{name}.blend")
    active = bpy.context.view_layer.objects.active
    out["samples"][name] = [active.name if active else None,
                            sorted(o.name for o in bpy.context.selected_objects)]

# a script's import right after opening a sample: the mesh's own material, no orphan
bpy.ops.wm.open_mainfile(filepath=ROOT + "/sample_blends/plane.blend")
out["script_import"] = op(bpy.ops.rsl_bridge.import_shader, filepath=SEED + "/plastic.sl")
plane = bpy.context.scene.objects["plane"]
out["script_import_material"] = [plane.active_material.name, orphans()]

# several files at once onto a selection with no active object (new materials)
bpy.ops.wm.open_mainfile(filepath=ROOT + "/sample_blends/plane.blend")
bpy.context.view_layer.objects.active = None
files = [{"name": n} for n in ("plastic.sl", "ramp.sl", "band.sl")]
out["multi_import"] = op(bpy.ops.rsl_bridge.import_shader, directory=SEED, files=files)
plane = bpy.context.scene.objects["plane"]
out["multi"] = [[s.material.name if s.material else None for s in plane.material_slots],
                orphans()]

# a disk area light in exact mode: a warning in the log and in the node's panel (it is
# sampled as the square of its area); the rig holds an arealight
bpy.ops.wm.open_mainfile(filepath=ROOT + "/sample_blends/plane.blend")
bpy.ops.object.light_add(type="AREA", location=(0.0, 0.0, 3.0))
bpy.context.active_object.name = "softbox"
bpy.context.active_object.data.shape = "DISK"
plane = bpy.context.scene.objects["plane"]
for o in bpy.context.scene.objects:
    o.select_set(o == plane)
bpy.context.view_layer.objects.active = plane
print("MARK area import")
out["area_import"] = op(bpy.ops.rsl_bridge.import_shader, filepath=SEED + "/plastic.sl")
out["notes_exact"] = ui.mode_notes(bpy.context.scene, "exact")
out["notes_physical"] = ui.mode_notes(bpy.context.scene, "physical")
from rsl_bridge.blender.lights import rig_from_scene
from rsl_bridge.diagnostics import Reporter
rep = Reporter()
out["area_rig"] = [(l.shader, round(l.params.get("width", 0), 4)) for l in
                   rig_from_scene(bpy.context.scene, reporter=rep)[0].lights]
out["area_codes"] = [d.code for d in rep.items]

# RSL time follows the frame: a node with the rsl_time_in input, driven
bpy.ops.wm.open_mainfile(filepath=ROOT + "/sample_blends/plane.blend")
scene = bpy.context.scene
scene.render.resolution_x = scene.render.resolution_y = 16
plane = scene.objects["plane"]
node = apply_osl(plane.active_material, open(TMP + "/timed.osl").read(), "surface", "timed")
out["time_driven"] = drive_time(plane.active_material, node)
scene.render.fps, scene.render.fps_base = 24, 1.0
scene.frame_set(12)
out["time_12"] = [node.inputs["rsl_time_in"].default_value, hit_mean("time12")]
scene.frame_set(36)
out["time_36"] = [node.inputs["rsl_time_in"].default_value, hit_mean("time36")]

# the ambient rule: the key light off, the world 0.05; exact then physical
for mode in ("exact", "physical"):
    bpy.ops.wm.open_mainfile(filepath=ROOT + "/sample_blends/plane.blend")
    scene = bpy.context.scene
    scene.render.resolution_x = scene.render.resolution_y = 32
    scene.objects["key"].hide_render = True
    out[mode + "_import"] = op(bpy.ops.rsl_bridge.import_shader, filepath=TMP + "/ambdiff.sl",
                               mode=mode)
    mat = scene.objects["plane"].active_material
    node = script_node(mat)
    drivers = mat.node_tree.animation_data.drivers
    paths = {fc.data_path for fc in drivers}
    index = [i for i, s in enumerate(node.inputs) if s.identifier == "world_intensity"]
    out[mode + "_world"] = {
        "intensity": node.inputs["world_intensity"].default_value,
        "colour": list(node.inputs["world_lightcolor"].default_value)[:3],
        "intensity_driven": any(p.endswith(f"inputs[{index[0]}].default_value") for p in paths),
    }
    scene.cycles.samples = 1 if mode == "exact" else 64
    out[mode + "_render"] = hit_mean("amb_" + mode)
    scene.world.node_tree.nodes["Background"].inputs[1].default_value = 0.0
    out[mode + "_dark_world"] = hit_mean("amb_dark_" + mode)
print("RESULT" + json.dumps(out))
'''


def run(script: str, tmp: Path, *args: str, env: dict | None = None
        ) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", script, *args], capture_output=True,
                          text=True, timeout=400, cwd=tmp, env=env)


@pytest.fixture(scope="module")
def session(tmp_path_factory: pytest.TempPathFactory) -> dict:
    if importlib.util.find_spec("bpy") is None:
        pytest.skip("bpy is not installed in this Python")
    tmp = tmp_path_factory.mktemp("small")
    (tmp / "ambdiff.sl").write_text(AMBIENT_SL)
    (tmp / "timed.osl").write_text(TIME_OSL)
    proc = run(SESSION, tmp, str(ROOT), str(SEED), str(tmp))
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT")]
    if proc.returncode != 0 or not lines:
        pytest.fail(f"Blender session failed ({proc.returncode}):\n{proc.stdout[-3000:]}\n"
                    f"{proc.stderr[-4000:]}")
    out = json.loads(lines[-1][len("RESULT"):])
    out["stdout"] = proc.stdout
    return out


@pytest.mark.bpy
def test_sample_blends_have_their_mesh_selected_and_active(session) -> None:
    for name in SAMPLES:
        assert session["samples"][name] == [name, [name]], name


@pytest.mark.bpy
def test_script_import_after_opening_a_sample_leaves_no_orphan(session) -> None:
    assert session["script_import"] == ["FINISHED"]
    assert session["script_import_material"] == ["RSL", []]


@pytest.mark.bpy
def test_several_files_onto_a_selection_keep_every_material(session) -> None:
    assert session["multi_import"] == ["FINISHED"]
    slots, orphans = session["multi"]
    assert slots == ["plastic", "ramp", "band"]  # the first in the active slot, then added
    # only the placeholder the first file replaced in the active slot has no users (as
    # when assigning any material in Blender); none of the imported ones
    assert orphans == ["RSL"]


@pytest.mark.bpy
def test_area_light_warning_in_exact_mode(session) -> None:
    assert session["area_import"] == ["FINISHED"]
    log = session["stdout"].split("MARK area import", 1)[1]
    assert "Warning: area light 'softbox': exact mode samples its disk as the rectangle" in log
    assert any(n.startswith("area light 'softbox'") for n in session["notes_exact"])
    # Blender's default area size is 1: a disk of diameter 1 as a square of side sqrt(pi)/2
    assert ["arealight", 0.8862] in session["area_rig"]
    assert "W4009" in session["area_codes"]
    assert session["notes_physical"] == [
        "The world lights the scene; RSL ambient() is 0 (not counted twice)"]


@pytest.mark.bpy
def test_rsl_time_follows_the_frame(session) -> None:
    assert session["time_driven"]
    (t12, (r12, n12)), (t36, (r36, _)) = session["time_12"], session["time_36"]
    assert t12 == pytest.approx(0.5, abs=1e-6) and t36 == pytest.approx(1.5, abs=1e-6)
    assert n12 > 50
    # the rendered red channel is the time: mean of (t, 0.25, 0) over the hit pixels
    assert r12 == pytest.approx((0.5 + 0.25) / 3, abs=1e-4)
    assert r36 == pytest.approx((1.5 + 0.25) / 3, abs=1e-4)


@pytest.mark.bpy
def test_exact_mode_takes_the_world_as_ambient(session) -> None:
    assert session["exact_import"] == ["FINISHED"]
    world = session["exact_world"]
    assert world["intensity"] == pytest.approx(1.0) and world["intensity_driven"]
    assert world["colour"] == pytest.approx([0.05] * 3)
    mean, hits = session["exact_render"]
    assert hits > 100
    assert mean == pytest.approx(0.05, abs=1e-5)  # ambient() only: the key light is off
    assert session["exact_dark_world"][0] == pytest.approx(0.0, abs=1e-6)  # strength driven


@pytest.mark.bpy
def test_physical_mode_lets_the_world_light_and_drops_ambient(session) -> None:
    assert session["physical_import"] == ["FINISHED"]
    world = session["physical_world"]
    assert world["intensity"] == 0.0 and not world["intensity_driven"]
    mean, hits = session["physical_render"]
    assert hits > 100
    # the world of radiance 0.05 lights the white diffuse closure to about 0.05; counting
    # the ambient emission as well would give about 0.10
    assert 0.04 < mean < 0.06, mean
    assert session["physical_dark_world"][0] < 0.002  # the light came from the world


DUAL = r"""
import sys, traceback
import bpy
bpy.context.preferences.use_preferences_save = False
bpy.ops.extensions.package_install_files(filepath=sys.argv[1], repo="user_default",
                                         enable_on_install=True)
import rsl_bridge
rsl_bridge.register()
steps = []
for which in sys.argv[2:]:
    try:
        if which == "ext":
            bpy.ops.preferences.addon_disable(module="bl_ext.user_default.rsl_bridge")
        else:
            rsl_bridge.unregister()
        steps.append([which, "ok", hasattr(bpy.types, "RSL_BRIDGE_OT_import_shader")])
    except Exception as exc:
        steps.append([which, "raised: " + str(exc)[:300], None])
print("RESULT", __import__("json").dumps(steps))
"""


@pytest.mark.bpy
@pytest.mark.parametrize("order", [("ext", "checkout"), ("checkout", "ext")])
def test_extension_and_checkout_disable_in_any_order(tmp_path: Path, order) -> None:
    if importlib.util.find_spec("bpy") is None:
        pytest.skip("bpy is not installed in this Python")
    from rsl_bridge.build_extension import build

    zip_path = build(ROOT, tmp_path / "dist")
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(tmp_path / "user"), PYTHONPATH=str(ROOT))
    proc = run(DUAL, tmp_path, str(zip_path), *order, env=env)
    line = next((ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT")), None)
    assert proc.returncode == 0 and line, proc.stderr[-3000:]
    steps = json.loads(line[len("RESULT"):])
    assert [s[1] for s in steps] == ["ok", "ok"], steps
    # the copy registered first (the extension) holds the operators until it is disabled
    assert steps[0][2] is (order[0] == "checkout") and steps[1][2] is False
    assert "another copy of the add-on is registered" in proc.stderr
    assert "Traceback" not in proc.stderr

