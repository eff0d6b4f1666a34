"""Texture maps rendered by Cycles against the reference evaluator (exact mode, 1 spp, the
plane scene; the test textures of tests/textures).

Both sides filter each lookup over the pixel's footprint: Cycles' OSL by the derivatives
of s and t, the reference with OpenImageIO's TextureSystem over the same derivatives
(its derivative lanes, reference/derivs.py). Measured max |Cycles - reference| on this
machine: checker 2.4e-6 (128 px), gradient 3.0e-6 (64 px), the minified checker at a
grazing angle 1.6e-5 with blur 0.05 and 4.3e-5 without, environment 3.8e-3 at 64 px
(the 64 x 32 map has no MIP levels, so OpenImageIO ignores the derivatives on both
sides; the difference, in a band of pixels where R.z is near 0, is not traced) and 6e-7 at 128 px;
all within OSL's tolerance.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rsl_bridge.compare import compare
from rsl_bridge.scenes import get_scene, shade_scene

pytestmark = pytest.mark.bpy
SHADERS = Path(__file__).parent / "shaders"


def _st(size: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    pts = shade_scene(get_scene("plane"), size, size)
    hit = pts["hit"] if "hit" in pts else np.isfinite(pts["s"]) & (pts["N"] != 0).any(-1)
    return pts["s"], pts["t"], hit


def test_texture_orientation_and_channel_selection(tmp_path: Path) -> None:
    """The checker's G rises with s and B with t DOWN the image (RenderMan's t): in
    Cycles' picture G = s and B = t wherever the lookup is off the letter, so the image
    is neither flipped nor rotated; B comes from the float lookup of channel 2."""
    cmp = compare(SHADERS / "tex_checker.sl", "plane", "exact", 1, 128, out_dir=tmp_path)
    r = cmp.report
    assert r["hit_pixels"] > 5000 and r["passes"], r
    assert r["max_abs_error"] < 1e-4, r  # measured 2.4e-6
    s, t, _ = _st(128)
    hit = cmp.reference.max(axis=-1) > 0
    ss, tt = 0.25 + 0.5 * s[hit], 0.25 + 0.5 * t[hit]
    g, b = cmp.cycles[hit][:, 1], cmp.cycles[hit][:, 2]
    on_ramp = (np.abs(g - ss) < 0.01) & (np.abs(b - tt) < 0.01)
    assert on_ramp.mean() > 0.95, on_ramp.mean()
    # the checker in R: both values, in cells 8 texels wide
    assert np.isclose(cmp.cycles[hit][:, 0], 0.8, atol=0.01).mean() > 0.2
    assert np.isclose(cmp.cycles[hit][:, 0], 0.2, atol=0.01).mean() > 0.2


def test_implicit_st_and_the_alpha_channel(tmp_path: Path) -> None:
    cmp = compare(SHADERS / "tex_gradient.sl", "plane", "exact", 1, 64, out_dir=tmp_path)
    r = cmp.report
    assert r["passes"], r
    assert np.ptp(cmp.reference) > 0.5


def test_environment_direction_convention(tmp_path: Path) -> None:
    """The lat-long map holds 0.5 + 0.5 d for direction d in OpenImageIO's convention
    (y toward the top row): environment(R) in Cycles returns 0.5 + 0.5 R with R in
    RSL's current space (Blender's world), the same as the reference."""
    cmp = compare(SHADERS / "tex_environment.sl", "plane", "exact", 1, 64, out_dir=tmp_path)
    r = cmp.report
    assert r["passes"], r
    s, t, _ = _st(64)
    hit = cmp.reference.max(axis=-1) > 0
    theta, phi = 2 * np.pi * s[hit], np.pi * (t[hit] - 0.5)
    R = np.stack([np.cos(phi) * np.cos(theta), np.cos(phi) * np.sin(theta), np.sin(phi)], -1)
    err = np.abs(cmp.cycles[hit] - (0.5 + 0.5 * R))
    # the map's 64 x 32 texels (5.6 degrees) are bilinear: measured max 0.0038, 99% 0.0027
    assert np.percentile(err, 99) < 0.01 and err.max() < 0.02, (err.max(), np.percentile(err, 99))


def test_cube_face_environment_made_lat_long(tmp_path: Path) -> None:
    """RenderMan's cube-face map (six direction-coded faces written from RISpec's face
    axes, tests/textures/make_textures.py) made a lat-long .tx by ``rsl-bridge maketx
    --envcube``: environment(R) returns about 0.5 + 0.5 R for every R, so no face is
    misplaced, turned or mirrored; Cycles and the reference read the same file (measured
    7.7e-7 apart). Against 0.5 + 0.5 R: measured max 0.0042, 99% 0.0038 (16 x 16
    8-bit faces, resampled once into 64 x 32 texels)."""
    cmp = compare(SHADERS / "tex_envcube.sl", "plane", "exact", 1, 64, out_dir=tmp_path)
    r = cmp.report
    assert r["passes"] and r["max_abs_error"] < 1e-4, r
    s, t, _ = _st(64)
    hit = cmp.reference.max(axis=-1) > 0
    theta, phi = 2 * np.pi * s[hit], np.pi * (t[hit] - 0.5)
    R = np.stack([np.cos(phi) * np.cos(theta), np.cos(phi) * np.sin(theta), np.sin(phi)], -1)
    err = np.abs(cmp.cycles[hit] - (0.5 + 0.5 * R))
    assert np.percentile(err, 99) < 0.01 and err.max() < 0.02, (err.max(), np.percentile(err, 99))


def test_a_name_that_is_not_constant_renders_magenta_with_a_warning(tmp_path: Path) -> None:
    from rsl_bridge.api import translate_text
    from rsl_bridge.blender.client import render_subprocess

    tr = translate_text('surface t(string map = "no such file.tx") '
                        '{ Ci = color texture(map); Oi = 1; }', "t.sl")
    got = render_subprocess(tr.osl, "plane", tr.rig, resolution=32, samples=1,
                            out_dir=tmp_path, passes=False)
    img = np.asarray(got["combined"])[..., :3]
    assert np.allclose(img[16, 16], [1, 0, 1])
    assert 'texture "no such file.tx" not found' in got["log"]


def _bad_texture(tmp: Path, case: str) -> tuple[str, str]:
    """(the map parameter's default, the texture call) of a bad-texture case."""
    checker = SHADERS.parent / "textures" / "checker.tx"
    if case == "empty .tx":
        (tmp / "empty.tx").write_bytes(b"")
        return str(tmp / "empty.tx"), "texture(map, s, t)"
    if case == "a folder":
        (tmp / "folder.tx").mkdir()
        return str(tmp / "folder.tx"), "texture(map, s, t)"
    if case == "not an image":
        (tmp / "notes.tx").write_text("not an image\n")
        return str(tmp / "notes.tx"), "texture(map, s, t)"
    if case == "channel past (name not constant)":
        return str(checker), "texture(map[5], s, t)"
    return "", f'texture("{checker}"[3 + 2 * k], s, t)'  # a channel that is not constant


@pytest.mark.parametrize("case", ["empty .tx", "a folder", "not an image",
                                  "channel past (name not constant)",
                                  "channel past (channel not constant)"])
def test_a_bad_texture_known_only_at_render_time_is_magenta_with_a_warning(
        case: str, tmp_path: Path) -> None:
    """Bad texture files whose name (or channel) is not a constant, so translation
    cannot check them (constant ones are E4007): Cycles warns while rendering and shows
    the fill colour magenta, never black; the reference does the same (W5006, W5008)."""
    from rsl_bridge.api import translate_file
    from rsl_bridge.blender.client import render_subprocess

    default, call = _bad_texture(tmp_path, case)
    src = tmp_path / "bad.sl"
    src.write_text(f'surface bad(string map = "{default}"; float k = 0)\n'
                   f'{{\n    Ci = color {call};\n    Oi = 1;\n}}\n')
    tr = translate_file(src)
    assert tr.ok, [str(d) for d in tr.diagnostics]
    got = render_subprocess(tr.osl, "plane", tr.rig, resolution=24, samples=1,
                            out_dir=tmp_path / "render", passes=False)
    img = np.asarray(got["combined"])[..., :3]
    hit = img.max(axis=-1) > 0
    assert hit.sum() > 100 and np.allclose(img[hit], [1, 0, 1], atol=1e-6), img[hit][:3]
    word = "not one of them" if "channel" in case else "not found or not readable"
    assert word in got["log"], got["log"][-2000:]
    cmp = compare(src, "plane", "exact", 1, 24, out_dir=tmp_path / "compare")
    assert cmp.report["passes"] and cmp.report["max_abs_error"] < 1e-6, cmp.report
    code = "W5008" if "channel" in case else "W5006"
    assert any(w.startswith(code) for w in cmp.report["warnings"]), cmp.report["warnings"]


def _mapspot(shadowname: str):
    from rsl_bridge.rig import Light, Rig

    light = Light("key", str(SHADERS / "lights" / "mapspot.sl"),
                  {"intensity": 12.0, "from": (1.2, -0.6, 3.0), "to": (0.0, 0.0, 0.0),
                   "coneangle": 0.6, "shadowname": shadowname})
    return Rig([light])


def test_shadowspot_with_an_occluder(tmp_path: Path) -> None:
    """A PRMan-style shadowspot (``Cl *= 1 - shadow(shadowname, Ps)``) over the plane with
    a square above it: Cycles traces the shadow ray from the light function, the
    reference traces it against the scene mesh; they agree (measured 1.1e-6), the square's
    shadow is there, and with no shadowname the plane is lit straight through."""
    pictures = {}
    for name in ("key.shd", ""):
        cmp = compare(SHADERS / "matte.sl", "occluder", "exact", 1, 96, lights=_mapspot(name),
                      out_dir=tmp_path / (name or "none"))
        assert cmp.report["passes"] and cmp.report["max_abs_error"] < 1e-4, cmp.report
        pictures[name] = (cmp.cycles, cmp.reference)
    (cyc, ref), (lit, _) = pictures["key.shd"], pictures[""]
    shadow = np.abs(lit - cyc).max(axis=-1) > 0.05
    assert shadow.sum() > 100, "the square casts no shadow"
    assert (cyc <= lit + 1e-6).all()
    assert np.allclose(ref[shadow], 0, atol=1e-6)  # the reference has it in the same place


def test_shadow_outside_a_light_is_rejected_on_both_sides() -> None:
    from rsl_bridge.api import translate_text
    from rsl_bridge.diagnostics import Reporter
    from rsl_bridge.reference.images import evaluate_image, scene_info
    from rsl_bridge.reference.machine import EvalError

    src = 'surface t() { Ci = float shadow("key.shd", P); }'
    tr = translate_text(src, "t.sl")
    assert not tr.ok and any(d.code == "E4001" and "shadow()" in str(d)
                             for d in tr.diagnostics)
    sc = get_scene("plane")
    with pytest.raises(EvalError) as exc:
        evaluate_image(tr.shader, [], shade_scene(sc, 8, 8), scene=scene_info(sc, 8, 8),
                       reporter=Reporter())
    assert exc.value.diagnostics[0].code == "E5002"


def test_blur_smooths_and_agrees_with_the_filtered_reference(tmp_path: Path) -> None:
    """blur 0.05 widens the lookup on both sides, added by OpenImageIO to the footprint
    the derivatives of s and t give (the reference carries them as Cycles does). On this
    plane the footprint lies at 45 degrees to the s, t axes (|ds/dx| = |ds/dy|), where
    OpenImageIO adds the blur to whichever derivative is larger: a tie decided by
    rounding, so at 27 of 5184 pixels Cycles' float32 derivatives and the float64
    reference's pick differently (those pixels match the reference's float32 variants,
    the judge's edge pixels); judged, measured max 0.0019, RMSE 8.8e-6 (point lookups
    in the reference: max 0.032)."""
    cmp = compare(SHADERS / "tex_blur.sl", "plane", "exact", 1, 128, out_dir=tmp_path)
    r = cmp.report
    assert r["passes"] and r["max_abs_error"] < 0.004 and r["rmse"] < 1e-4, r
    assert r["edge_pixels"] < 0.01 * r["hit_pixels"] and not r["edge_pixels_unmatched"], r
    hit = cmp.reference.max(axis=-1) > 0
    sharp = compare(SHADERS / "tex_checker.sl", "plane", "exact", 1, 128,
                    out_dir=tmp_path / "sharp")
    # the checker's R (0.2 / 0.8) is smoothed: fewer texels at the extremes
    at_ends = lambda img: (np.abs(img[hit][:, 0] - 0.5) > 0.29).mean()  # noqa: E731
    assert at_ends(cmp.cycles) < 0.5 * at_ends(sharp.cycles)


#: measured max |Cycles - reference| (128 px, the displace scene's oblique plane)
GRAZING_BOUND = 1e-4


@pytest.mark.parametrize(("shader", "params", "measured"), [
    ("tex_blur_grazing.sl", {"amount": 0.05}, 1.6e-5),
    ("tex_blur_grazing.sl", {"amount": 0.0}, 3.9e-5),
    ("tex_grazing.sl", {"width": 1.0}, 4.3e-5),
    ("tex_grazing.sl", {"width": 0.0}, 1.9e-4)])
def test_grazing_angle_blur_and_width_agree_with_the_reference(
        shader: str, params: dict, measured: float, tmp_path: Path) -> None:
    """A MIP-mapped checker minified at a grazing angle, with blur 0.05 or none, width 1
    or 0: the reference filters with OpenImageIO's TextureSystem over the derivatives of
    s and t (Cycles' ray differentials, reference/derivs.py), as Cycles' OSL does, so the
    two agree to ``GRAZING_BOUND`` (measured per case; with point lookups in the
    reference the blur case parted by 0.22). Width 0 is a point lookup on both sides."""
    from rsl_bridge.api import Options

    cmp = compare(SHADERS / shader, "displace", "exact", 1, 128, out_dir=tmp_path,
                  options=Options(params=params))
    r = cmp.report
    bound = 0.002 if params.get("width") == 0.0 else GRAZING_BOUND  # aliased point lookups
    assert r["passes"] and r["max_abs_error"] < bound and not r["edge_pixels"], (r, measured)
    hit = cmp.reference.max(axis=-1) > 0
    assert hit.sum() > 2000 and np.ptp(cmp.reference[hit][:, 0]) > 0.2


@pytest.mark.parametrize(("samples", "maxdist"), [(16, 0.0), (64, 0.0), (64, 0.3)])
def test_occlusion_under_the_square(samples: float, maxdist: float, tmp_path: Path) -> None:
    """PRMan's occlusion() in exact mode: k x k stratified hemisphere rays (fixed grid
    centres, the same on both sides) traced by Cycles and by the reference against the
    scene mesh: the same rays hit (measured difference 0), the plane under the square is
    dark, and a maxdist shorter than the square's height (0.6) sees nothing."""
    from rsl_bridge.api import Options

    opts = Options(params={"samples": float(samples), "maxdist": maxdist})
    cmp = compare(SHADERS / "occlusion.sl", "occluder", "exact", 1, 96, out_dir=tmp_path,
                  options=opts)
    assert cmp.report["passes"] and cmp.report["max_abs_error"] < 1e-4, cmp.report
    hit = cmp.reference.max(axis=-1) > 0
    darkest = cmp.cycles[hit].min()
    if maxdist:
        assert darkest > 1 - 1e-6  # nothing within 0.3 of the plane or the square
    else:
        assert darkest < 0.8, darkest  # under the square a good part of the sky is covered
        assert (cmp.cycles[hit].max(axis=-1) > 1 - 1e-6).mean() > 0.1  # the square: open


@pytest.mark.parametrize("texels", [0.5, 3.0, 8.0])
def test_four_point_form_filters_the_same_on_both_sides(texels: float, tmp_path: Path) -> None:
    """The 4-point form gives both sides the same centre and derivatives, so the filtered
    (MIP-mapped, minified up to 8 texels) lookups agree: measured 8.5e-6 at most."""
    from rsl_bridge.api import Options

    cmp = compare(SHADERS / "tex_fourpoint.sl", "plane", "exact", 1, 64, out_dir=tmp_path,
                  options=Options(params={"texels": texels}))
    assert cmp.report["passes"] and cmp.report["max_abs_error"] < 1e-4, cmp.report
    hit = cmp.reference.max(axis=-1) > 0
    assert np.ptp(cmp.reference[hit][:, 0]) > 0.3  # the checker is there, not a blank


def test_grazing_angle_is_filtered_not_aliased(tmp_path: Path) -> None:
    """The periodic checker 8 x 8 times over the oblique plane: Cycles filters each
    lookup by the derivatives of s and t (RenderMan's behaviour), so in the far rows the
    cells average toward grey; "width" 0 (a point lookup) keeps the full contrast there,
    aliased. Measured std of R in the 6 farthest rows: 0.156 filtered, 0.286 point."""
    from rsl_bridge.api import Options, translate_file
    from rsl_bridge.blender.client import render_subprocess

    far = {}
    for width in (1.0, 0.0):
        tr = translate_file(SHADERS / "tex_grazing.sl", Options(params={"width": width}))
        got = render_subprocess(tr.osl, "displace", tr.rig, resolution=128, samples=1,
                                out_dir=tmp_path / str(width), passes=False)
        img = np.asarray(got["combined"])[..., :3]
        hit = img.max(axis=-1) > 0
        top = np.nonzero(hit.any(axis=1))[0].min()
        far[width] = img[top:top + 6][hit[top:top + 6]][:, 0]
    assert far[1.0].size > 100
    assert far[1.0].std() < 0.7 * far[0.0].std(), (far[1.0].std(), far[0.0].std())
    assert abs(far[1.0].mean() - far[0.0].mean()) < 0.03  # filtering keeps the average


def test_textureinfo_type_resolution_and_channels(tmp_path: Path) -> None:
    src = tmp_path / "info.sl"
    tx = SHADERS.parent / "textures" / "checker.tx"
    src.write_text('surface info() {\n    string k = "";\n    float r[2] = {0, 0}, n = 0;\n'
                   f'    float ok = textureinfo("{tx}", "type", k);\n'
                   f'    ok += textureinfo("{tx}", "resolution", r);\n'
                   f'    ok += textureinfo("{tx}", "channels", n);\n'
                   '    Ci = color(ok / 3, (k == "texture") * 0.5 + r[0] / 256, n / 8);\n'
                   '    Oi = 1;\n}\n')
    cmp = compare(src, "plane", "exact", 1, 24, out_dir=tmp_path)
    assert cmp.report["passes"], cmp.report
    hit = cmp.reference.max(axis=-1) > 0
    assert np.allclose(cmp.cycles[hit], [1.0, 0.5 + 64 / 256, 3 / 8], atol=1e-6)
