"""scripts/batch_render.py (the headless Blender script): a displacement shader renders a
lit surface, not black; an output that cannot be written is a message and exit 2."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "scripts" / "batch_render.py"
pytestmark = pytest.mark.bpy


def _run(tmp: Path, blend: str, shader: Path, out: Path) -> subprocess.CompletedProcess:
    cmd = [sys.executable, str(SCRIPT), "--", "--blend", str(ROOT / "sample_blends" / blend),
           "--resolution", "32", str(shader), str(out)]
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run(cmd, capture_output=True, text=True, timeout=180, cwd=tmp, env=env)


def test_a_displacement_shader_gets_a_surface(tmp_path: Path) -> None:
    import OpenImageIO as oiio

    png = tmp_path / "bumpy.png"
    proc = _run(tmp_path, "displace.blend", ROOT / "tests" / "shaders" / "bumpy.sl", png)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "grey diffuse surface" in proc.stderr
    img = np.asarray(oiio.ImageBuf(str(png)).get_pixels(oiio.FLOAT))
    lit = img[img[..., 3] > 0.5][:, :3]
    assert len(lit) > 100 and lit.mean() > 0.1 and np.ptp(lit) > 0.02
    assert not [p for p in tmp_path.iterdir() if ".tmp" in p.name]


def test_an_unwritable_output_is_exit_2_without_a_traceback(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("")
    proc = _run(tmp_path, "sphere.blend", ROOT / "tests" / "seed" / "plastic.sl",
                blocker / "out.png")
    assert proc.returncode == 2
    assert "cannot write" in proc.stderr and "Traceback" not in proc.stderr


def test_a_job_runs_inside_the_blender_process(tmp_path: Path) -> None:
    seed = ROOT / "tests" / "seed"
    job = tmp_path / "job.toml"
    job.write_text(f'shaders = ["{seed / "ramp.sl"}", "{seed / "errors" / "ward_c1.sl"}"]\n'
                   f'scenes = ["plane", "{ROOT / "sample_blends" / "sphere.blend"}"]\n'
                   'sizes = [24]\noutput = "out"\n')
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.run([sys.executable, str(SCRIPT), "--", "--job", str(job)],
                          capture_output=True, text=True, timeout=300, cwd=tmp_path, env=env)
    assert proc.returncode == 1, proc.stderr[-3000:]  # ward_c1 does not translate
    assert "Traceback" not in proc.stderr and "error[E3001]" in proc.stderr
    import json

    recs = json.loads((tmp_path / "out" / "results.json").read_text())["results"]
    assert [r["status"] for r in recs].count("done") == 2
    for rec in recs:
        if rec["status"] == "done":
            assert rec["render_seconds"] > 0 and (tmp_path / "out" / rec["image"]).is_file()
    assert (tmp_path / "out" / "contact_sheet.png").is_file()
