"""The Blender add-on, driven through its operators as a user would, in a child bpy process.

One child process runs the whole session (import a seed shader into a sample scene, change
a socket, link another, reload, edit the source, move and recolour lights, add and remove
lights, give a light an RSL light shader, a translation error, a displacement shader) and
records what it saw as JSON plus the rendered pixels (32 x 32, 1 sample per pixel) as .npy
files; the tests below check that record. Other child processes install the extension zip
into a fresh Blender user folder and run scripts/batch_render.py. This process never
imports bpy.
"""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from blender_session import OPERATOR_CALL, run_session

from rsl_bridge.blender.light_map import Binding, driver_specs, light_shader_params
from rsl_bridge.blender.settings import find_shader, parse_defines, split_paths

ROOT = Path(__file__).resolve().parents[1]
SEED = ROOT / "tests" / "seed"

needs_bpy = pytest.mark.skipif(importlib.util.find_spec("bpy") is None,
                               reason="bpy is not installed in this Python")

LIGHT_SL = """\
light mylight(float intensity = 30; color lightcolor = color(1, 0.5, 0.25);
              point from = point "shader" (0, 0, 4))
{
    illuminate(from) {
        Cl = intensity * lightcolor / (L . L);
    }
}
"""
WAVE_SL = """\
displacement wave(float Km = 0.1; float freq = 2)
{
    P += Km * sin(freq * 6.2831853 * s) * normalize(N);
    N = calculatenormal(P);
}
"""

DEFS_SL = """\
#include "tint.h"
surface defs()
{
#ifdef RED
    Ci = TINT * color(1, 0, 0);
#else
    Ci = TINT * color(0, 0, 1);
#endif
    Oi = 1;
}
"""

SESSION = r'''
import json, os, shutil, sys
ROOT, SEED, TMP = sys.argv[1:4]
sys.path.insert(0, ROOT)
import bpy
import numpy as np
import rsl_bridge
out = {}
rsl_bridge.register()  # the package's own register(), as test_package_register checks
from rsl_bridge.blender import scenes as S
from rsl_bridge.blender.importer import DIAGNOSTICS_TEXT

def render(tag):
    c = S.render_passes(f"{TMP}/{tag}.exr")["Combined"]
    np.save(f"{TMP}/{tag}.npy", c)
    return c

def select(obj):
    for o in bpy.context.scene.objects:
        o.select_set(o == obj)
    bpy.context.view_layer.objects.active = obj

''' + OPERATOR_CALL + r'''

def value(socket):
    v = socket.default_value
    return [float(x) for x in v] if hasattr(v, "__len__") else float(v)

def sockets(node):
    return {s.identifier: {"name": s.name, "value": value(s), "linked": s.is_linked}
            for s in node.inputs if hasattr(s, "default_value")}

def script_node(mat):
    return next(n for n in mat.node_tree.nodes if n.bl_idname == "ShaderNodeScript")

def flush():
    bpy.context.evaluated_depsgraph_get().update()

plastic = TMP + "/plastic.sl"
shutil.copy(SEED + "/plastic.sl", plastic)
bpy.ops.wm.open_mainfile(filepath=ROOT + "/sample_blends/plane.blend")
scene = bpy.context.scene
scene.render.resolution_x = scene.render.resolution_y = 32
scene.render.engine = "BLENDER_EEVEE"
scene.cycles.shading_system = False
plane = scene.objects["plane"]
select(plane)

# 1. import into the plane's material (its Diffuse BSDF stays beside the Script node)
out["import"] = op(bpy.ops.rsl_bridge.import_shader, filepath=plastic)
mat = plane.active_material
node = script_node(mat)
out["after_import"] = {
    "material": mat.name, "nodes": sorted(n.bl_idname for n in mat.node_tree.nodes),
    "surface_from": [l.from_socket.identifier for l in mat.node_tree.links
                     if l.to_node.bl_idname == "ShaderNodeOutputMaterial"],
    "engine": scene.render.engine, "device": scene.cycles.device,
    "osl": scene.cycles.shading_system, "text": node.script.name,
    "text_has_osl": "shader plastic" in node.script.as_string(),
    "sockets": sockets(node), "order": [s.identifier for s in node.inputs],
    "drivers": sorted({fc.data_path for fc in mat.node_tree.animation_data.drivers}),
    "simple": all(fc.driver.is_simple_expression for fc in mat.node_tree.animation_data.drivers),
    "source": node.rsl_bridge.filepath, "mode": node.rsl_bridge.mode,
}
from rsl_bridge.blender.lights import rig_from_scene
out["scene_rig"] = rig_from_scene(scene)[0].to_toml()
render("a")

# 2. the user changes Kd and links a Value node into Ks
node.inputs["Kd"].default_value = 1.0
val = mat.node_tree.nodes.new("ShaderNodeValue")
val.outputs[0].default_value = 0.25
mat.node_tree.links.new(val.outputs[0], node.inputs["Ks"])
render("b")

# 3. reload, source unchanged: the edits survive
out["reload1"] = op(bpy.ops.rsl_bridge.reload_shader)
node = script_node(mat)
out["after_reload1"] = sockets(node)
render("c")

# 4. the source changes on disk: Ka's default, a new parameter, Ks removed
text = open(plastic).read()
text = text.replace("float Ks=.5, Kd=.5, Ka=1,", "float Kd=.5, Ka=.5, gain=1,")
text = text.replace("specularcolor * Ks *", "specularcolor * 0.5 *")
text = text.replace("Ci = Os *", "Ci = gain * Os *")
open(plastic, "w").write(text)
out["reload2"] = op(bpy.ops.rsl_bridge.reload_shader)
out["after_reload2"] = sockets(node)
out["order2"] = [s.identifier for s in node.inputs]
out["drivers2"] = sorted({fc.data_path for fc in mat.node_tree.animation_data.drivers})
out["driver_targets2"] = sorted({fc.data_path.split("inputs[")[1].split("]")[0]
                                 for fc in mat.node_tree.animation_data.drivers})
render("d")

# 5. edit the source inside Blender (a text block), then reload
out["edit"] = op(bpy.ops.rsl_bridge.edit_source)
src_text = bpy.data.texts[node.rsl_bridge.source_text]
src_text.from_string(src_text.as_string().replace("gain=1,", "gain=2,"))
out["reload3"] = op(bpy.ops.rsl_bridge.reload_shader)
out["gain_after_text_edit"] = value(node.inputs["gain"])
node.rsl_bridge.source_text = ""

# 6. lights: move, recolour, brighten
key = scene.objects["key"]
key.location = (2.0, 2.0, 4.0)
flush()
out["key_from"] = value(node.inputs["key_from"])
render("e")
out["rig_e"] = rig_from_scene(scene)[0].to_toml()
out["params_e"] = {s.identifier: value(s) for s in node.inputs
                   if hasattr(s, "default_value") and not s.is_linked
                   and not s.identifier.startswith(("key_", "fill_", "rsl_", "world"))}
out["source_e"] = open(plastic).read()
key.data.color = (1.0, 0.2, 0.2)
key.data.energy = 3000.0
flush()
out["key_lightcolor"] = value(node.inputs["key_lightcolor"])
out["key_intensity"] = value(node.inputs["key_intensity"])
render("f")
scene.world.node_tree.nodes["Background"].inputs[0].default_value = (0.2, 0.3, 0.4, 1.0)
flush()
out["world_lightcolor"] = value(node.inputs["world_lightcolor"])
scene.world.node_tree.nodes["Background"].inputs[0].default_value = (0.05, 0.05, 0.05, 1.0)

# 7. add a sun, Sync Lights; then remove it again
bpy.ops.object.light_add(type="SUN", location=(0.0, 0.0, 3.0))
sun = bpy.context.active_object
sun.data.energy = 2.0
select(plane)
out["sync_add"] = op(bpy.ops.rsl_bridge.sync_lights)
out["with_sun"] = sorted(s.identifier for s in node.inputs if s.identifier.startswith("Sun"))
render("g")
bpy.data.objects.remove(sun)
out["sync_remove"] = op(bpy.ops.rsl_bridge.sync_lights)
out["without_sun"] = sorted(s.identifier for s in node.inputs if s.identifier.startswith("Sun"))
out["kd_after_syncs"] = value(node.inputs["Kd"])

# 8. an RSL light shader on the key light, its parameters in the light's panel
light_path = TMP + "/mylight.sl"
select(key)
key.rsl_light.shader = light_path
out["load_params"] = op(bpy.ops.rsl_bridge.load_light_params)
out["panel"] = {p.name: p.kind for p in key.rsl_light.params}
select(plane)
out["sync_file_light"] = op(bpy.ops.rsl_bridge.sync_lights)
flush()
out["file_light_sockets"] = {k: v for k, v in sockets(node).items() if k.startswith("key_")}
render("h")
key.rsl_light.params["intensity"].value_float = 90.0
flush()
out["file_light_intensity"] = value(node.inputs["key_intensity"])
render("i")

# 9. include paths and -D defines, kept by Reload; the UI draws with existing properties
out["defs_import"] = op(bpy.ops.rsl_bridge.import_shader, filepath=TMP + "/src/defs.sl",
                        include_dirs=TMP + "/inc", defines="RED", target="NEW")
dnode = script_node(plane.active_material)
out["defs_reload"] = op(bpy.ops.rsl_bridge.reload_shader, material=plane.active_material.name,
                        node=dnode.name)
out["defs_settings"] = [dnode.rsl_bridge.include_dirs, dnode.rsl_bridge.defines]
render("defs")

class Layout:
    """Stands in for a UILayout: checks every property and operator the UI names."""
    def __getattr__(self, name):
        def call(*args, **kw):
            if name == "prop":
                assert hasattr(args[0], args[1]), args[1]
            if name == "operator":
                assert hasattr(bpy.types, "RSL_BRIDGE_OT_" + args[0].split(".", 1)[1]), args[0]
            if name == "template_list":
                assert hasattr(args[2], args[3]) and hasattr(args[4], args[5])
            return self
        return call

from types import SimpleNamespace
from rsl_bridge.blender import ui
ui.draw_rsl_panel(Layout(), bpy.context)
ui.menu_import(SimpleNamespace(layout=Layout()), bpy.context)
panel = SimpleNamespace(layout=Layout())
ui.RSL_PT_light.draw(panel, SimpleNamespace(object=key))
ui.RSL_UL_light_params.draw_item(None, bpy.context, Layout(), None, key.rsl_light.params[0],
                                 0, None, "")
out["ui_types"] = [hasattr(bpy.types, n) for n in ("RSL_FH_import", "RSL_PT_node_sidebar",
                   "RSL_PT_view3d_sidebar", "RSL_PT_light", "RSL_UL_light_params")]
out["menus"] = [ui.menu_import in bpy.types.TOPBAR_MT_file_import._dyn_ui_initialize(),
                ui.menu_node_add in bpy.types.NODE_MT_add._dyn_ui_initialize()]
select(plane)
plane.active_material = mat

# 10. a translation error leaves nothing behind but the diagnostics text
counts = lambda: [len(bpy.data.materials), len(bpy.data.texts) - (DIAGNOSTICS_TEXT in bpy.data.texts),
                  len(mat.node_tree.nodes)]
before = counts()
out["error_import"] = op(bpy.ops.rsl_bridge.import_shader,
                         filepath=SEED + "/errors/ward_c1.sl")
out["error_counts"] = [before, counts()]
out["diagnostics"] = bpy.data.texts[DIAGNOSTICS_TEXT].as_string() \
    if DIAGNOSTICS_TEXT in bpy.data.texts else ""

# 11. shader search path from the environment; a new material; replace
out["relative_import"] = op(bpy.ops.rsl_bridge.import_shader, filepath="plastic.sl", target="NEW")
out["relative_material"] = plane.active_material.name
out["replace_import"] = op(bpy.ops.rsl_bridge.import_shader, filepath=plastic, replace=True,
                           mode="physical")
out["replaced_nodes"] = sorted(n.bl_idname for n in plane.active_material.node_tree.nodes)

# 12. a displacement shader on the displace scene
bpy.ops.wm.open_mainfile(filepath=ROOT + "/sample_blends/displace.blend")
scene = bpy.context.scene
scene.render.resolution_x = scene.render.resolution_y = 32
obj = scene.objects["displace"]
select(obj)
out["displace_import"] = op(bpy.ops.rsl_bridge.import_shader, filepath=TMP + "/wave.sl")
dmat = obj.active_material
out["displace"] = {
    "method": dmat.displacement_method,
    "links": sorted(f"{l.from_socket.identifier}->{l.to_socket.name}" for l in dmat.node_tree.links),
}
passes = S.render_passes(TMP + "/disp.exr")
np.save(TMP + "/disp_pos.npy", passes["Position"])
print("RESULT" + json.dumps(out))
'''


@pytest.fixture(scope="module")
def session(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, Path]:
    if importlib.util.find_spec("bpy") is None:
        pytest.skip("bpy is not installed in this Python")
    tmp = tmp_path_factory.mktemp("addon")
    (tmp / "mylight.sl").write_text(LIGHT_SL)
    (tmp / "wave.sl").write_text(WAVE_SL)
    (tmp / "src").mkdir()
    (tmp / "inc").mkdir()
    (tmp / "src" / "defs.sl").write_text(DEFS_SL)
    (tmp / "inc" / "tint.h").write_text("#define TINT 0.5\n")
    env = dict(os.environ, RSL_BRIDGE_SHADER_PATH=str(SEED))
    out, proc = run_session(SESSION, ROOT, SEED, tmp, cwd=tmp, env=env)
    out["stdout"] = proc.stdout
    return out, tmp


def pixels(session: tuple[dict, Path], tag: str) -> np.ndarray:
    return np.load(session[1] / f"{tag}.npy")


def lit(rgba: np.ndarray) -> np.ndarray:
    hit = rgba[..., 3] > 0.5
    assert hit.sum() > 100
    rgb = rgba[..., :3][hit]
    assert rgb.max() > 0.05 and rgb.min() < 0.95 and rgb.std() > 0.01
    return rgb


# --- pure helpers (no bpy) -------------------------------------------------------------------


def test_defines_and_paths_parse() -> None:
    assert parse_defines("A B=2 -DC=x, D") == {"A": "1", "B": "2", "C": "x", "D": "1"}
    with pytest.raises(ValueError):
        parse_defines("1bad")
    assert split_paths(f"a;b{os.pathsep}c\n d ") == ["a", "b", "c", "d"]
    assert find_shader("plastic.sl", [str(SEED)]) == (SEED / "plastic.sl").resolve()
    assert find_shader("nope.sl", [str(SEED)]) is None


def test_driver_recipes_are_simple_expressions() -> None:
    point = Binding("key", "pointlight", "key", "POINT")
    (spec,) = driver_specs(point, "intensity", "float")
    assert spec.expression.startswith("e / 39.478") and spec.variables[0].path == "energy"
    assert [s.index for s in driver_specs(point, "from", "point")] == [0, 1, 2]
    sun = Binding("sun", "distantlight", "sun", "SUN")
    assert driver_specs(sun, "intensity", "float")[0].expression.startswith("e / 3.14159")
    assert len(driver_specs(sun, "to", "point")[0].variables) == 4
    spot = Binding("spot", "spotlight", "spot", "SPOT")
    assert driver_specs(spot, "conedeltaangle", "float")[0].expression == "b * s / 2"
    assert driver_specs(spot, "beamdistribution", "float") is None  # keeps the rig's value
    world = Binding("world", "ambientlight", None, "WORLD", "Background")
    assert "inputs[1]" in driver_specs(world, "intensity", "float")[0].variables[0].path
    panel = Binding("lamp", "/x/mylight.sl", "lamp", "POINT", panel={"intensity": "float"})
    assert driver_specs(panel, "intensity", "float") is None  # pushed by the panel instead
    assert driver_specs(panel, "from", "point")[0].variables[0].kind == "LOC"


def test_light_shader_params(tmp_path: Path) -> None:
    (tmp_path / "mylight.sl").write_text(LIGHT_SL)
    params, errors = light_shader_params(str(tmp_path / "mylight.sl"))
    assert errors == []
    assert params == [("intensity", "float", 30.0), ("lightcolor", "color", (1.0, 0.5, 0.25)),
                      ("from", "point", (0.0, 0.0, 4.0))]
    assert [p[0] for p in light_shader_params("spotlight")[0]] == ["beamdistribution"]
    assert light_shader_params("nosuch")[1]


# --- the user session ------------------------------------------------------------------------


@pytest.mark.bpy
def test_import_builds_a_live_script_node(session) -> None:
    out, _ = session
    assert out["import"] == ["FINISHED"]
    a = out["after_import"]
    assert a["material"] == "RSL"  # the plane's own material, its nodes kept
    assert "ShaderNodeBsdfDiffuse" in a["nodes"] and "ShaderNodeScript" in a["nodes"]
    assert a["surface_from"] == ["Cout"]
    assert (a["engine"], a["device"], a["osl"]) == ("CYCLES", "CPU", True)
    assert a["text"] == "plastic.osl" and a["text_has_osl"]
    s = a["sockets"]
    assert s["Ks"]["name"] == "Ks" and s["Ks"]["value"] == pytest.approx(0.5)
    assert s["roughness"]["value"] == pytest.approx(0.1)
    assert s["specularcolor"]["value"][:3] == [1.0, 1.0, 1.0]
    assert s["key_from"]["name"] == "key from"
    assert s["key_from"]["value"] == pytest.approx([-3.0, -4.0, 5.0])
    assert a["order"][:5] == ["Ks", "Kd", "Ka", "roughness", "specularcolor"]
    assert a["simple"] and len(a["drivers"]) >= 4  # key intensity/colour/from, world
    assert a["source"].endswith("plastic.sl") and a["mode"] == "exact"
    lit(pixels(session, "a"))


@pytest.mark.bpy
def test_driven_sockets_match_the_baked_rig_exactly(session, tmp_path: Path) -> None:
    """The add-on's picture (sockets driven by plane.blend's lights) equals render_osl's
    with the same rig baked into the shader's defaults."""
    if importlib.util.find_spec("OpenImageIO") is None:
        pytest.skip("the PyPI OpenImageIO is not installed")
    from rsl_bridge.api import translate_file
    from rsl_bridge.blender.client import render_subprocess
    from rsl_bridge.rig import Rig

    rig = Rig.from_toml_text(session[0]["scene_rig"])
    assert [light.shader for light in rig.lights] == ["pointlight", "ambientlight"]
    tr = translate_file(SEED / "plastic.sl", lights=rig)
    ref = render_subprocess(tr.osl, "plane", tr.rig, 32, 1, tmp_path)["combined"]
    assert np.abs(pixels(session, "a") - ref).max() < 1e-5


@pytest.mark.bpy
def test_socket_edit_changes_the_picture(session) -> None:
    a, b = lit(pixels(session, "a")), lit(pixels(session, "b"))
    assert b.mean() > a.mean() * 1.3  # Kd 0.5 -> 1


@pytest.mark.bpy
def test_reload_keeps_values_and_links(session) -> None:
    out, _ = session
    assert out["reload1"] == ["FINISHED"]
    s = out["after_reload1"]
    assert s["Kd"]["value"] == pytest.approx(1.0)
    assert s["Ks"]["linked"]
    assert np.array_equal(pixels(session, "b"), pixels(session, "c"))


@pytest.mark.bpy
def test_reload_follows_the_changed_source(session) -> None:
    out, _ = session
    assert out["reload2"] == ["FINISHED"]
    s = out["after_reload2"]
    assert "Ks" not in s  # removed parameter: its socket (and the link) went
    assert s["gain"]["value"] == pytest.approx(1.0)  # added
    assert s["Ka"]["value"] == pytest.approx(0.5)  # default the user never touched: updated
    assert s["Kd"]["value"] == pytest.approx(1.0)  # the user's value: kept
    assert out["order2"][:5] == ["Kd", "Ka", "gain", "roughness", "specularcolor"]
    # the light drivers moved with their sockets
    order = out["order2"]
    driven = {order[int(i)] for i in out["driver_targets2"]}
    assert {"key_intensity", "key_lightcolor", "key_from"} <= driven
    assert not driven & {"Kd", "Ka", "gain"}
    lit(pixels(session, "d"))


@pytest.mark.bpy
def test_reload_from_an_edited_text_block(session) -> None:
    out, _ = session
    assert out["edit"] == ["FINISHED"] and out["reload3"] == ["FINISHED"]
    assert out["gain_after_text_edit"] == pytest.approx(2.0)


@pytest.mark.bpy
def test_moving_and_recolouring_a_light_updates_the_render(session) -> None:
    out, _ = session
    assert out["key_from"] == pytest.approx([2.0, 2.0, 4.0])
    d, e, f = (pixels(session, t) for t in "def")
    assert np.abs(d - e).max() > 0.05  # moved light, different picture
    assert out["key_lightcolor"][:3] == pytest.approx([1.0, 0.2, 0.2])
    assert out["key_intensity"] == pytest.approx(3000.0 / (4 * np.pi ** 2), rel=1e-6)
    rgb = lit(f)
    assert rgb[:, 0].mean() > 1.5 * rgb[:, 1].mean()  # red light, red picture


@pytest.mark.bpy
def test_moved_light_picture_is_what_the_reference_predicts(session) -> None:
    """The render after the user moved the light, against the reference evaluator run
    with the scene's rig at that moment and the node's socket values."""
    from rsl_bridge.api import translate_text
    from rsl_bridge.compare import metrics
    from rsl_bridge.diagnostics import Reporter
    from rsl_bridge.pipeline import light_shaders
    from rsl_bridge.reference.images import evaluate_image, scene_info
    from rsl_bridge.rig import Rig
    from rsl_bridge.scenes import get_scene, shade_scene

    out, _ = session
    rig = Rig.from_toml_text(out["rig_e"])
    key = next(light for light in rig.lights if light.name == "key")
    assert tuple(key.params["from"]) == pytest.approx((2.0, 2.0, 4.0))
    tr = translate_text(out["source_e"], "plastic.sl", lights=rig)
    assert tr.ok and tr.shader is not None
    names = {p.var.name for p in tr.shader.params}
    params = {k: (tuple(v[:3]) if isinstance(v, list) else v)
              for k, v in out["params_e"].items() if k in names}
    params["Ks"] = 0.25  # the user linked a Value node of 0.25 into Ks earlier
    params = {k: v for k, v in params.items() if k in names}
    scene = get_scene("plane")
    points = shade_scene(scene, 32, 32)
    ref = evaluate_image(tr.shader, light_shaders(rig, Reporter()), points,
                         scene=scene_info(scene, 32, 32), params=params)["Ci"]
    picture = pixels(session, "e")[..., :3]
    m = metrics(picture, ref)
    assert m["passes"], m
    assert np.ptp(ref[points["hit"]]) > 0.05  # a lit, varying picture


@pytest.mark.bpy
def test_sync_lights_adds_and_removes_sockets(session) -> None:
    out, _ = session
    assert out["sync_add"] == ["FINISHED"] and out["sync_remove"] == ["FINISHED"]
    assert out["with_sun"] == ["Sun_from", "Sun_intensity", "Sun_lightcolor", "Sun_to"]
    assert out["without_sun"] == []
    assert np.abs(pixels(session, "g") - pixels(session, "f")).max() > 0.05
    assert out["kd_after_syncs"] == pytest.approx(1.0)


@pytest.mark.bpy
def test_rsl_light_shader_from_the_light_panel(session) -> None:
    out, _ = session
    assert out["load_params"] == ["FINISHED"]
    assert out["panel"] == {"intensity": "float", "lightcolor": "color", "from": "point"}
    assert out["sync_file_light"] == ["FINISHED"]
    s = out["file_light_sockets"]
    assert set(s) == {"key_intensity", "key_lightcolor", "key_from"}
    assert s["key_intensity"]["value"] == pytest.approx(30.0)
    assert s["key_from"]["value"] == pytest.approx([2.0, 2.0, 4.0])  # the object's place
    assert out["file_light_intensity"] == pytest.approx(90.0)  # the panel drives it
    h, i = lit(pixels(session, "h")), lit(pixels(session, "i"))
    assert i.mean() > 2.0 * h.mean()


@pytest.mark.bpy
def test_scene_setup_is_reported(session) -> None:
    out, _ = session
    assert "scene set-up: render engine" in out["stdout"]
    assert "Open Shading Language switched on" in out["stdout"]


@pytest.mark.bpy
def test_world_colour_drives_the_ambient_light(session) -> None:
    assert session[0]["world_lightcolor"][:3] == pytest.approx([0.2, 0.3, 0.4])


@pytest.mark.bpy
def test_include_paths_and_defines(session) -> None:
    out, _ = session
    assert out["defs_import"] == ["FINISHED"] and out["defs_reload"] == ["FINISHED"]
    assert out["defs_settings"] == [out["defs_settings"][0], "RED"]
    assert out["defs_settings"][0].endswith("inc")
    img = pixels(session, "defs")
    hit = img[..., 3] > 0.5
    assert np.allclose(img[hit][:, :3], [0.5, 0.0, 0.0], atol=1e-6)  # RED, TINT from tint.h


@pytest.mark.bpy
def test_ui_names_only_existing_properties(session) -> None:
    out, _ = session
    assert out["ui_types"] == [True] * 5
    assert out["menus"] == [True, True]


@pytest.mark.bpy
def test_translation_error_leaves_nothing_behind(session) -> None:
    out, _ = session
    (message,) = out["error_import"]
    assert message.startswith("ERROR: ") and "E3001" in message
    before, after = out["error_counts"]
    assert before == after
    diag = out["diagnostics"]
    assert "ward_c1.sl:25:14: error[E3001]: use of undeclared identifier 'C1'" in diag
    assert "^^" in diag and "= help: did you mean 'Cl'?" in diag


@pytest.mark.bpy
def test_search_path_new_material_and_replace(session) -> None:
    out, _ = session
    assert out["relative_import"] == ["FINISHED"]  # found through $RSL_BRIDGE_SHADER_PATH
    assert out["relative_material"] == "plastic"
    assert out["replace_import"] == ["FINISHED"]
    assert out["replaced_nodes"] == ["ShaderNodeOutputMaterial", "ShaderNodeScript"]


@pytest.mark.bpy
def test_displacement_shader_displaces(session) -> None:
    out, tmp = session
    assert out["displace_import"] == ["FINISHED"]
    d = out["displace"]
    assert d["method"] == "DISPLACEMENT"
    assert "Dout->Displacement" in d["links"]
    pos = np.load(tmp / "disp_pos.npy")
    z = pos[..., 2][np.abs(pos).sum(axis=-1) > 0]
    assert z.max() > 0.05 and z.min() < -0.05  # Km = 0.1 waves


REGISTER = r"""
import json, sys
sys.path.insert(0, sys.argv[1])
import bpy
import rsl_bridge

def state():
    return {"ops": sorted(n for n in dir(bpy.ops.rsl_bridge) if not n.startswith("_")),
            "types": sorted(n for n in dir(bpy.types) if n.startswith("RSL_"))}

out = {"before": state()}
rsl_bridge.register()
out["registered"] = state()
rsl_bridge.unregister()
out["unregistered"] = state()
rsl_bridge.register()
out["again"] = state()
print("RESULT" + json.dumps(out))
"""


@pytest.mark.bpy
@needs_bpy
def test_package_register() -> None:
    """``rsl_bridge.register()`` (the package's own, as a plain bpy process calls it) adds
    the add-on's operators, panels, file handler and list; ``unregister()`` removes every
    one; registering again restores them."""
    proc = subprocess.run([sys.executable, "-c", REGISTER, str(ROOT)], capture_output=True,
                          text=True, timeout=120)
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT")]
    assert proc.returncode == 0 and lines, proc.stderr[-3000:]
    out = json.loads(lines[-1][len("RESULT"):])
    ops = ["add_coshader", "drive_lamp", "edit_source", "import_shader", "library_import",
           "library_scan",
           "load_light_params", "pack_texture", "relink_texture", "reload_shader",
           "remove_coshader", "reset_parameter", "run_imager", "setup_scene", "sync_lights"]
    assert out["before"] == {"ops": [], "types": []}
    assert out["registered"]["ops"] == ops
    types = set(out["registered"]["types"])
    assert {f"RSL_BRIDGE_OT_{op}" for op in ops} <= types
    assert {"RSL_FH_import", "RSL_PT_node_sidebar", "RSL_PT_view3d_sidebar",
            "RSL_UL_light_params"} <= types
    assert out["unregistered"] == {"ops": [], "types": []}
    assert out["again"] == out["registered"]


# --- the extension package and the batch script ----------------------------------------------

INSTALL = r"""
import sys
import bpy
bpy.context.preferences.use_preferences_save = False
result = bpy.ops.extensions.package_install_files(filepath=sys.argv[1], repo="user_default",
                                                  enable_on_install=True)
ops = [name for name in ("import_shader", "reload_shader", "sync_lights", "setup_scene",
                         "edit_source", "load_light_params") if hasattr(bpy.types,
       "RSL_BRIDGE_OT_" + name)]
mods = [m for m in sys.modules if m.endswith("rsl_bridge.blender.operators")]
addon = bpy.context.preferences.addons.get("bl_ext.user_default.rsl_bridge")
bpy.ops.wm.open_mainfile(filepath=sys.argv[2])
obj = bpy.context.scene.objects["plane"]
bpy.context.view_layer.objects.active = obj
imported = bpy.ops.rsl_bridge.import_shader(filepath=sys.argv[3])
print("RESULT", sorted(result), ops, mods, addon is not None and addon.preferences is not None,
      sorted(imported))
"""


@pytest.mark.bpy
@needs_bpy
def test_extension_zip_installs_and_works(tmp_path: Path) -> None:
    from rsl_bridge.build_extension import build

    zip_path = build(ROOT, tmp_path / "dist")
    names = __import__("zipfile").ZipFile(zip_path).namelist()
    assert "blender_manifest.toml" in names and "__init__.py" in names
    assert "rsl_bridge/blender/operators.py" in names and "osl_templates/rsl_prelude.osl.h" in names
    assert not [n for n in names if n.startswith(("tests/", ".venv/", "sample_blends/"))
                or "__pycache__" in n]
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(tmp_path / "user"))
    env.pop("PYTHONPATH", None)
    proc = subprocess.run(
        [sys.executable, "-c", INSTALL, str(zip_path), str(ROOT / "sample_blends" / "plane.blend"),
         str(SEED / "plastic.sl")], capture_output=True, text=True, timeout=180, cwd=tmp_path,
        env=env)
    line = next((ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT")), None)
    assert proc.returncode == 0 and line, proc.stderr[-3000:]
    assert line == ("RESULT ['FINISHED'] ['import_shader', 'reload_shader', 'sync_lights', "
                    "'setup_scene', 'edit_source', 'load_light_params'] "
                    "['bl_ext.user_default.rsl_bridge.rsl_bridge.blender.operators'] True "
                    "['FINISHED']")


@pytest.mark.bpy
@needs_bpy
def test_batch_render_script(tmp_path: Path) -> None:
    script = ROOT / "scripts" / "batch_render.py"
    png = tmp_path / "out.png"
    cmd = [sys.executable, str(script), "--", "--blend", str(ROOT / "sample_blends/sphere.blend"),
           "--resolution", "32", str(SEED / "plastic.sl"), str(png)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=180, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert proc.stdout.strip().endswith(str(png))
    if importlib.util.find_spec("OpenImageIO") is not None:
        import OpenImageIO

        img = np.asarray(OpenImageIO.ImageBuf(str(png)).get_pixels(OpenImageIO.FLOAT))
        assert img.shape == (32, 32, 4)
        lit(img)
    bad = subprocess.run(cmd[:-2] + [str(SEED / "errors" / "ward_c1.sl"), str(tmp_path / "x.png")],
                         capture_output=True, text=True, timeout=180, cwd=tmp_path)
    assert bad.returncode == 1 and "error[E3001]" in bad.stderr and "^^" in bad.stderr
    assert not (tmp_path / "x.png").exists()
    usage = subprocess.run([sys.executable, str(script), "--", "missing.sl", "x.png"],
                           capture_output=True, text=True, timeout=180, cwd=tmp_path)
    assert usage.returncode == 2 and "Traceback" not in usage.stderr
