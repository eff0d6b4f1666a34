"""The numpy port of OSL's noise (rsl_bridge.reference.noise).

Three kinds of check:
- OSL's own unit-test values (OpenShadingLanguage ``src/liboslnoise/oslnoise_test.cpp``,
  given there to about 6 digits) and values worked out by hand from the algorithm;
- properties: ranges, zeros on the lattice, continuity, periodicity, cells;
- the real thing: Cycles 5.0 (the ``bpy`` wheel) renders an OSL shader that writes
  ``noise(...)`` of known points to a float EXR, and the port must agree with it.
  Measured on this machine: Perlin (all 1-4D, float and vector, signed, unsigned and
  periodic) within 1.1e-7 (float32 rounding; asserted: 1e-5); cell, periodic cell and
  hash noise bit-exact.
"""

from __future__ import annotations

import importlib.util
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from rsl_bridge.reference import noise as nz

# -- OSL's own reference values (oslnoise_test.cpp), x = i/4 for i = 0..8 ------------------

X9 = np.arange(9) / 4.0
S1 = [0, 0.316772, 0.3125, 0.0604248, 0, 0.211304, 0.5625, 0.467651, 0]
S2 = [0, 0.0874839, 0, 0.219915, 0, -0.32144, 0.3308, 0.567027, 0]
S3 = [0, -0.298763, 0.12275, 0.0533643, 0, -0.106914, -0.61375, -0.504605, 0]
S4 = [0, 0.261616, 0.1043, -0.0740929, 0, -0.0687704, -0.1043, 0.0645373, 0]
V1 = [(0, 0, 0), (0.316772, -0.416016, -0.267334), (0.3125, -0.75, -0.625),
      (0.0604248, -0.489258, -0.487061), (0, 0, 0), (0.211304, 0.43103, 0.351196),
      (0.5625, 0.5625, 0.1875), (0.467651, 0.247925, -0.124878), (0, 0, 0)]
V2 = [(0, 0, 0), (0.0874839, 0.414739, 0.0248834), (0, 0.4962, -0.4962),
      (0.219915, 0.414739, -0.546962), (0, 0, 0), (-0.32144, -0.290742, 0.526898),
      (0.3308, 0, 0.4962), (0.567027, 0.290742, 0.14888), (0, 0, 0)]
V3 = [(0, 0, 0), (-0.298763, -0.18861, 0.0753458), (0.12275, -0.491, 0),
      (0.0533643, -0.476305, -0.303479), (0, 0, 0), (-0.106914, 0.331779, 0.196719),
      (-0.61375, 0.36825, 0), (-0.504605, 0.0252173, 0.29568), (0, 0, 0)]
V4 = [(0, 0, 0), (0.261616, -0.0846003, 0.353395), (0.1043, -0.1043, -0.1043),
      (-0.0740929, -0.168687, -0.333449), (0, 0, 0), (-0.0687704, 0.0508762, 0.224071),
      (-0.1043, -0.15645, 0), (0.0645373, -0.14268, -0.229348), (0, 0, 0)]
REF_EPS = 2e-6  # the published values have 6 significant digits


@pytest.mark.parametrize(("dim", "expected"), [(1, S1), (2, S2), (3, S3), (4, S4)])
def test_snoise_matches_osl_unit_test(dim: int, expected: list[float]) -> None:
    got = nz.snoise(*([X9] * dim))
    np.testing.assert_allclose(got, expected, atol=REF_EPS)
    np.testing.assert_allclose(nz.noise(*([X9] * dim)), 0.5 + 0.5 * np.array(expected),
                               atol=1e-12 + REF_EPS)


@pytest.mark.parametrize(("dim", "expected"), [(1, V1), (2, V2), (3, V3), (4, V4)])
def test_vector_snoise_matches_osl_unit_test(dim: int, expected: list) -> None:
    got = nz.snoise(*([X9] * dim), vector=True)
    assert got.shape == (9, 3)
    np.testing.assert_allclose(got, expected, atol=REF_EPS)


CELL = {1: [0.582426, 0.292355], 2: [0.860313, 0.241469], 3: [0.611068, 0.149855],
        4: [0.111573, 0.646492]}
VCELL = {1: [(0.860313, 0.842521, 0.974821), (0.295013, 0.241469, 0.0633514)],
         2: [(0.611068, 0.185824, 0.0413061), (0.73866, 0.149855, 0.984101)],
         3: [(0.111573, 0.3251, 0.339947), (0.576891, 0.646492, 0.270396)],
         4: [(0.14575, 0.0431595, 0.531032), (0.847126, 0.733529, 0.911791)]}
HASH = {1: [0.983315, 0.914303], 2: [0.716016, 0.360764], 3: [0.311887, 0.273953],
        4: [0.480826, 0.84257]}
VHASH = {1: [(0.253513, 0.658608, 0.718555), (0.673784, 0.825515, 0.827693)],
         2: [(0.172726, 0.779528, 0.780237), (0.431263, 0.443849, 0.592155)],
         3: [(0.59078, 0.79799, 0.0202766), (0.593547, 0.156555, 0.978352)],
         4: [(0.297735, 0.240833, 0.386421), (0.642915, 0.367309, 0.879035)]}


@pytest.mark.parametrize("dim", [1, 2, 3, 4])
def test_cell_and_hash_noise_match_osl_unit_test(dim: int) -> None:
    x = np.array([0.5, 1.5])
    args = [x] * dim
    np.testing.assert_allclose(nz.cellnoise(*args), CELL[dim], atol=1e-6)
    np.testing.assert_allclose(nz.cellnoise(*args, vector=True), VCELL[dim], atol=1e-6)
    np.testing.assert_allclose(nz.hashnoise(*args), HASH[dim], atol=1e-6)
    np.testing.assert_allclose(nz.hashnoise(*args, vector=True), VHASH[dim], atol=1e-6)


# -- by hand -------------------------------------------------------------------------------


def _grad1(h: int) -> int:
    g = 1 + (h & 7)
    return -g if h & 8 else g


def test_inthash_is_lookup3_final_mix() -> None:
    # one key: a = seed + k, b = c = seed, then bjfinal (lookup3's final()), done by hand
    def rot(x: int, k: int) -> int:
        return ((x << k) | (x >> (32 - k))) & 0xFFFFFFFF

    seed = (0xDEADBEEF + (1 << 2) + 13) & 0xFFFFFFFF
    for key in (0, 1, 7, 0xFFFFFFFF, 12345):
        a, b, c = (seed + key) & 0xFFFFFFFF, seed, seed
        for x, y, k in (("c", "b", 14), ("a", "c", 11), ("b", "a", 25), ("c", "b", 16),
                        ("a", "c", 4), ("b", "a", 14), ("c", "b", 24)):
            v = {"a": a, "b": b, "c": c}
            v[x] = ((v[x] ^ v[y]) - rot(v[y], k)) & 0xFFFFFFFF
            a, b, c = v["a"], v["b"], v["c"]
        assert int(nz.inthash(key)[0]) == c
    # negative integer keys wrap as C's static_cast<unsigned int>
    assert int(nz.inthash(-1)[0]) == int(nz.inthash(0xFFFFFFFF)[0])


def test_perlin_1d_by_hand() -> None:
    # x = 0.5: fade = 0.5, corners X=0,1 with remainders 0.5, -0.5; scale 1/4
    g0, g1 = _grad1(int(nz.inthash(0)[0])), _grad1(int(nz.inthash(1)[0]))
    assert nz.snoise(0.5) == pytest.approx(0.25 * (0.5 * g0 * 0.5 + 0.5 * g1 * -0.5))
    # x = 2.25: fade(0.25) = 0.103515625
    u = 0.103515625
    g2, g3 = _grad1(int(nz.inthash(2)[0])), _grad1(int(nz.inthash(3)[0]))
    expected = 0.25 * ((1 - u) * g2 * 0.25 + u * g3 * -0.75)
    assert nz.snoise(2.25) == pytest.approx(expected)
    assert nz.noise(2.25) == pytest.approx(0.5 * (expected + 1.0))


def test_cellnoise_by_hand() -> None:
    h = int(nz.inthash(3, -2)[0])
    expected = float(np.float32(h) * np.float32(1.0 / 4294967295.0))
    assert nz.cellnoise(3.7, -1.2) == expected
    assert nz.bits_to_01(np.array([0xFFFFFFFF], np.uint32))[0] == 1.0  # as OSL's float32


def test_scales_are_osls() -> None:
    assert nz.SCALES == {1: 0.25, 2: 0.6616, 3: 0.982, 4: 0.8344}


# -- shapes and names ----------------------------------------------------------------------


def test_shapes_uniform_varying_vector() -> None:
    assert isinstance(nz.snoise(0.3), float)
    assert isinstance(nz.cellnoise(0.3, 1.2), float)
    x = np.linspace(-2, 2, 5)
    assert nz.snoise(x).shape == (5,)
    assert nz.snoise(x, 0.5).shape == (5,)  # uniform and varying broadcast
    assert nz.snoise(x, vector=True).shape == (5, 3)
    assert nz.noise(0.1, 0.2, 0.3, vector=True).shape == (3,)
    p = np.stack([x, 2 * x, -x], -1)
    np.testing.assert_array_equal(nz.snoise(*nz.coords_of(p)), nz.snoise(x, 2 * x, -x))
    np.testing.assert_array_equal(nz.snoise(*nz.coords_of(p, 0.7)),
                                  nz.snoise(x, 2 * x, -x, 0.7))
    assert nz.perlin is nz.snoise and nz.uperlin is nz.noise
    with pytest.raises(ValueError):
        nz.snoise()
    with pytest.raises(ValueError):
        nz.snoise(1, 2, 3, 4, 5)
    with pytest.raises(ValueError):
        nz.osl_noise("simplex", (x,))


def test_osl_noise_dispatch() -> None:
    x = np.linspace(-3, 3, 11)
    np.testing.assert_array_equal(nz.osl_noise("perlin", (x, x)), nz.snoise(x, x))
    np.testing.assert_array_equal(nz.osl_noise("uperlin", (x,)), nz.noise(x))
    np.testing.assert_array_equal(nz.osl_noise("noise", (x,), vector=True),
                                  nz.noise(x, vector=True))
    np.testing.assert_array_equal(nz.osl_noise("cell", (x,)), nz.cellnoise(x))
    np.testing.assert_array_equal(nz.osl_noise("hash", (x,)), nz.hashnoise(x))
    np.testing.assert_array_equal(nz.osl_noise("perlin", (x,), (3,)), nz.psnoise((x,), (3,)))
    np.testing.assert_array_equal(nz.osl_noise("cell", (x,), (3,)), nz.pcellnoise((x,), (3,)))


def test_no_overflow_warnings_from_uint32_arithmetic() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        nz.snoise(12345.678)
        nz.cellnoise(-1e6, 3.5, 2.0, -7.0, vector=True)
        nz.hashnoise(np.float32(1.5))


# -- properties ----------------------------------------------------------------------------

RNG = np.random.default_rng(7)
PTS = RNG.uniform(-50, 50, size=(20000, 4))


@pytest.mark.parametrize("dim", [1, 2, 3, 4])
def test_ranges(dim: int) -> None:
    args = [PTS[:, k] for k in range(dim)]
    s = nz.snoise(*args)
    assert np.all(np.abs(s) <= 1.0) and s.std() > 0.1
    u = nz.noise(*args, vector=True)
    assert np.all((u >= 0) & (u <= 1))
    c = nz.cellnoise(*args, vector=True)
    assert np.all((c >= 0) & (c <= 1))
    assert abs(c.mean() - 0.5) < (0.1 if dim == 1 else 0.02)  # 1D: only 100 cells
    h = nz.hashnoise(*args)
    assert np.all((h >= 0) & (h <= 1)) and abs(h.mean() - 0.5) < 0.02


@pytest.mark.parametrize("dim", [1, 2, 3, 4])
def test_perlin_is_zero_on_the_lattice(dim: int) -> None:
    ints = np.floor(PTS[:200, :dim])
    assert np.all(nz.snoise(*ints.T) == 0)
    assert np.all(nz.snoise(*ints.T, vector=True) == 0)


@pytest.mark.parametrize("dim", [1, 2, 3, 4])
def test_continuity_including_cell_boundaries(dim: int) -> None:
    base = np.round(PTS[:500, :dim])  # integer lattice points: the cell boundaries
    for offset in (0.0, 0.37):
        p = base + offset
        for eps in (1e-6, -1e-6):
            q = p + eps
            d = np.abs(nz.snoise(*q.T, vector=True) - nz.snoise(*p.T, vector=True))
            assert d.max() < 1e-4  # |gradient| is at most a few units


def test_periodic_noise_repeats() -> None:
    p = PTS[:2000]
    periods = (3.0, 2.0, 4.0, 5.0)
    for dim in (1, 2, 3, 4):
        coords = [p[:, k] for k in range(dim)]
        per = periods[:dim]
        ref = nz.psnoise(coords, per, vector=True)
        shifted = [c + k * pp for c, pp, k in zip(coords, per, (2, -3, 1, 4), strict=False)]
        np.testing.assert_allclose(nz.psnoise(shifted, per, vector=True), ref, atol=1e-9)
        np.testing.assert_allclose(nz.pnoise(coords, per), 0.5 * (nz.psnoise(coords, per) + 1))
        cell = nz.pcellnoise(coords, per)
        np.testing.assert_array_equal(nz.pcellnoise(shifted, per), cell)
    # a non-integer period acts as its floor; below 1 as 1
    x = p[:, 0]
    np.testing.assert_array_equal(nz.psnoise((x,), (3.7,)), nz.psnoise((x,), (3.0,)))
    np.testing.assert_array_equal(nz.psnoise((x,), (0.2,)), nz.psnoise((x,), (1.0,)))
    # with periods beyond the sample range, periodic noise is the plain noise (positive x)
    xp = np.abs(x)
    np.testing.assert_allclose(nz.psnoise((xp,), (1000.0,)), nz.snoise(xp), atol=1e-12)


def test_cellnoise_is_constant_within_a_cell() -> None:
    cells = np.floor(PTS[:1000, :3])
    a = nz.cellnoise(*(cells + 0.01).T, vector=True)
    b = nz.cellnoise(*(cells + 0.99).T, vector=True)
    np.testing.assert_array_equal(a, b)
    c = nz.cellnoise(*(cells + [1.01, 0.5, 0.5]).T, vector=True)
    assert np.mean(np.all(a != c, axis=-1)) > 0.99
    # boundaries as OSL's unit test: floor() decides
    assert nz.cellnoise(1.0001) == nz.cellnoise(1.0)
    assert nz.cellnoise(0.9999) != nz.cellnoise(1.0)
    assert nz.cellnoise(-0.0001) == nz.cellnoise(-1.0)
    assert nz.cellnoise(-1.0001) == nz.cellnoise(-2.0)


def test_hashnoise_differs_for_every_float() -> None:
    x = np.float32(1.0)
    nxt = np.nextafter(x, np.float32(2.0))
    assert nz.hashnoise(float(x)) != nz.hashnoise(float(nxt))
    assert nz.hashnoise(0.9999) != nz.hashnoise(1.0)


def test_vector_channels_are_distinct() -> None:
    v = nz.snoise(*PTS[:1000, :3].T, vector=True)
    assert abs(np.corrcoef(v[:, 0], v[:, 1])[0, 1]) < 0.1
    assert abs(np.corrcoef(v[:, 1], v[:, 2])[0, 1]) < 0.1


# -- against Cycles ------------------------------------------------------------------------

WIDTH, HEIGHT = 64, 16  # one test per image row, one domain point per column

# All constants are dyadic rationals and the pixel centres half-integers, so the domain
# points are exact in float32 and float64 and never integers: Cycles and numpy see the
# very same inputs, whatever order or fused multiply-adds OSL's JIT uses.
NOISE_OSL = """
shader noise_probe(output closure color Cout = 0)
{
    float px = floor(P[0]) + 0.5;
    int row = (int) floor(8.0 - P[1]);
    point q = point(px * 0.171875 + 0.3125, px * 0.09375 - 1.6875, px * 0.0546875 + 0.453125);
    float t = px * 0.1328125 + 0.203125;
    vector per = vector(3.0, 2.0, 4.0);
    vector vv = 0;
    color c = 0;
    if (row == 0) c = color(noise("perlin", q[0]), noise("perlin", q[0], q[1]), noise("perlin", q));
    else if (row == 1) c = color(noise("perlin", q, t), noise("uperlin", q), noise(q));
    else if (row == 2) { vv = noise("perlin", q[0]); c = color(vv); }
    else if (row == 3) { vv = noise("perlin", q[0], q[1]); c = color(vv); }
    else if (row == 4) { vv = noise("perlin", q); c = color(vv); }
    else if (row == 5) { vv = noise("perlin", q, t); c = color(vv); }
    else if (row == 6) c = color(cellnoise(q[0]), cellnoise(q[0], q[1]), cellnoise(q));
    else if (row == 7) c = color(cellnoise(q, t), hashnoise(q[0]), hashnoise(q));
    else if (row == 8) { vv = cellnoise(q); c = color(vv); }
    else if (row == 9) { vv = cellnoise(q, t); c = color(vv); }
    else if (row == 10) c = color(pnoise("perlin", q, per), pnoise(q, vector(3.0, 2.5, 4.0)),
                                  pnoise("perlin", q[0], q[1], 3.0, 2.0));
    else if (row == 11) { vv = pnoise("perlin", q, t, per, 5.0); c = color(vv); }
    else if (row == 12) c = color(pnoise("cell", q, per), hashnoise(q, t), hashnoise(q[0], q[1]));
    else if (row == 13) { vv = hashnoise(q); c = color(vv); }
    else if (row == 14) { vv = noise("uperlin", q[0], q[1]); c = color(vv); }
    else c = color(q);
    Cout = emission() * c;
}
"""

# Runs in a child process (a crash in Blender cannot take pytest down). argv: osl file,
# exr file, width, height, npy file. Settings from docs/cycles.md "Exact comparisons".
RENDER_SCRIPT = r"""
import sys
import bpy
sys.path.insert(0, bpy.utils.resource_path("LOCAL") + "/python/lib/python3.11/site-packages")
import numpy as np
import OpenImageIO as oiio   # the one bundled with bpy
import cycles.osl

osl_path, exr_path, width, height, npy_path = sys.argv[1:6]
width, height = int(width), int(height)
bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.engine = "CYCLES"
scene.cycles.device = "CPU"
scene.cycles.shading_system = True
scene.cycles.samples = 1
scene.cycles.use_denoising = False
scene.cycles.use_adaptive_sampling = False
scene.cycles.filter_width = 0.01
scene.cycles.max_bounces = 0
scene.view_settings.view_transform = "Standard"
scene.render.resolution_x = width
scene.render.resolution_y = height
scene.render.resolution_percentage = 100
scene.render.image_settings.file_format = "OPEN_EXR"
scene.render.image_settings.color_depth = "32"
scene.render.filepath = exr_path

size = 10.0 * width
mesh = bpy.data.meshes.new("plane")
mesh.from_pydata([(-size, -size, 0), (size, -size, 0), (size, size, 0), (-size, size, 0)],
                 [], [(0, 1, 2, 3)])
plane = bpy.data.objects.new("plane", mesh)
scene.collection.objects.link(plane)
cam = bpy.data.cameras.new("cam")
cam.type = "ORTHO"
cam.ortho_scale = float(max(width, height))   # one world unit per pixel
cam_ob = bpy.data.objects.new("cam", cam)
cam_ob.location = (0.0, 0.0, 10.0)             # looking down -Z, image x = world x
scene.collection.objects.link(cam_ob)
scene.camera = cam_ob

mat = bpy.data.materials.new("probe")
tree = mat.node_tree
for n in list(tree.nodes):
    tree.nodes.remove(n)
out = tree.nodes.new("ShaderNodeOutputMaterial")
node = tree.nodes.new("ShaderNodeScript")
node.mode = "INTERNAL"
text = bpy.data.texts.new("probe.osl")
text.write(open(osl_path).read())
node.script = text
messages = []
cycles.osl.update_script_node(node, lambda kind, msg: messages.append((kind, msg)))
if not node.outputs:
    sys.exit("OSL compile failed: %r" % (messages,))
tree.links.new(node.outputs[0], out.inputs["Surface"])
mesh.materials.append(mat)
bpy.ops.render.render(write_still=True)
buf = oiio.ImageBuf(exr_path)
np.save(npy_path, np.asarray(buf.get_pixels(oiio.FLOAT))[..., :3])
"""


def _have_bpy() -> bool:
    return importlib.util.find_spec("bpy") is not None


def render_osl(src: str, width: int, height: int, workdir: Path) -> np.ndarray:
    """Render ``src`` (an OSL shader with one closure output) on a plane filling the
    frame, one world unit per pixel; return the ``(height, width, 3)`` float32 image,
    row 0 at the top (world y = height/2 - 0.5), column 0 at world x = -width/2 + 0.5."""
    osl_path, script = workdir / "probe.osl", workdir / "render.py"
    osl_path.write_text(src)
    script.write_text(RENDER_SCRIPT)
    npy = workdir / "pixels.npy"
    proc = subprocess.run(
        [sys.executable, str(script), str(osl_path), str(workdir / "out.exr"),
         str(width), str(height), str(npy)],
        capture_output=True, text=True, timeout=300, cwd=workdir,
    )
    if proc.returncode != 0 or not npy.exists():
        pytest.fail(f"Cycles render failed ({proc.returncode}):\n{proc.stdout[-3000:]}\n"
                    f"{proc.stderr[-3000:]}")
    img = np.load(npy)
    assert img.shape == (height, width, 3), img.shape
    return img


def _reference_rows() -> tuple[np.ndarray, np.ndarray]:
    px = np.arange(WIDTH) - WIDTH / 2 + 0.5
    q = np.stack([px * 0.171875 + 0.3125, px * 0.09375 - 1.6875, px * 0.0546875 + 0.453125], -1)
    t = px * 0.1328125 + 0.203125
    x, y, z = q[:, 0], q[:, 1], q[:, 2]
    per = (3.0, 2.0, 4.0)

    def col(*chans: np.ndarray) -> np.ndarray:
        return np.stack(chans, -1)

    rows = [
        col(nz.snoise(x), nz.snoise(x, y), nz.snoise(x, y, z)),
        col(nz.snoise(x, y, z, t), nz.noise(x, y, z), nz.noise(x, y, z)),
        nz.snoise(x, vector=True),
        nz.snoise(x, y, vector=True),
        nz.snoise(x, y, z, vector=True),
        nz.snoise(x, y, z, t, vector=True),
        col(nz.cellnoise(x), nz.cellnoise(x, y), nz.cellnoise(x, y, z)),
        col(nz.cellnoise(x, y, z, t), nz.hashnoise(x), nz.hashnoise(x, y, z)),
        nz.cellnoise(x, y, z, vector=True),
        nz.cellnoise(x, y, z, t, vector=True),
        col(nz.psnoise((x, y, z), per), nz.pnoise((x, y, z), (3.0, 2.5, 4.0)),
            nz.psnoise((x, y), (3.0, 2.0))),
        nz.psnoise((x, y, z, t), (*per, 5.0), vector=True),
        col(nz.pcellnoise((x, y, z), per), nz.hashnoise(x, y, z, t), nz.hashnoise(x, y)),
        nz.hashnoise(x, y, z, vector=True),
        nz.noise(x, y, vector=True),
        q,
    ]
    hashed = np.zeros(HEIGHT, bool)
    hashed[[6, 7, 8, 9, 12, 13]] = True  # rows that are pure cell/hash noise
    return np.stack(rows), hashed


@pytest.mark.bpy
@pytest.mark.skipif(not _have_bpy(), reason="needs the bpy module (Cycles)")
def test_noise_agrees_with_cycles_osl(tmp_path: Path) -> None:
    img = render_osl(NOISE_OSL, WIDTH, HEIGHT, tmp_path).astype(np.float64)
    ref, hashed = _reference_rows()
    # the last row is the domain point itself: the pixel-centre arithmetic is exact
    np.testing.assert_array_equal(img[-1], ref[-1])
    # cell and hash noise: bit-exact (bits_to_01 is done in float32 here too)
    np.testing.assert_array_equal(img[hashed], ref[hashed])
    # Perlin: float32 OSL against float64 here
    err = np.abs(img[~hashed] - ref[~hashed]).max(axis=(1, 2))
    print("max |Cycles - reference| per Perlin row:", np.array2string(err, precision=2))
    assert err.max() < 1e-5, err
    # the comparison is not vacuous: every row varies along the image
    assert np.all(ref[:-1].std(axis=1).min(axis=-1) > 0.01)


@pytest.mark.parametrize("dim", [1, 2, 3, 4])
@pytest.mark.parametrize("vector", [False, True])
@pytest.mark.parametrize("periodic", [False, True])
def test_lattice_box_gives_the_same_bits_as_hashing_every_lane(
        dim: int, vector: bool, periodic: bool) -> None:
    # coherent points (few lattice cells: the box) and the per-lane hashes agree bit
    # for bit, negative cells, periods and cell boundaries included
    rng = np.random.default_rng(dim)
    coords = [rng.uniform(-2.5, 2.5, 500) for _ in range(dim)]
    coords[0][:3] = [-2.0, 0.0, 1.0]
    periods = [rng.uniform(0.5, 3.5, 500) for _ in range(dim)] if periodic else None
    box, _ = nz._perlin(coords, periods, vector, box=True)
    each, _ = nz._perlin(coords, periods, vector, box=False)
    assert np.array_equal(box, each)
    auto, _ = nz._perlin(coords, periods, vector)
    assert np.array_equal(auto, each)


@pytest.mark.parametrize("vector", [False, True])
def test_blocks_of_lanes_give_the_same_bits(vector: bool, monkeypatch) -> None:
    rng = np.random.default_rng(5)
    coords = [rng.uniform(-3.0, 3.0, 1000) for _ in range(3)]
    whole, _ = nz._perlin(coords, None, vector)
    monkeypatch.setattr(nz, "BLOCK", 96)  # 10 full blocks and a short one
    for box in (True, False):
        assert np.array_equal(nz._perlin(coords, None, vector, box=box)[0], whole)


def test_lattice_box_is_skipped_for_scattered_or_non_finite_points() -> None:
    far = np.array([-1e6, 0.5, 1e6])
    assert np.array_equal(nz._perlin([far, far, far], None, False)[0],
                          nz._perlin([far, far, far], None, False, box=False)[0])
    with np.errstate(invalid="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        odd = np.array([np.nan, np.inf, 0.25])
        got = nz._perlin([odd], None, False)[0]
        assert np.array_equal(got, nz._perlin([odd], None, False, box=False)[0],
                              equal_nan=True)
