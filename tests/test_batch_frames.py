"""Animation in a batch: RSL ``time`` follows the frame (time = frame / fps, 24 fps on the
built-in scenes; rsl_bridge.batch.frametime) and the picture changes as the reference
evaluator, given the same ``time``, predicts (checked here and by the batch's
``--compare``)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from rsl_bridge.api import translate_text
from rsl_bridge.batch.frametime import TIME_INPUT, frame_time, uses_time
from rsl_bridge.commands import rsl_bridge_main

TIMEY = """surface timey(float rate = 0.5) {
    Ci = color(time * rate, s * 0.5, 1 - time * rate);
}
"""
FRAMES = (1, 13, 25)


def _exr(path: Path) -> np.ndarray:
    import OpenImageIO as oiio

    from rsl_bridge.imageio import read_passes

    return read_passes(path, oiio)["Combined"][..., :3]


def _reference(tr, time: float, size: int) -> tuple[np.ndarray, np.ndarray]:
    from rsl_bridge.diagnostics import Reporter
    from rsl_bridge.pipeline import light_shaders
    from rsl_bridge.reference.images import flatten, scene_info
    from rsl_bridge.reference.machine import evaluate
    from rsl_bridge.scenes import get_scene, shade_scene

    scene = get_scene("plane")
    points = shade_scene(scene, size, size)
    flat, hit = flatten(points)
    flat["time"] = np.full(int(hit.sum()), time)
    lights = light_shaders(tr.rig, Reporter()) if tr.rig and tr.rig.lights else []
    got = evaluate(tr.shader, lights, flat, scene=scene_info(scene, size, size))
    img = np.zeros(hit.shape + (3,))
    img[hit] = got["Ci"]
    return img, hit


def test_a_time_input_only_where_time_is_read() -> None:
    osl = translate_text(TIMEY, "timey.sl").osl
    assert uses_time(osl)
    assert f"float {TIME_INPUT} = 0.5" in osl and "g.time = rsl_time_in;" in osl
    plain = translate_text("surface p() { Ci = 1; }", "p.sl").osl
    assert not uses_time(plain) and TIME_INPUT not in plain
    assert frame_time(24, 24.0) == 1.0


@pytest.mark.bpy
def test_three_frames_follow_time_as_the_reference_predicts(tmp_path: Path) -> None:
    shader = tmp_path / "timey.sl"
    shader.write_text(TIMEY)
    out = tmp_path / "out"
    size = 24
    assert rsl_bridge_main(["batch", str(shader), "--scene", "plane", "--frames", "1,13,25",
                            "--size", str(size), "--compare", "-o", str(out)]) == 0
    recs = json.loads((out / "results.json").read_text())["results"]
    assert [r["frame"] for r in recs] == list(FRAMES)
    tr = translate_text(TIMEY, "timey.sl")
    pictures = []
    for frame, rec in zip(FRAMES, recs, strict=True):
        assert rec["image"] == f"images/timey.f{frame:04d}.png"
        assert rec["compared"] and rec["max_abs_error"] < 2e-3  # the batch's own check
        got = _exr(out / rec["exr"])
        want, hit = _reference(tr, frame / 24.0, size)
        inner = hit & np.roll(hit, 1, 0) & np.roll(hit, -1, 0) & np.roll(hit, 1, 1) & np.roll(
            hit, -1, 1)
        assert inner.sum() > 50
        assert np.abs(got[inner] - want[inner]).max() < 2e-3, frame
        pictures.append(got[inner])
    reds = [p[:, 0].mean() for p in pictures]
    assert reds[0] < reds[1] < reds[2]  # time moved the picture, as predicted
    assert reds[2] - reds[0] == pytest.approx(24 / 24 * 0.5, abs=2e-3)


@pytest.mark.bpy
def test_a_turntable_is_one_command(tmp_path: Path) -> None:
    import OpenImageIO as oiio

    out = tmp_path / "out"
    band = Path(__file__).parent / "seed" / "band.sl"
    assert rsl_bridge_main(["batch", str(band), "--frames", "1-4", "--turntable", "--size",
                            "24", "--compare", "-o", str(out)]) == 0
    recs = json.loads((out / "results.json").read_text())["results"]
    assert [r["angle"] for r in recs] == [0.0, 90.0, 180.0, 270.0]
    assert recs[0]["compared"] and recs[0]["reference_passes"]  # frame 1 is not turned
    assert all("turned" in r["compare_note"] for r in recs[1:])
    pictures = [np.asarray(oiio.ImageBuf(str(out / r["image"])).get_pixels(oiio.FLOAT))
                for r in recs]
    assert np.abs(pictures[0] - pictures[2]).max() > 0.3  # half a turn shows the other side
