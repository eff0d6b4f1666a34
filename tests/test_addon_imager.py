"""The add-on's ``rsl_bridge.run_imager``: an RSL imager over Blender's render result
(bpy, in a child process as the add-on tests run): the background imager fills exactly
the uncovered pixels of a Cycles render of the sphere scene, as ``rsl-bridge imager``
does on the render's EXR."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parent.parent
SCRIPT = r"""
import json, sys
ROOT, TMP = sys.argv[1:3]
sys.path.insert(0, ROOT)
import bpy
import numpy as np
import rsl_bridge
rsl_bridge.register()
from rsl_bridge.blender import scenes as S
from rsl_bridge.blender.imager_post import RESULT_IMAGE
imagers = ROOT + "/tests/shaders/imager"
out = {}

def run(path):
    try:  # an operator that reports an error raises in a background process
        return sorted(bpy.ops.rsl_bridge.run_imager(filepath=path))
    except RuntimeError as exc:
        return ["ERROR", str(exc).strip()]

out["no_render"] = run(imagers + "/background.sl")
scene = S.build_scene("sphere", None, 24)
combined = S.render_passes(TMP + "/sphere.exr")["Combined"]  # row 0 at the top
bpy.ops.render.render()
out["ran"] = run(imagers + "/background.sl")
img = bpy.data.images[RESULT_IMAGE]
px = np.array(img.pixels[:], np.float32).reshape(img.size[1], img.size[0], 4)[::-1]
alpha = combined[..., 3:4]
want = combined[..., :3] + (1 - alpha) * np.array([0.2, 0.3, 0.4], np.float32)
out["size"] = list(img.size)
out["alpha_mean"] = float(alpha.mean())
out["max_rgb_error"] = float(np.abs(px[..., :3] - want).max())
out["alpha_out"] = [float(px[..., 3].min()), float(px[..., 3].max())]
out["broken"] = run(ROOT + "/tests/seed/plastic.sl")
print("RESULT " + json.dumps(out))
"""


@pytest.mark.bpy
def test_run_imager_on_the_render_result(tmp_path: Path) -> None:
    proc = subprocess.run([sys.executable, "-c", SCRIPT, str(ROOT), str(tmp_path)],
                          capture_output=True, text=True, timeout=600)
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT ")]
    assert proc.returncode == 0 and lines, proc.stderr[-3000:]
    out = json.loads(lines[-1][7:])
    assert out["no_render"][0] == "ERROR" and "render first" in out["no_render"][1]
    assert out["ran"] == ["FINISHED"] and out["size"] == [24, 24]
    assert 0.1 < out["alpha_mean"] < 0.9
    assert out["max_rgb_error"] < 1e-5, out
    assert out["alpha_out"] == [1.0, 1.0]
    assert out["broken"][0] == "ERROR" and "E0009" in out["broken"][1]  # not an imager
