"""A .blend's own lights drive the rig of a batch, frame by frame
(rsl_bridge.batch.scene_lights, rsl_bridge.blender.lights.apply_scene_lights): a point
light keyframed to move between frames 1 and 3 moves RSL's lighting as the reference
evaluator, lit by the light where Blender puts it at each frame, predicts; one
translation (and one OSL compile per worker) serves every frame."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rsl_bridge.api import translate_file
from rsl_bridge.commands import rsl_bridge_main
from rsl_bridge.rig import Rig

ROOT = Path(__file__).resolve().parents[1]
PLASTIC = ROOT / "tests" / "seed" / "plastic.sl"
START, END = (-3.0, -4.0, 5.0), (3.0, 2.0, 4.0)

MAKE_BLEND = r'''
import sys
import bpy
src, out, hide_at = sys.argv[1], sys.argv[2], int(sys.argv[3])
bpy.ops.wm.open_mainfile(filepath=src)
scene = bpy.context.scene
for obj in [o for o in scene.objects if o.type == "LIGHT"]:
    bpy.data.objects.remove(obj)
lamp = bpy.data.objects.new("lamp", bpy.data.lights.new("lamp", "POINT"))
lamp.data.energy = 1500.0
lamp.data.shadow_soft_size = 0.0
scene.collection.objects.link(lamp)
for frame, where in ((1, START), (3, END)):
    lamp.location = where
    lamp.keyframe_insert("location", frame=frame)
if hide_at:
    extra = bpy.data.objects.new("extra", bpy.data.lights.new("extra", "POINT"))
    scene.collection.objects.link(extra)
    for frame in (1, hide_at):
        extra.hide_render = frame == hide_at
        extra.keyframe_insert("hide_render", frame=frame)
scene.frame_set(1)
bpy.ops.wm.save_as_mainfile(filepath=out)
'''.replace("START", repr(START)).replace("END", repr(END))


def _make_blend(tmp: Path, hide_at: int = 0) -> Path:
    out = tmp / "moving_light.blend"
    subprocess.run([sys.executable, "-c", MAKE_BLEND, str(ROOT / "sample_blends" / "plane.blend"),
                    str(out), str(hide_at)], check=True, capture_output=True, timeout=120)
    return out


def _exr(path: Path) -> np.ndarray:
    import OpenImageIO as oiio

    from rsl_bridge.imageio import read_passes

    return read_passes(path, oiio)["Combined"][..., :3]


def _reference(rig: Rig, size: int) -> tuple[np.ndarray, np.ndarray]:
    """plastic on the built-in plane (the scene plane.blend was written from), lit by
    ``rig``: the reference evaluator's picture and the hit mask."""
    from rsl_bridge.diagnostics import Reporter
    from rsl_bridge.pipeline import light_shaders
    from rsl_bridge.reference.images import flatten, scene_info
    from rsl_bridge.reference.machine import evaluate
    from rsl_bridge.scenes import get_scene, shade_scene

    tr = translate_file(PLASTIC, lights=rig)
    scene = get_scene("plane")
    flat, hit = flatten(shade_scene(scene, size, size))
    got = evaluate(tr.shader, light_shaders(tr.rig, Reporter()), flat,
                   scene=scene_info(scene, size, size))
    img = np.zeros(hit.shape + (3,))
    img[hit] = got["Ci"]
    return img, hit


@pytest.mark.bpy
def test_a_light_moving_in_the_blend_moves_the_rsl_lighting(tmp_path: Path) -> None:
    blend = _make_blend(tmp_path)
    out, size = tmp_path / "out", 32
    assert rsl_bridge_main(["batch", str(PLASTIC), "--scene", str(blend), "--frames", "1-3",
                            "--size", str(size), "--exr", "-o", str(out)]) == 0
    recs = json.loads((out / "results.json").read_text())["results"]
    assert [r["frame"] for r in recs] == [1, 2, 3]
    rigs = [Rig.from_toml_text(r["frame_rig"]) for r in recs]
    where = [np.array(rig.by_name("lamp").params["from"]) for rig in rigs]
    assert np.allclose(where[0], START, atol=1e-5) and np.allclose(where[2], END, atol=1e-5)
    assert np.allclose(where[1], (np.array(START) + END) / 2, atol=1e-4)  # symmetric keys
    assert [li.name for li in rigs[0].lights] == ["lamp", "world"]
    pictures = []
    for rec, rig in zip(recs, rigs, strict=True):
        got = _exr(out / rec["exr"])
        want, hit = _reference(rig, size)
        inner = hit & np.roll(hit, 1, 0) & np.roll(hit, -1, 0) & np.roll(hit, 1, 1) & np.roll(
            hit, -1, 1)
        assert inner.sum() > 200
        err = np.abs(got[inner] - want[inner]) / np.maximum(1.0, np.abs(want[inner]))
        assert err.max() < 2e-3, rec["frame"]
        pictures.append(got)
    assert np.abs(pictures[0] - pictures[2]).max() > 0.05  # the light moved the picture
    # one translation served all three frames, compiled once in the one worker
    assert len({r["translation_key"] for r in recs}) == 1
    assert len({r["worker_pid"] for r in recs}) == 1


@pytest.mark.bpy
def test_a_light_that_disappears_mid_shot_fails_those_frames_clearly(tmp_path: Path) -> None:
    blend = _make_blend(tmp_path, hide_at=3)
    out = tmp_path / "out"
    assert rsl_bridge_main(["batch", str(PLASTIC), "--scene", str(blend), "--frames", "1,3",
                            "--size", "16", "-o", str(out)]) == 1
    recs = json.loads((out / "results.json").read_text())["results"]
    assert [r["status"] for r in recs] == ["done", "failed"]
    assert recs[1]["stage"] == "lights"
    assert "at frame 3 are lamp (pointlight), world (ambientlight)" in recs[1]["error"]
    assert "extra (pointlight)" in recs[1]["error"] and "Traceback" not in recs[1]["error"]


@pytest.mark.bpy
def test_render_of_a_blend_is_lit_by_its_own_lights(tmp_path: Path) -> None:
    blend = _make_blend(tmp_path)
    target = tmp_path / "still.exr"
    assert rsl_bridge_main(["render", str(PLASTIC), "--scene", str(blend), "--size", "32",
                            "-o", str(target)]) == 0
    rig = Rig.from_toml_text(f"""
[[light]]
name = "lamp"
shader = "pointlight"
[light.params]
intensity = {1500.0 / (4 * np.pi ** 2)!r}
from = {list(START)}
[[light]]
name = "world"
shader = "ambientlight"
[light.params]
intensity = 1.0
lightcolor = 0.05
""")
    want, hit = _reference(rig, 32)
    got = _exr(target)
    assert np.abs(got[hit] - want[hit]).max() < 2e-3  # the file's lamp at frame 1, not the built-in rig


@pytest.mark.bpy
def test_a_blend_whose_lights_cannot_be_read_fails_its_tasks_not_the_batch(
        tmp_path: Path) -> None:
    broken = tmp_path / "broken.blend"
    broken.write_bytes(b"not a blend file\n")
    out = tmp_path / "out"
    assert rsl_bridge_main(["batch", str(PLASTIC), "--scene", str(broken), "--scene", "plane",
                            "--size", "16", "-o", str(out)]) == 1
    recs = {Path(r["scene"]).name: r for r in
            json.loads((out / "results.json").read_text())["results"]}
    assert recs["plane"]["status"] == "done"
    assert recs["broken.blend"]["stage"] == "lights"
    assert recs["broken.blend"]["error"].startswith(f"cannot read the lights of {broken}")
