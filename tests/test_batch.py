"""rsl-bridge batch: a job over the seed shaders and two sample scenes with a broken shader
and same-named files, killed mid-way (a worker, then the parent, with SIGKILL) and
resumed: every task done exactly once, the broken one reported, no name collides."""

from __future__ import annotations

import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from rsl_bridge.batch import store
from rsl_bridge.batch.job import JobError, make_job, parse_frames, tasks
from rsl_bridge.commands import rsl_bridge_main

ROOT = Path(__file__).resolve().parents[1]
SEED = ROOT / "tests" / "seed"
BLENDS = ROOT / "sample_blends"
RED_PLASTIC = "surface plastic() { Ci = color(1, 0, 0); }\n"


def _png(path: Path) -> np.ndarray:
    import OpenImageIO as oiio

    buf = oiio.ImageBuf(str(path))
    assert not buf.has_error, buf.geterror()
    return np.asarray(buf.get_pixels(oiio.FLOAT))


def _shaders(tmp: Path) -> Path:
    """seed/*.sl, broken/matrix_comment.sl, a/plastic.sl (the seed's), b/plastic.sl (red)."""
    folder = tmp / "shaders"
    shutil.copytree(SEED, folder / "seed", ignore=shutil.ignore_patterns("errors"))
    (folder / "broken").mkdir()
    shutil.copy(SEED / "errors" / "matrix_comment.sl", folder / "broken")
    for sub in ("a", "b"):
        (folder / sub).mkdir()
    shutil.copy(SEED / "plastic.sl", folder / "a" / "plastic.sl")
    (folder / "b" / "plastic.sl").write_text(RED_PLASTIC)
    return folder


def _job_file(tmp: Path, shaders: Path) -> Path:
    job = tmp / "job.toml"
    job.write_text(
        f'shaders = ["{shaders}"]\n'
        f'scenes = ["{BLENDS / "plane.blend"}", "{BLENDS / "sphere.blend"}"]\n'
        'sizes = [24]\njobs = 2\noutput = "out"\ntimeout = 120\n')
    return job


def _children(pid: int) -> list[int]:
    out = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            cmd = (entry / "cmdline").read_bytes()
        except OSError:
            continue
        ppid = int(stat.rsplit(")", 1)[1].split()[1])
        if ppid == pid and b"render_worker" in cmd and " Z " not in stat[stat.rfind(")"):][:4]:
            out.append(int(entry.name))
    return out


def _alive(pid: int) -> bool:
    try:
        return "State:\tZ" not in Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False


def _done_events(out: Path) -> list[dict]:
    return [e for e in store.read_events(out / "events.jsonl") if e.get("event") == "done"]


def _wait(predicate, seconds: float, what: str) -> None:
    deadline = time.monotonic() + seconds
    while not predicate():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.01)


def _kill_mid_way(job: Path, out: Path) -> set[int]:
    """Run the batch, SIGKILL a worker after 3 committed tasks and the parent after 8;
    returns every worker pid seen."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    code = "import sys; from rsl_bridge.commands import rsl_bridge_main; sys.exit(rsl_bridge_main())"
    with open(job.parent / "first.log", "wb") as log:
        proc = subprocess.Popen([sys.executable, "-c", code, "batch", str(job)], env=env,
                                stdout=log, stderr=subprocess.STDOUT)
    workers: set[int] = set()
    try:
        _wait(lambda: len(_done_events(out)) >= 3, 120, "3 tasks")
        victims = _children(proc.pid)
        workers.update(victims)
        assert victims, "no render worker found"
        os.kill(victims[0], signal.SIGKILL)
        _wait(lambda: len(_done_events(out)) >= 8, 120, "8 tasks")
        workers.update(_children(proc.pid))
        assert proc.poll() is None, "the batch finished before it could be killed"
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    finally:
        proc.kill()
        proc.wait()
    return workers


@pytest.mark.bpy
def test_a_killed_batch_resumes_and_runs_every_task_once(tmp_path: Path, capsys) -> None:
    shaders = _shaders(tmp_path)
    job = _job_file(tmp_path, shaders)
    out = tmp_path / "out"
    workers = _kill_mid_way(job, out)
    _wait(lambda: not any(_alive(p) for p in workers), 10, "the workers to die")
    first_done = {e["id"] for e in _done_events(out)}
    assert 8 <= len(first_done) < 32

    assert rsl_bridge_main(["batch", str(job), "--resume"]) == 1  # the broken shader
    err = capsys.readouterr().err
    assert "kept" in err and "error[E2005]" in err

    results = json.loads((out / "results.json").read_text())
    recs = results["results"]
    assert results["tasks"] == len(recs) == 32  # 16 shader files x 2 scenes
    failed = [r for r in recs if r["status"] != "done"]
    assert sorted(r["rel"] for r in failed) == ["broken/matrix_comment"] * 2
    assert all(r["stage"] == "translate" and "E2005" in r["codes"] for r in failed)
    done = [r for r in recs if r["status"] == "done"]
    # every task done exactly once over both runs, nothing done twice
    counts = Counter(e["id"] for e in _done_events(out))
    assert set(counts) == {r["id"] for r in done} and set(counts.values()) == {1}
    # no name collides: three plastic.sl give six images
    images = [r["image"] for r in done]
    assert len(set(images)) == len(images) == 30
    plastics = sorted(i for i in images if i.endswith(("plastic.plane.png",
                                                       "plastic.sphere.png")))
    assert len(plastics) == 6
    red = _png(out / "images" / "b" / "plastic.plane.png")
    grey = _png(out / "images" / "a" / "plastic.plane.png")
    assert red[..., 0].max() > 0.9 and red[..., 1].max() < 0.05
    assert grey[..., 1].max() > 0.5
    for image in images:
        assert np.ptp(_png(out / image)) > 0.05, image
    assert not list(out.rglob(f"*{store.TMP_MARK}*"))
    rows = list(csv.DictReader((out / "results.csv").open()))
    assert len(rows) == 32 and {r["status"] for r in rows} == {"done", "failed"}
    sheet = _png(out / "contact_sheet.png")
    assert sheet.shape[0] > 4 * 128 and sheet.shape[1] > 7 * 128


def test_task_ids_are_stable_and_names_carry_the_axes(tmp_path: Path) -> None:
    shaders = _shaders(tmp_path)
    raw = {"shaders": [str(shaders / "a"), str(shaders / "b" / "*.sl")],
           "scenes": ["plane", "sphere"], "frames": "1-3", "root": tmp_path}
    first, again = tasks(make_job(raw)), tasks(make_job(dict(raw)))
    assert [t.id for t in first] == [t.id for t in again] and len(first) == 12
    assert len({t.id for t in first}) == 12 and len({t.image for t in first}) == 12
    assert "images/a/plastic.plane.f0002.png" in {t.image for t in first}
    single = tasks(make_job({"shaders": [str(shaders / "seed" / "ramp.sl")], "root": tmp_path}))
    assert [t.image for t in single] == ["images/ramp.png"]


def test_job_errors_are_usage_errors(tmp_path: Path, capsys) -> None:
    assert parse_frames("1-48x4")[:3] == [1, 5, 9] and parse_frames("1,13,25") == [1, 13, 25]
    for bad in ({"shaders": ["nowhere/*.sl"]}, {"shaders": [str(SEED)], "modes": ["fast"]},
                {"shaders": [str(SEED)], "scenes": ["moon"]},
                {"shaders": [str(SEED)], "sizes": [0]}, {"shaders": [str(SEED)], "spp": [-3]},
                {"shaders": [str(SEED)], "frames": "a-b"}):
        with pytest.raises(JobError):
            make_job({**bad, "root": tmp_path})
    job = tmp_path / "job.toml"
    job.write_text('shaders = ["x.sl"]\nspeed = 3\n')
    assert rsl_bridge_main(["batch", str(job)]) == 2
    err = capsys.readouterr().err
    assert "error[E0003]" in err and "unknown key(s) speed" in err


def test_an_unwritable_output_folder_is_exit_2(tmp_path: Path, capsys) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert rsl_bridge_main(["batch", str(SEED / "ramp.sl"), "-o", str(blocker / "out")]) == 2
    assert "error[E0002]: cannot write" in capsys.readouterr().err
