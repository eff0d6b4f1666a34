"""rsl_bridge.blender.render / render_worker / client: generated OSL rendered by Cycles.

Everything that imports bpy runs in a child process (a crash there cannot take pytest
down): the client runs ``python -m rsl_bridge.blender.render_worker``, the in-process API
is exercised by a small script. This process never imports bpy; it reads the EXR with the
PyPI OpenImageIO. Renders are 32 x 32 at 1 sample per pixel.
"""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rsl_bridge.api import Options, translate_file
from rsl_bridge.imageio import to_srgb8

ROOT = Path(__file__).resolve().parents[1]
SEED = ROOT / "tests" / "seed"
RES = 32

needs_bpy = pytest.mark.skipif(importlib.util.find_spec("bpy") is None,
                               reason="bpy is not installed in this Python")
needs_oiio = pytest.mark.skipif(importlib.util.find_spec("OpenImageIO") is None,
                                reason="the PyPI OpenImageIO is not installed")


def plastic_osl() -> tuple[str, object]:
    tr = translate_file(SEED / "plastic.sl", Options(mode="exact"))
    assert tr.ok and tr.osl is not None
    return tr.osl, tr.rig


def assert_lit_picture(rgba: np.ndarray) -> None:
    """Non-black, non-white and varying where the surface is."""
    assert rgba.shape == (RES, RES, 4)
    hit = rgba[..., 3] > 0.5
    assert hit.sum() > RES * RES // 4, "the surface should cover a good part of the frame"
    rgb = rgba[..., :3][hit]
    assert np.isfinite(rgb).all()
    assert rgb.max() > 0.05, "black picture"
    assert rgb.min() < 0.95, "white picture"
    assert rgb.std() > 0.01, "flat picture"


def test_to_srgb8_encodes_like_the_standard_view() -> None:
    img = np.array([[[0.0, 0.0031308, 0.5, 1.0], [2.0, -1.0, 0.18, 0.25]]])
    out = to_srgb8(img)
    assert out.dtype == np.uint8 and out.shape == (1, 2, 4)
    assert out[0, 0].tolist() == [0, 10, 188, 255]
    assert out[0, 1].tolist() == [255, 0, 118, 64]  # alpha stays linear


@pytest.mark.bpy
@needs_bpy
@needs_oiio
def test_plastic_on_the_plane_in_a_child_process(tmp_path: Path) -> None:
    from rsl_bridge.blender.client import render_subprocess

    osl, rig = plastic_osl()
    result = render_subprocess(osl, "plane", rig, RES, 1, tmp_path, png=True)
    assert_lit_picture(result["combined"])
    for name, channels in (("Position", 3), ("Normal", 3), ("UV", 3)):
        assert result[name].shape == (RES, RES, channels), name
    hit = result["combined"][..., 3] > 0.5
    assert np.allclose(result["Position"][hit][:, 2], 0.0, atol=1e-5)  # the plane z = 0
    assert 0.0 < result["seconds"] < 30.0
    assert Path(result["png"]).is_file() and Path(result["exr"]).is_file()
    assert "bpy" not in sys.modules


@pytest.mark.bpy
@needs_bpy
@needs_oiio
def test_compile_error_carries_oslc_messages(tmp_path: Path) -> None:
    from rsl_bridge.blender.client import RenderError, render_subprocess

    bad = "shader bad(output closure color Cout = 0) { Cout = no_such_function(); }\n"
    with pytest.raises(RenderError) as info:
        render_subprocess(bad, "plane", None, RES, 1, tmp_path)
    assert info.value.kind == "compile"
    assert "no_such_function" in str(info.value)
    assert not (tmp_path / "render.exr").exists()


@pytest.mark.bpy
@needs_bpy
def test_worker_rejects_a_bad_job(tmp_path: Path) -> None:
    job = tmp_path / "job.json"
    job.write_text(json.dumps({"osl": str(tmp_path / "missing.osl"), "scene": "plane",
                               "output": str(tmp_path / "x.exr")}))
    proc = subprocess.run([sys.executable, "-m", "rsl_bridge.blender.render_worker", str(job)],
                          capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert proc.returncode == 2, proc.stderr
    result = json.loads((tmp_path / "x.exr.json").read_text())
    assert result["ok"] is False and result["kind"] == "job"
    assert "Traceback" not in proc.stderr


IN_PROCESS = r"""
import json, sys
sys.path.insert(0, sys.argv[1])
import bpy
from rsl_bridge.api import Options, translate_file
from rsl_bridge.blender.render import (OSLCompileError, make_script_material, render_osl,
                                       save_png, setup_osl_path)
site = setup_osl_path()
out = {"site_first": sys.path[0] == site}
tr = translate_file(sys.argv[2] + "/plastic.sl", Options(mode="exact"))
r = render_osl(tr.osl, "plane", tr.rig, resolution=32, samples=1, out_path=sys.argv[3] + "/a.exr")
save_png(sys.argv[3] + "/plastic.png", r["combined"])
c = r["combined"]
out.update(shape=list(c.shape), max=float(c[..., :3].max()), seconds=r["seconds"],
           passes=sorted(k for k in r if k[0].isupper()))
mat, node = make_script_material("m", tr.osl, "surface")
out["sockets"] = [[s.identifier, s.name, s.bl_idname] for s in node.inputs]
out["outputs"] = [s.identifier for s in node.outputs]
out["surface_link"] = [l.from_socket.identifier for l in mat.node_tree.links
                       if l.to_socket.name == "Surface"]
before = (len(bpy.data.materials), len(bpy.data.texts))
try:
    make_script_material("bad", "shader bad(output closure color Cout = 0) { Cout = nope(); }")
    out["error"] = None
except OSLCompileError as exc:
    out["error"] = exc.messages
out["left_behind"] = [len(bpy.data.materials) - before[0], len(bpy.data.texts) - before[1]]
import OpenImageIO
out["oiio"] = OpenImageIO.__file__
print("RESULT" + json.dumps(out))
"""


@pytest.mark.bpy
@needs_bpy
def test_render_osl_and_make_script_material_in_bpy(tmp_path: Path) -> None:
    proc = subprocess.run([sys.executable, "-c", IN_PROCESS, str(ROOT), str(SEED), str(tmp_path)],
                          capture_output=True, text=True, timeout=120)
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT")]
    assert proc.returncode == 0 and lines, proc.stderr[-3000:]
    out = json.loads(lines[-1][len("RESULT"):])
    assert out["site_first"]
    assert out["shape"] == [32, 32, 4] and 0.05 < out["max"]
    assert out["passes"] == ["Depth", "Normal", "Position", "UV"]
    sockets = {ident: (name, kind) for ident, name, kind in out["sockets"]}
    assert sockets["Ks"] == ("Ks", "NodeSocketFloat")
    assert sockets["specularcolor"] == ("specularcolor", "NodeSocketColor")
    assert sockets["key_from"] == ("key from", "NodeSocketVector")  # rig light sockets
    assert out["outputs"] == ["Cout"] and out["surface_link"] == ["Cout"]
    assert out["error"] and "nope" in out["error"]
    assert out["left_behind"] == [0, 0]
    assert "bpy" in out["oiio"]  # the OpenImageIO bundled with bpy, not the PyPI one
    assert (tmp_path / "plastic.png").stat().st_size > 100
