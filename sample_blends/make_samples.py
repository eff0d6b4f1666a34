"""Write the sample .blend scenes: plane, patch, sphere, lights, displace.

Run with the project's Python that has bpy:  .venv/bin/python sample_blends/make_samples.py
[OUT_DIR]  (default: this folder). Each file is one built-in scene of rsl_bridge.scenes,
built by rsl_bridge.blender.scenes.build_scene with the exact-comparison render settings
(Cycles, CPU, OSL, 1 sample, 64 x 64), saved compressed:

- plane.blend, patch.blend, sphere.blend: the analytic scenes under the default rig
  (a pointlight and an ambientlight -> a Point light and the world colour);
- lights.blend: the sphere under several lights (Point, Sun, Spot and a world colour);
- displace.blend: a 64 x 64-quad plane whose material "RSL" uses true displacement
  (displacement_method = 'DISPLACEMENT'), for displacement shaders.

In each file the rig's ambient light is the world colour (0.05: the add-on reads it back
as RSL's ambient light in exact mode; in physical mode the world lights the scene), and
the shaded mesh is selected and active, so an import right after opening a file fills
its material "RSL" (nothing selected would make a material on no object).

Exit status 0 on success, 1 on any error (with the message on stderr).
"""

from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

SAMPLES = ("plane", "patch", "sphere", "lights", "displace")
SIZE_LIMIT = 1 << 20


def make(out_dir: Path) -> list[Path]:
    import bpy

    from rsl_bridge.blender.scenes import MATERIAL_NAME, build_scene

    written = []
    for name in SAMPLES:
        scene = build_scene(name, ambient_world=True)
        obj = scene.objects[name]
        for other in scene.objects:
            other.select_set(other == obj)
        bpy.context.view_layer.objects.active = obj
        if name == "displace":
            bpy.data.materials[MATERIAL_NAME].displacement_method = "DISPLACEMENT"
        path = out_dir / f"{name}.blend"
        bpy.ops.wm.save_as_mainfile(filepath=str(path), compress=True, check_existing=False)
        written.append(path)
    return written


def main(argv: list[str]) -> int:
    out_dir = Path(argv[0]) if argv else HERE
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        paths = make(out_dir)
    except Exception as exc:  # headless runs end with a non-zero exit on any exception
        print(f"make_samples: error: {exc}", file=sys.stderr)
        return 1
    status = 0
    for path in paths:
        size = path.stat().st_size
        flag = "" if size < SIZE_LIMIT else "  (over 1 MB!)"
        print(f"{path.name}: {size / 1024:.0f} KiB{flag}")
        status |= size >= SIZE_LIMIT
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
