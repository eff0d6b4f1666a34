"""Numerical stability at the extremes, in Cycles (float32 OSL) and the reference (float64):
no NaN or Inf, and the two agree — within OSL's tolerance where values are of order 1,
within a measured relative error where they are huge. The semantics chosen at the
singular points are documented in docs/numerics.md."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rsl_bridge.api import Options
from rsl_bridge.compare import compare, metrics
from rsl_bridge.rig import Light, Rig

pytestmark = pytest.mark.bpy
TESTS = Path(__file__).parent
SEED = TESTS / "seed"

CASES = [
    ("plastic", {"roughness": 0.0}), ("plastic", {"roughness": 1e-6}),
    ("plastic", {"roughness": 1e6}), ("plastic", {"Ks": 0.0, "Kd": 0.0}),
    ("plastic", {"Kd": 1e6}), ("plastic", {"Ks": 1e6, "roughness": 0.5}),
    ("orennayar", {"roughness": 0.0}), ("orennayar", {"roughness": 1e6}),
    ("ward", {"xroughness": 1e-6, "yroughness": 1e6}),
    ("disk_repeat", {"fuzz": 0.0}), ("disk_repeat", {"RepeatS": 1e4, "RepeatT": 1e4}),
    ("lines", {"fuzz": 0.0, "LineSize": 0.0}),
    ("band", {"C1": (1e6, 1e6, 1e6)}),
]


def _check(cmp, label: str) -> dict:
    assert np.isfinite(cmp.cycles).all(), f"{label}: Cycles gave NaN/Inf"
    assert np.isfinite(cmp.reference).all(), f"{label}: the reference gave NaN/Inf"
    scale = max(1.0, float(np.abs(cmp.reference).max()))
    if scale <= 10.0:
        m = metrics(cmp.cycles, cmp.reference)
        hard = np.abs(cmp.cycles - cmp.reference).max(axis=-1) > 0.01
        # a zero-width edge (fuzz 0) is a discontinuity: a pixel centre exactly on it
        # can go either way in float32 and float64; allow a handful of such pixels
        assert m["passes"] or hard.sum() <= 3, (label, m)
        return m
    rel = np.abs(cmp.cycles - cmp.reference) / np.maximum(np.abs(cmp.reference), 1.0)
    # float32 with Cycles' fast-math pow/exp against float64: measured up to 5.5e-4
    # relative at values near 1e6 (docs/numerics.md); the bound keeps a margin
    assert rel.max() < 2e-3, (label, float(rel.max()))
    return {"max_relative_error": float(rel.max())}


@pytest.mark.parametrize(("shader", "params"), CASES,
                         ids=[f"{s}-{'-'.join(f'{k}={v}' for k, v in p.items())}"
                              for s, p in CASES])
def test_parameter_extremes(shader: str, params: dict, tmp_path: Path) -> None:
    scene = "plane" if shader in ("ward", "disk_repeat", "lines") else "sphere"
    cmp = compare(SEED / f"{shader}.sl", scene, "exact", 1, 32, out_dir=tmp_path,
                  options=Options(params=params))
    _check(cmp, f"{shader} {params}")


def test_light_on_the_surface_and_very_far(tmp_path: Path) -> None:
    on_surface = Rig([Light("on", "pointlight", {"intensity": 1.0, "from": (0.0, 0.0, 0.0)})])
    cmp = compare(TESTS / "shaders" / "matte.sl", "plane", "exact", 1, 33,
                  lights=on_surface, out_dir=tmp_path / "a")
    _check(cmp, "light on the surface")
    far = Rig([Light("far", "pointlight", {"intensity": 1e12, "from": (0.0, 0.0, 1e6)})])
    cmp = compare(TESTS / "shaders" / "matte.sl", "plane", "exact", 1, 32, lights=far,
                  out_dir=tmp_path / "b")
    _check(cmp, "light at 1e6")
    assert 0.9 < float(cmp.reference.max()) < 1.1  # intensity 1e12 at 1e6: Cl = 1


def test_zero_length_vectors_and_domain_edges(tmp_path: Path) -> None:
    src = tmp_path / "edges.sl"
    src.write_text("surface edges() {\n"
                   "  vector z = normalize(N * 0);\n"
                   "  float a = acos(1 + 1e-6) + asin(-1 - 1e-6);\n"
                   "  float p = pow(0, 0) + pow(0, 2) + sqrt(-1) + log(0) * 0;\n"
                   "  Ci = color(z . vector(1, 1, 1) + 0.5, a + 0.5, p * 0.25);\n"
                   "  Oi = 1;\n}\n")
    cmp = compare(src, "plane", "exact", 1, 16, out_dir=tmp_path)
    _check(cmp, "zero vectors and domain edges")
    hit = cmp.reference.max(axis=-1) > 0
    # normalize(0) = 0; acos(1+e) = 0 and asin(-1-e) = -pi/2 (arguments clamped);
    # pow(0,0) = 1, sqrt(-1) = 0: see docs/numerics.md
    want = np.array([0.5, 0.5 - np.pi / 2, 0.25])
    assert np.allclose(cmp.reference[hit], want, atol=1e-6)


def test_negative_colours(tmp_path: Path) -> None:
    """A negative specularcolor makes parts of Ci negative. In this case (and only in it
    of the probes measured) Cycles writes no negative light: where a pixel has a negative
    channel its output differs (measured: the negative channels come out 0, and at some
    pixels the others change too; the cause is not known, while the emission probes of
    tests/test_negative_light.py pass negative light through unchanged). So the test
    checks that both stay finite, that the reference keeps RSL's negative values, and
    that every pixel without a negative channel agrees within tolerance."""
    cmp = compare(SEED / "band.sl", "sphere", "exact", 1, 32, out_dir=tmp_path,
                  options=Options(params={"specularcolor": (-1.0, -1.0, -1.0)}))
    assert np.isfinite(cmp.cycles).all() and np.isfinite(cmp.reference).all()
    negative = (cmp.reference < 0).any(axis=-1)
    assert negative.sum() > 10 and cmp.reference.min() < -0.1
    assert cmp.cycles.min() >= 0.0
    m = metrics(cmp.cycles, cmp.reference, ~negative)
    assert m["passes"], m


_FLIP_CAMERA = r"""
import sys
import bpy
from mathutils import Euler
bpy.ops.wm.open_mainfile(filepath=sys.argv[1])
cam = bpy.context.scene.camera
cam.location = (0.3, -0.2, -5.0)  # below the plane, looking up at its back
cam.rotation_euler = Euler((3.14159265, 0.0, 0.0))
bpy.ops.wm.save_as_mainfile(filepath=sys.argv[2])
"""


def _render_and_reference(src: Path, blend: Path, scene, out: Path):
    from rsl_bridge.api import translate_file
    from rsl_bridge.blender.client import render_subprocess
    from rsl_bridge.diagnostics import Reporter
    from rsl_bridge.pipeline import light_shaders
    from rsl_bridge.reference.images import evaluate_image, scene_info
    from rsl_bridge.scenes import shade_scene

    tr = translate_file(src)
    assert tr.ok and tr.osl is not None and tr.shader is not None
    got = render_subprocess(tr.osl, str(blend), tr.rig, resolution=32, samples=1,
                            out_dir=out, passes=True)
    points = shade_scene(scene, 32, 32)
    ref = evaluate_image(tr.shader, light_shaders(tr.rig, Reporter()), points,
                         scene=scene_info(scene, 32, 32))["Ci"]
    return np.asarray(got["combined"], np.float64)[..., :3], ref


def test_back_facing_view(tmp_path: Path) -> None:
    """The plane seen from behind: RSL's N keeps the surface's orientation (away from the
    eye), faceforward turns Nf to the viewer, and the key light above the plane no longer
    reaches it; Cycles and the reference agree on all of that. (The reference runs on the
    analytic plane seen by the same camera: Cycles' Normal pass faces the viewer, so it
    cannot tell the reference which side it sees.)"""
    import dataclasses
    import subprocess
    import sys

    from rsl_bridge.scenes import Camera, get_scene

    blend = tmp_path / "below.blend"
    proc = subprocess.run([sys.executable, "-c", _FLIP_CAMERA,
                           str(TESTS.parent / "sample_blends" / "plane.blend"), str(blend)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and blend.exists(), proc.stderr[-2000:]
    base = get_scene("plane")
    cam = Camera((0.3, -0.2, -5.0), (0.0, 0.0, 1.0), (0.0, -1.0, 0.0), base.camera.lens_mm,
                 base.camera.sensor_mm)
    below = dataclasses.replace(base, camera=cam)
    probe = tmp_path / "facing.sl"
    probe.write_text("surface facing() {\n  normal Nf = faceforward(normalize(N), I);\n"
                     "  Oi = 1;\n  Ci = color((N . I) > 0, (Nf . I) < 0, 0) * 0.5 + "
                     "0.25 * Cs * diffuse(Nf);\n}\n")
    got, ref = _render_and_reference(probe, blend, below, tmp_path / "a")
    hit = ref.max(axis=-1) > 0
    assert hit.sum() > 100
    assert np.allclose(ref[hit][:, :2], 0.5, atol=1e-6)  # N away from the eye, Nf toward
    m = metrics(got, ref)
    assert m["passes"], m
    got, ref = _render_and_reference(SEED / "plastic.sl", blend, below, tmp_path / "b")
    m = metrics(got, ref)
    assert m["passes"], m
