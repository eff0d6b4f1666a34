"""The built-in scenes: the numpy ray caster against geometry, and against Cycles' passes.

The bpy tests run Blender in a subprocess (a crash there cannot take pytest down): it builds
each scene with rsl_bridge.blender.scenes, renders 32 x 32 at 1 sample per pixel with the
Position, Normal and UV passes, and dumps them with the mesh as Blender holds it. The
numpy side (rsl_bridge.scenes.shade_points) must give the same P, N (up to the viewer
flip Cycles applies), s, t and hit mask (except at silhouette pixels).
"""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rsl_bridge.rig import FOUR_PI_SQUARED
from rsl_bridge.scenes import (
    SCENE_NAMES,
    SEED_PATCH_ST,
    Camera,
    get_scene,
    plane_mesh,
    shade_points,
    shade_scene,
    uv_sphere_mesh,
)

ROOT = Path(__file__).resolve().parents[1]
RES = 32
#: Measured: plane and patch agree to 7e-7; the sphere to 2.1e-5, at grazing pixels
#: (cos 0.09), where the float32 camera rotation's ~4e-7 rad error is magnified.
TOL = 1e-4


# --- numpy side only -------------------------------------------------------------------------


def test_keys_and_shapes() -> None:
    g = shade_points("plane", 16, 8)
    scalar = {"hit", "u", "v", "s", "t", "du", "dv", "triangle"}
    for key, value in g.items():
        width = 4 if key in ("Dxuvst", "Dyuvst") else 3  # Dx, Dy of u, v, s, t
        assert value.shape == ((8, 16) if key in scalar else (8, 16, width)), key
    assert g["hit"].dtype == bool
    assert set(g) == scalar | {"P", "N", "Ng", "I", "E", "dPdu", "dPdv", "dPdx", "dPdy",
                               "DxP", "DyP", "Dxuvst", "Dyuvst"}


def test_plane_is_analytic() -> None:
    g = shade_points("plane", 64)
    hit = g["hit"]
    P = g["P"][hit]
    assert np.allclose(P[:, 2], 0.0, atol=1e-12)
    assert np.allclose(g["u"][hit], (P[:, 0] + 1) / 2) and np.allclose(
        g["v"][hit], (P[:, 1] + 1) / 2
    )
    assert np.array_equal(g["s"], g["u"]) and np.array_equal(g["t"], g["v"])
    assert np.allclose(g["N"][hit], (0, 0, 1)) and np.allclose(g["Ng"][hit], (0, 0, 1))
    assert np.allclose(g["I"], (g["P"] - (0, 0, 5)) * hit[..., None])
    assert np.allclose(g["dPdu"][hit], (2, 0, 0)) and np.allclose(g["dPdv"][hit], (0, 2, 0))
    # camera 5 above, horizontal fov 2 atan(18/50): one pixel is 2 * 5 * 0.36 / 64 wide
    pixel = 2 * 5 * 0.36 / 64
    assert np.allclose(g["dPdx"][hit], (pixel, 0, 0)) and np.allclose(g["dPdy"][hit], (0, pixel, 0))
    # du, dv: filterwidth(u) with Cycles' derivatives (a disc of |DxP|; u = (x + 1) / 2)
    disc = np.linalg.norm(g["DxP"][hit], axis=-1)
    assert np.allclose(g["du"][hit], disc / 2) and np.allclose(g["dv"][hit], disc / 2)
    assert disc.max() == pytest.approx(pixel, rel=2e-3) and disc.min() > 0.9 * pixel
    # row 0 is the top of the picture: world y decreases down the rows
    rows = np.nonzero(hit.any(axis=1))[0]
    assert g["P"][rows[0], 32, 1] > 0.9 and g["P"][rows[-1], 32, 1] < -0.9
    assert g["P"][32, np.nonzero(hit[32])[0][0], 0] < -0.9
    # pixel centres: (0.5 + col) / 64 across the 2 * 1.8 wide view at z = 0
    assert g["P"][32, 40, 0] == pytest.approx((2 * 40.5 / 64 - 1) * 1.8)
    assert (~hit).sum() and not np.any(g["P"][~hit])


def test_patch_orientation_and_st() -> None:
    g = shade_points("patch", 64)
    hit = g["hit"]
    P, u, v = g["P"][hit], g["u"][hit], g["v"][hit]
    # the seed's corner order: u along +x, v along -y, facing the camera (+z)
    assert np.allclose(u, (P[:, 0] + 1) / 2) and np.allclose(v, (1 - P[:, 1]) / 2)
    assert np.allclose(g["N"][hit], (0, 0, 1))
    assert np.allclose(g["dPdu"][hit], (2, 0, 0)) and np.allclose(g["dPdv"][hit], (0, -2, 0))
    st = np.asarray(SEED_PATCH_ST)
    w = np.stack([(1 - u) * (1 - v), u * (1 - v), (1 - u) * v, u * v], axis=-1)
    exact = w @ st
    err = np.abs(np.stack([g["s"][hit], g["t"][hit]], -1) - exact).max()
    assert err < 3e-4  # the 32 x 32 grid's linear interpolation of the bilinear st


def test_sphere_layout() -> None:
    g = shade_points("sphere", 64)
    hit = g["hit"]
    P, N = g["P"][hit], g["N"][hit]
    r = np.linalg.norm(P, axis=-1)
    assert r.max() <= 1 + 1e-12 and r.min() > math.cos(math.pi / 32) - 1e-9
    assert np.all(np.sum(N * P, -1) > 0.99 * r) and np.allclose(np.linalg.norm(N, axis=-1), 1)
    assert np.all(np.sum(g["Ng"][hit] * g["I"][hit], -1) < 0)  # front faces only
    lon = np.arctan2(P[:, 1], P[:, 0])
    u_expect = 0.5 + lon / (2 * np.pi)
    assert np.abs(g["u"][hit] - u_expect).max() < 2e-3
    assert np.abs(g["v"][hit] - (0.5 + np.arcsin(P[:, 2] / r) / np.pi)).max() < 2e-3
    # right-handed: east x north = outward
    cross = np.cross(g["dPdu"][hit], g["dPdv"][hit])
    assert np.all(np.sum(cross * P, -1) > 0)
    assert g["du"][hit].min() > 0 and g["dv"][hit].min() > 0


def test_meshes() -> None:
    plane = plane_mesh()
    assert plane.faces == ((0, 1, 3, 2),)
    assert plane.triangles().tolist() == [[0, 1, 2], [0, 2, 3]]
    sphere = uv_sphere_mesh()
    assert len(sphere.positions) == 2 + 64 * 31 and len(sphere.faces) == 64 * 32
    assert len(sphere.triangles()) == 64 * 30 * 2 + 128
    for name in SCENE_NAMES:
        scene = get_scene(name)
        assert scene.name == name and len(scene.rig.lights) >= 2
    with pytest.raises(KeyError):
        get_scene("teapot")


# --- against Blender -------------------------------------------------------------------------

BPY_SCRIPT = r"""
import json, sys
from pathlib import Path
import numpy as np
sys.path.insert(0, sys.argv[1])
import bpy
from rsl_bridge.blender import scenes as bs

out = Path(sys.argv[2])
meta = {}
resolution = int(sys.argv[3])
for name in sys.argv[4:]:
    scene = bs.build_scene(name, resolution=resolution)
    passes = bs.render_passes(out / f"{name}.exr")
    me = bpy.data.objects[name].data
    me.calc_loop_triangles()
    arrays = {f"pass_{k}": v for k, v in passes.items()}
    arrays["loop_tris"] = np.array([t.loops[:] for t in me.loop_triangles])
    arrays["positions"] = np.array([v.co[:] for v in me.vertices])
    arrays["corner_normals"] = np.array([c.vector[:] for c in me.corner_normals])
    for layer in me.uv_layers:
        arrays["uv_" + layer.name] = np.array([d.uv[:] for d in layer.data])
    np.savez(out / f"{name}.npz", **arrays)
    lights = {}
    for obj in scene.objects:
        if obj.type == "LIGHT":
            lamp = obj.data
            lights[obj.name] = {
                "type": lamp.type, "energy": lamp.energy, "color": lamp.color[:],
                "location": obj.matrix_world.translation[:],
                "direction": (-obj.matrix_world.col[2].xyz)[:],
                "spot_size": getattr(lamp, "spot_size", 0.0),
                "spot_blend": getattr(lamp, "spot_blend", 0.0),
                "rsl_shader": obj["rsl_shader"], "rsl_extra": obj["rsl_extra"],
            }
    meta[name] = {
        "active_render": [l.name for l in me.uv_layers if l.active_render],
        "normals_domain": me.normals_domain,
        "lights": lights,
        "world": scene.world.color[:],
        "lens": scene.camera.data.lens,
    }

# the plane seen from below: Cycles flips N toward the viewer, RSL does not
scene = bs.build_scene("plane", resolution=resolution)
bs.add_camera(scene, bs.data.Camera((0.0, 0.0, -5.0), (0.0, 0.0, 1.0), (0.0, 1.0, 0.0)))
passes = bs.render_passes(out / "plane_below.exr")
np.savez(out / "plane_below.npz", **{f"pass_{k}": v for k, v in passes.items()})

# the sample .blend files, re-rendered at this resolution
for name in sys.argv[4:]:
    path = Path(sys.argv[1]) / "sample_blends" / f"{name}.blend"
    if path.exists():
        bpy.ops.wm.open_mainfile(filepath=str(path))
        bpy.context.scene.render.resolution_x = bpy.context.scene.render.resolution_y = resolution
        passes = bs.render_passes(out / f"sample_{name}.exr")
        np.savez(out / f"sample_{name}.npz", **{f"pass_{k}": v for k, v in passes.items()})
        meta[name]["sample_scene_property"] = bpy.context.scene.get("rsl_bridge_scene")

bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.mesh.primitive_uv_sphere_add(segments=64, ring_count=32, radius=1)
me = bpy.context.object.data
np.savez(out / "primitive_sphere.npz",
         positions=np.array([v.co[:] for v in me.vertices]),
         corner_verts=np.array([l.vertex_index for l in me.loops]),
         face_sizes=np.array([p.loop_total for p in me.polygons]),
         uv=np.array([d.uv[:] for d in me.uv_layers[0].data]))
(out / "meta.json").write_text(json.dumps(meta))
"""


@pytest.fixture(scope="module")
def blender(tmp_path_factory: pytest.TempPathFactory) -> Path:
    if importlib.util.find_spec("bpy") is None:
        pytest.skip("bpy is not installed in this Python")
    out = tmp_path_factory.mktemp("blender_scenes")
    proc = subprocess.run(
        [sys.executable, "-c", BPY_SCRIPT, str(ROOT), str(out), str(RES), *SCENE_NAMES],
        capture_output=True,
        text=True,
        timeout=600,
    )
    if proc.returncode != 0:
        pytest.fail(f"Blender subprocess failed ({proc.returncode}):\n{proc.stderr[-4000:]}")
    return out


def load(blender: Path, name: str) -> dict[str, np.ndarray]:
    return dict(np.load(blender / f"{name}.npz"))


def silhouette(mask: np.ndarray) -> np.ndarray:
    """Pixels whose 3 x 3 neighbourhood is not all hit or all missed."""
    padded = np.pad(mask, 1, mode="edge")
    h, w = mask.shape
    views = [padded[r : r + h, c : c + w] for r in range(3) for c in range(3)]
    return np.any([v != mask for v in views], axis=0)


def assert_passes_agree(b: dict[str, np.ndarray], g: dict[str, np.ndarray], label: str) -> None:
    cycles_hit = b["pass_Combined"][..., 3] > 0
    hit = g["hit"]
    assert hit.sum() > 100
    assert np.array_equal(hit & ~silhouette(hit), cycles_hit & ~silhouette(hit))
    both = hit & cycles_hit
    assert both.sum() >= hit.sum() - silhouette(hit).sum()
    dP = np.abs(b["pass_Position"][both] - g["P"][both]).max()
    facing = np.where(np.sum(g["Ng"] * g["I"], -1) > 0, -1.0, 1.0)[..., None]
    dN = np.abs(b["pass_Normal"][both] - (g["N"] * facing)[both]).max()
    st = np.stack([g["s"], g["t"]], -1)
    dst = np.abs(b["pass_UV"][..., :2][both] - st[both]).max()
    print(f"{label}: max |dP| {dP:.2e}, |dN| {dN:.2e}, |dst| {dst:.2e} over {both.sum()} pixels")
    assert dP < TOL and dN < TOL and dst < TOL
    assert np.all(b["pass_Position"][~cycles_hit] == 0)


@pytest.mark.bpy
@pytest.mark.parametrize("name", SCENE_NAMES)
def test_passes_agree_with_cycles(blender: Path, name: str) -> None:
    assert_passes_agree(load(blender, name), shade_points(name, RES), name)


def _sample_names() -> tuple[str, ...]:
    """The scenes sample_blends/make_samples.py writes (the test-only ones, such as the
    occluder, have no sample file)."""
    import importlib.util

    path = Path(__file__).resolve().parents[1] / "sample_blends" / "make_samples.py"
    spec = importlib.util.spec_from_file_location("make_samples", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return tuple(module.SAMPLES)


@pytest.mark.bpy
@pytest.mark.parametrize("name", _sample_names())
def test_sample_blends_agree_with_cycles(blender: Path, name: str) -> None:
    path = blender / f"sample_{name}.npz"
    assert path.exists(), f"sample_blends/{name}.blend is missing (run sample_blends/make_samples.py)"
    assert_passes_agree(dict(np.load(path)), shade_points(name, RES), f"{name}.blend")
    meta = json.loads((blender / "meta.json").read_text())[name]
    assert meta["sample_scene_property"] == name


@pytest.mark.bpy
def test_backfacing_normal_is_not_flipped(blender: Path) -> None:
    below = dataclasses.replace(
        get_scene("plane"), camera=Camera((0.0, 0.0, -5.0), (0.0, 0.0, 1.0), (0.0, 1.0, 0.0))
    )
    g = shade_scene(below, RES, RES)
    hit = g["hit"]
    assert np.allclose(g["N"][hit], (0, 0, 1)) and np.allclose(g["Ng"][hit], (0, 0, 1))
    b = dict(np.load(blender / "plane_below.npz"))
    assert np.allclose(b["pass_Normal"][hit], (0, 0, -1))
    assert_passes_agree(b, g, "plane from below")


def test_sample_blends_are_small() -> None:
    for name in SCENE_NAMES:
        path = ROOT / "sample_blends" / f"{name}.blend"
        if path.exists():
            assert path.stat().st_size < 1 << 20, path


@pytest.mark.bpy
@pytest.mark.parametrize("name", SCENE_NAMES)
def test_blender_mesh_is_the_data_mesh(blender: Path, name: str) -> None:
    b = load(blender, name)
    mesh = get_scene(name).mesh
    assert np.array_equal(b["loop_tris"], mesh.triangles())
    assert np.abs(b["positions"] - mesh.positions).max() < 1e-6
    assert np.abs(b["uv_UVMap"] - mesh.uv).max() < 1e-6
    meta = json.loads((blender / "meta.json").read_text())[name]
    if mesh.st is not None:
        assert meta["active_render"] == ["st"]
        assert np.abs(b["uv_st"] - mesh.st).max() < 1e-6
    else:
        assert meta["active_render"] == ["UVMap"] and "uv_st" not in b
    if mesh.normals is not None:
        assert meta["normals_domain"] == "POINT"
        normals = mesh.normals[mesh.corner_verts]
        assert np.abs(b["corner_normals"] - normals).max() < 1e-6
    else:
        assert meta["normals_domain"] == "FACE"


@pytest.mark.bpy
def test_uv_sphere_matches_blenders_primitive(blender: Path) -> None:
    """Same vertices (in another order), same polygons with the same first corner and
    corner order (so the same triangles), same UVs per corner."""
    prim = dict(np.load(blender / "primitive_sphere.npz"))
    mesh = uv_sphere_mesh()
    dist = np.linalg.norm(prim["positions"][:, None] - mesh.positions[None], axis=-1)
    ours_of = dist.argmin(axis=1)
    assert dist.min(axis=1).max() < 1e-6
    assert len(set(ours_of.tolist())) == len(mesh.positions)
    faces = {}
    start = 0
    for face in mesh.faces:
        faces[frozenset(face)] = (face, mesh.uv[start : start + len(face)])
        start += len(face)
    assert len(prim["face_sizes"]) == len(mesh.faces)
    start = 0
    for size in prim["face_sizes"]:
        face = tuple(ours_of[prim["corner_verts"][start : start + size]].tolist())
        uv = prim["uv"][start : start + size]
        start += size
        our_face, our_uv = faces[frozenset(face)]
        assert face == our_face
        assert np.abs(uv - our_uv).max() < 1e-6, face


@pytest.mark.bpy
def test_lights_from_rig(blender: Path) -> None:
    meta = json.loads((blender / "meta.json").read_text())["lights"]
    lights = meta["lights"]
    assert {k: v["type"] for k, v in lights.items()} == {
        "key": "POINT",
        "sun": "SUN",
        "spot": "SPOT",
    }
    assert lights["key"]["energy"] == pytest.approx(1000.0)
    assert lights["key"]["location"] == pytest.approx((-3.0, -4.0, 5.0))
    assert lights["sun"]["energy"] == pytest.approx(1.0)
    sun_dir = np.array([-1.0, 0.5, -1.0]) / 1.5
    assert lights["sun"]["direction"] == pytest.approx(sun_dir.tolist(), abs=1e-6)
    spot = lights["spot"]
    assert spot["energy"] == pytest.approx(500.0)
    assert spot["spot_size"] == pytest.approx(math.radians(20.0))
    assert spot["spot_blend"] == pytest.approx(0.5)
    assert spot["direction"] == pytest.approx((np.array([-1, 1, -1]) / 3**0.5).tolist(), abs=1e-6)
    assert json.loads(spot["rsl_extra"]) == {"beamdistribution": 0.0}
    # the rig's ambient light reaches the picture through the shader's ambient() term:
    # the world stays black so that physical mode's closures are not lit twice
    assert meta["world"] == pytest.approx((0.0, 0.0, 0.0))
    default = json.loads((blender / "meta.json").read_text())["plane"]["lights"]
    assert default["key"]["energy"] == pytest.approx(50.0 * FOUR_PI_SQUARED)
