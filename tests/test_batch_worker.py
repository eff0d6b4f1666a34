"""The persistent bpy render worker (rsl_bridge.blender.client.Worker / blender.serve):
many tasks per process, the scene and compiled materials kept, a per-render timeout, and
a worker that dies with its parent."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from rsl_bridge.api import Options, translate_file, translate_text
from rsl_bridge.blender.client import RenderError, Worker

SEED = Path(__file__).parent / "seed"
ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.bpy


def _png(path: Path) -> np.ndarray:
    import OpenImageIO as oiio

    return np.asarray(oiio.ImageBuf(str(path)).get_pixels(oiio.FLOAT))


def _req(tr, png: Path, **extra) -> dict:
    return {"op": "render", "osl_text": tr.osl, "scene": "sphere", "rig": tr.rig.to_toml(),
            "resolution": 24, "samples": 1, "png_tmp": str(png), **extra}


def test_one_worker_renders_many_tasks_and_keeps_the_scene(tmp_path: Path) -> None:
    plastic = translate_file(SEED / "plastic.sl", Options())
    ramp = translate_file(SEED / "ramp.sl", Options())
    with Worker(log_path=tmp_path / "w.log") as w:
        replies = [w.request(_req(tr, tmp_path / f"{i}.png"), 120)
                   for i, tr in enumerate([plastic, ramp, plastic])]
        pid = w.pid
        assert w.tasks == 3
    assert all(r["ok"] for r in replies)
    assert [r["reused_scene"] for r in replies] == [False, True, True]
    assert [r["reused_material"] for r in replies] == [False, False, True]
    first, second, third = (_png(tmp_path / f"{i}.png") for i in range(3))
    assert first.shape == (24, 24, 3) and np.ptp(first) > 0.1
    assert np.abs(first - second).max() > 0.1  # the material really changed
    assert np.array_equal(first, third)  # and came back unchanged
    assert pid is not None and not _alive(pid)


def test_a_render_past_its_timeout_is_stopped_and_the_next_one_runs(tmp_path: Path) -> None:
    spin = translate_text("surface spin() { float i = 0; while (1) { i += 1; } Ci = i; }",
                          "spin.sl")
    assert spin.ok, spin.diagnostics
    ok = translate_file(SEED / "ramp.sl", Options())
    with Worker(log_path=tmp_path / "w.log") as w:
        w.start()
        stuck = w.pid
        with pytest.raises(RenderError) as info:
            w.request(_req(spin, tmp_path / "spin.png"), timeout=4)
        assert info.value.kind == "timeout"
        assert not _alive(stuck)
        assert w.request(_req(ok, tmp_path / "ok.png"), 120)["ok"]
        assert w.pid != stuck


def test_a_compile_error_is_a_reply_not_a_crash(tmp_path: Path) -> None:
    bad = {"op": "render", "osl_text": "shader broken( { }", "scene": "plane",
           "png_tmp": str(tmp_path / "b.png"), "resolution": 8}
    with Worker() as w:
        reply = w.request(bad, 120)
        assert not reply["ok"] and reply["kind"] == "compile"
        assert w.request({**bad, "osl_text": translate_file(SEED / "ramp.sl").osl}, 120)["ok"]


PARENT = """
import sys, time
from rsl_bridge.blender.client import Worker
w = Worker(); w.start(); print(w.pid, flush=True); time.sleep(120)
"""


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    return "State:\tZ" not in state


def test_the_worker_dies_with_its_parent() -> None:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    parent = subprocess.Popen([sys.executable, "-c", PARENT], stdout=subprocess.PIPE,
                              text=True, env=env)
    try:
        worker = int(parent.stdout.readline())
        assert _alive(worker)
        parent.send_signal(signal.SIGKILL)
        parent.wait()
        deadline = time.monotonic() + 10
        while _alive(worker) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not _alive(worker)
    finally:
        parent.kill()
        parent.wait()
