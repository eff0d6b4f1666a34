"""Render the pictures of docs/addon.md through the add-on, as an artist would use it.

    .venv/bin/python sample_blends/make_addon_pictures.py [OUT_DIR]   (default: docs/images)

A child bpy process opens the sample .blend files, imports seed shaders with the add-on's
operators, changes lights and parameters, and renders each state (Cycles, 128 x 128;
exact mode 1 sample per pixel, physical mode 64); this process (no bpy) puts the
renders in labelled rows, one picture per topic:

- addon_ambient.png: the ambient rule (exact | physical | physical if the world were
  counted twice, the socket forced by hand);
- addon_lightsync.png: lights that stay in sync (start | a sun added | the key hidden |
  the sun made a spot), no Sync Lights pressed;
- addon_params.png: the sidebar's parameters (defaults | Kd and specularcolor changed |
  Reset All);
- addon_area.png: an area light (exact: 16 stratified points | physical: Cycles' own).

It also prints the seconds an import and an automatic light sync took (one node).
Exit status 0 on success, 1 on any error.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
SIZE = 128

SESSION = r'''
import json, sys, time
ROOT, TMP, SIZE = sys.argv[1], sys.argv[2], int(sys.argv[3])
sys.path.insert(0, ROOT)
import bpy
import rsl_bridge
rsl_bridge.register()
from rsl_bridge.blender import scenes as S
from rsl_bridge.imageio import write_png
from rsl_bridge.blender.panel_data import reset_parameters

shots, timings = {}, {}

def open_blend(name, spp=1):
    bpy.ops.wm.open_mainfile(filepath=f"{ROOT}/sample_blends/{name}.blend")
    scene = bpy.context.scene
    scene.render.resolution_x = scene.render.resolution_y = SIZE
    scene.cycles.samples = spp
    return scene

def shot(tag):
    rgba = S.render_passes(f"{TMP}/{tag}.exr")["Combined"]
    write_png(f"{TMP}/{tag}.png", rgba, S._oiio())
    shots[tag] = f"{TMP}/{tag}.png"

def node_of(obj):
    return next(n for n in obj.active_material.node_tree.nodes
                if n.bl_idname == "ShaderNodeScript")

def update():
    bpy.context.view_layer.update()

# the ambient rule (a dim key light so the ambient part shows)
for mode, spp in (("exact", 1), ("physical", 64)):
    scene = open_blend("sphere", spp)
    scene.objects["key"].data.energy *= 0.3
    scene.world.node_tree.nodes["Background"].inputs[0].default_value = (0.25, 0.25, 0.3, 1)
    bpy.ops.rsl_bridge.import_shader(filepath=ROOT + "/tests/seed/plastic.sl", mode=mode)
    shot("ambient_" + mode)
node = node_of(scene.objects["sphere"])
node.inputs["world_intensity"].default_value = 1.0
shot("ambient_twice")

# lights that stay in sync
scene = open_blend("sphere")
t0 = time.perf_counter()
bpy.ops.rsl_bridge.import_shader(filepath=ROOT + "/tests/seed/plastic.sl")
timings["import"] = time.perf_counter() - t0
shot("sync_start")
sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
sun.data.energy, sun.data.color = 2.5, (0.4, 0.6, 1.0)
sun.rotation_euler = (0.9, 0.0, 2.2)
scene.collection.objects.link(sun)
t0 = time.perf_counter()
update()
timings["auto_sync"] = time.perf_counter() - t0
shot("sync_sun")
scene.objects["key"].hide_render = True
update()
shot("sync_hidden")
sun.data.type = "SPOT"
sun.data.energy, sun.data.spot_size = 900.0, 0.5
sun.location = (2.0, -3.0, 4.0)
sun.rotation_euler = (0.75, 0.0, 0.55)
update()
shot("sync_spot")

# parameters in the sidebar, and Reset All
scene = open_blend("sphere")
bpy.ops.rsl_bridge.import_shader(filepath=ROOT + "/tests/seed/plastic.sl")
sphere = scene.objects["sphere"]
node = node_of(sphere)
shot("params_default")
node.inputs["Kd"].default_value = 0.2
node.inputs["specularcolor"].default_value = (1.0, 0.35, 0.05, 1.0)
node.inputs["roughness"].default_value = 0.25
shot("params_changed")
reset_parameters(sphere.active_material, node)
shot("params_reset")

# an area light
for mode, spp in (("exact", 1), ("physical", 64)):
    scene = open_blend("plane", spp)
    scene.objects["key"].hide_render = True
    area = bpy.data.objects.new("softbox", bpy.data.lights.new("softbox", "AREA"))
    area.data.energy, area.data.size = 12.0, 1.5
    area.location = (0.6, 0.4, 0.8)
    scene.collection.objects.link(area)
    bpy.ops.rsl_bridge.import_shader(filepath=ROOT + "/tests/shaders/matte.sl", mode=mode)
    shot("area_" + mode)
print("RESULT" + json.dumps({"shots": shots, "timings": timings}))
'''

SHEETS = {
    "addon_ambient.png": [("ambient_exact", "exact: world = ambient"),
                          ("ambient_physical", "physical: world lights"),
                          ("ambient_twice", "physical, counted twice")],
    "addon_lightsync.png": [("sync_start", "imported"), ("sync_sun", "sun added"),
                            ("sync_hidden", "key hidden"), ("sync_spot", "sun -> spot")],
    "addon_params.png": [("params_default", "RSL defaults"), ("params_changed", "edited"),
                         ("params_reset", "Reset All")],
    "addon_area.png": [("area_exact", "exact: 16 points"),
                       ("area_physical", "physical: area light")],
}


def sheet(cells: list[tuple[str, str]], shots: dict[str, str], out: Path) -> None:
    """One row of renders with a caption under each (PyPI OpenImageIO: no bpy here)."""
    import numpy as np
    import OpenImageIO as oiio

    pad, caption = 6, 20
    width = pad + len(cells) * (SIZE + pad)
    pixels = np.full((SIZE + caption + 2 * pad, width, 3), 0.1, np.float32)
    for i, (tag, _text) in enumerate(cells):
        img = np.asarray(oiio.ImageBuf(shots[tag]).get_pixels(oiio.FLOAT))
        x = pad + i * (SIZE + pad)
        alpha = img[..., 3:4]
        pixels[pad:pad + SIZE, x:x + SIZE] = img[..., :3] * alpha + 0.1 * (1 - alpha)
    buf = oiio.ImageBuf(oiio.ImageSpec(width, pixels.shape[0], 3, oiio.FLOAT))
    buf.set_pixels(oiio.ROI(), pixels)
    for i, (_tag, text) in enumerate(cells):
        if not oiio.ImageBufAlgo.render_text(buf, pad + i * (SIZE + pad) + 2,
                                             pad + SIZE + 15, text, 11, "", [1, 1, 1]):
            oiio.geterror()
    buf.write(str(out), "uint8")


def main(argv: list[str]) -> int:
    out_dir = Path(argv[0]) if argv else ROOT / "docs" / "images"
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        proc = subprocess.run([sys.executable, "-c", SESSION, str(ROOT), tmp, str(SIZE)],
                              capture_output=True, text=True, timeout=900)
        line = next((ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT")), None)
        if proc.returncode != 0 or line is None:
            print(f"make_addon_pictures: error: the bpy session failed:\n{proc.stderr[-3000:]}",
                  file=sys.stderr)
            return 1
        result = json.loads(line[len("RESULT"):])
        for name, cells in SHEETS.items():
            sheet(cells, result["shots"], out_dir / name)
            print(out_dir / name)
    for key, seconds in result["timings"].items():
        print(f"{key}: {seconds:.3f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
