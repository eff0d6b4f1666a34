"""Texture files at translation time (rsl_bridge/texfiles.py) and the OSL the texture-map
built-ins become (rsl_bridge/osl/texcalls.py): how a constant name is found (the .sl's
folder, ``-T``, ``RSL_TEXTURE_PATH``, absolute), every bad file as E4007 with the path
tried and the search path (never a crash, never an output file), the header reader on
the committed test textures, and the option/channel/coordinate mapping in the OSL text.
Renders are in tests/test_textures_render.py."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from rsl_bridge.api import Options, translate_file, translate_text
from rsl_bridge.cli import rsl2osl_main
from rsl_bridge.texfiles import TextureFileError, image_header

TEX = Path(__file__).parent / "textures"


def _shader(tmp: Path, call: str, name: str = "t.sl") -> Path:
    path = tmp / name
    path.write_text(f"surface t()\n{{\n    Ci = {call};\n    Oi = 1;\n}}\n")
    return path


def _copy(tmp: Path, *names: str) -> None:
    for n in names:
        shutil.copy(TEX / n, tmp / n)


@pytest.mark.parametrize(("name", "fmt", "channels"), [
    ("checker.png", "png", 3), ("checker.tx", "tiff", 3), ("gradient.exr", "exr", 4),
    ("envlatl.exr", "exr", 3)])
def test_headers_of_the_test_textures(name: str, fmt: str, channels: int) -> None:
    h = image_header(TEX / name)
    assert (h.format, h.channels) == (fmt, channels)


def test_a_name_next_to_the_shader_becomes_its_absolute_path(tmp_path: Path) -> None:
    _copy(tmp_path, "checker.tx")
    tr = translate_file(_shader(tmp_path, 'color texture("checker.tx")'))
    assert tr.ok, [str(d) for d in tr.diagnostics]
    assert f'texture("{(tmp_path / "checker.tx").resolve()}", g.s, g.t)' in tr.osl


def test_search_path_option_environment_and_absolute(tmp_path: Path, monkeypatch) -> None:
    maps = tmp_path / "maps"
    maps.mkdir()
    _copy(maps, "gradient.exr")
    src = _shader(tmp_path, 'color texture("gradient.exr", s, t)')
    assert not translate_file(src).ok  # not next to the shader
    tr = translate_file(src, Options(texture_dirs=[maps]))
    assert tr.ok and str((maps / "gradient.exr").resolve()) in tr.osl
    monkeypatch.setenv("RSL_TEXTURE_PATH", str(maps))
    assert translate_file(src).ok
    monkeypatch.delenv("RSL_TEXTURE_PATH")
    absolute = _shader(tmp_path, f'color texture("{maps / "gradient.exr"}", s, t)', "a.sl")
    assert translate_file(absolute).ok


def _e4007(tmp_path: Path, capsys, call: str, *extra: str) -> str:
    src = _shader(tmp_path, call)
    out = tmp_path / "out.osl"
    code = rsl2osl_main([str(src), "-o", str(out), *extra])
    err = capsys.readouterr().err
    assert code == 1, err
    assert not out.exists(), "no partial output"
    assert "error[E4007]" in err and "Traceback" not in err
    assert "t.sl:3:" in err and "^" in err  # file:line:col and a caret at the name
    assert "tried:" in err and "texture search path:" in err
    return err


def test_missing_file_names_the_paths_tried(tmp_path: Path, capsys) -> None:
    err = _e4007(tmp_path, capsys, 'color texture("nope.tx")', "-T", str(tmp_path / "maps"))
    assert "no such file" in err
    assert str(tmp_path / "nope.tx") in err and str(tmp_path / "maps" / "nope.tx") in err


def test_a_folder_is_not_a_texture(tmp_path: Path, capsys) -> None:
    (tmp_path / "dir.tx").mkdir()
    assert "it is a folder" in _e4007(tmp_path, capsys, 'color texture("dir.tx")')


def test_an_empty_tx(tmp_path: Path, capsys) -> None:
    (tmp_path / "empty.tx").write_bytes(b"")
    assert "empty (0 bytes)" in _e4007(tmp_path, capsys, 'float texture("empty.tx", s, t)')


def test_a_file_that_is_not_an_image(tmp_path: Path, capsys) -> None:
    (tmp_path / "notes.tx").write_text("this is text, not a TIFF\n")
    assert "not an image file" in _e4007(tmp_path, capsys, 'color environment("notes.tx", I)')


def test_a_channel_past_the_images_channels(tmp_path: Path, capsys) -> None:
    _copy(tmp_path, "gradient.exr")
    assert translate_file(_shader(tmp_path, 'float texture("gradient.exr"[3], s, t)')).ok
    err = _e4007(tmp_path, capsys, 'float texture("gradient.exr"[4], s, t)')
    assert "channel 4 is past its 4 channel(s)" in err


def test_truncated_headers_are_errors_not_crashes(tmp_path: Path) -> None:
    (tmp_path / "a.png").write_bytes(b"\x89PNG\r\n\x1a\n\0\0")
    (tmp_path / "b.tif").write_bytes(b"II*\0\xff\xff\0\0")
    for name in ("a.png", "b.tif"):
        with pytest.raises(TextureFileError, match="truncated"):
            image_header(tmp_path / name)


def test_options_channel_and_four_point_form(tmp_path: Path) -> None:
    _copy(tmp_path, "checker.tx")
    call = ('color texture("checker.tx"[1], s, t, "blur", 0.01, "swidth", 2, "twidth", 3, '
            '"filter", "gaussian", "samples", 16, "fill", 0.5)')
    tr = translate_file(_shader(tmp_path, call))
    assert tr.ok
    line = next(ln for ln in tr.osl.splitlines() if "texture(" in ln)
    for part in ('"blur", (float)(0.01)', '"swidth", (float)(2.0)', '"twidth", (float)(3.0)',
                 '"fill", (float)(0.5)', '"firstchannel", (int)(1.0)'):
        assert part in line, line
    assert "gaussian" not in line and "samples" not in line  # approximated by OIIO's filter
    four = translate_file(_shader(tmp_path, 'float texture("checker.tx", 0, 0, 1, 0, 0, 1, 1, 1)',
                                  "f.sl"))
    assert four.ok
    # centre (0.5, 0.5), ds/dx = 1, dt/dx = 0, ds/dy = 0, dt/dy = 1
    assert "(0.0 + 1.0 + 0.0 + 1.0) / 4, (0.0 + 0.0 + 1.0 + 1.0) / 4" in four.osl


def test_unknown_option_is_an_error(tmp_path: Path) -> None:
    _copy(tmp_path, "checker.tx")
    tr = translate_file(_shader(tmp_path, 'color texture("checker.tx", "sharpness", 2)'))
    assert not tr.ok and any("sharpness" in str(d) for d in tr.diagnostics)


def test_a_name_that_is_not_constant_is_checked_at_render_time() -> None:
    tr = translate_text('surface t(string map = "x.tx") { Ci = color texture(map); }', "t.sl")
    assert tr.ok
    assert "rsl_texture_check(map)" in tr.osl and '"missingcolor", color(1, 0, 1)' in tr.osl


def _reference(tr, size: int = 8):
    from rsl_bridge.diagnostics import Reporter
    from rsl_bridge.reference.images import evaluate_image, scene_info
    from rsl_bridge.scenes import get_scene, shade_scene

    sc = get_scene("plane")
    rep = Reporter()
    images = evaluate_image(tr.shader, [], shade_scene(sc, size, size),
                            scene=scene_info(sc, size, size), reporter=rep)
    return images, rep


def test_reference_fills_a_missing_texture_with_magenta_and_warns() -> None:
    tr = translate_text('surface t(string map = "no such file.tx") '
                        '{ Ci = color texture(map); Oi = 1; }', "t.sl")
    images, rep = _reference(tr)
    hit = images["hit"]
    assert hit.sum() > 4
    assert (images["Ci"][hit] == [1.0, 0.0, 1.0]).all()
    assert [d.code for d in rep.items] == ["W5006"]  # once, not once per point


def test_reference_point_lookups_of_the_gradient() -> None:
    """R = s and G = t at each texel centre: a point lookup at (s, t) returns them."""
    name = TEX / "gradient.exr"
    tr = translate_text(f'surface t() {{ float ss = 0.2 + 0.6 * s, tt = 0.2 + 0.6 * t;\n'
                        f'Ci = color texture("{name}", ss, tt) + '
                        f'color(0, 0, float texture("{name}"[3], ss, tt)); Oi = 1; }}', "t.sl")
    images, _ = _reference(tr, 16)
    hit = images["hit"]
    got = images["Ci"][hit]
    import numpy as np

    from rsl_bridge.scenes import get_scene, shade_scene

    pts = shade_scene(get_scene("plane"), 16, 16)
    s, t = 0.2 + 0.6 * pts["s"][hit], 0.2 + 0.6 * pts["t"][hit]
    assert np.allclose(got[:, 0], s, atol=1e-6) and np.allclose(got[:, 1], t, atol=1e-6)
    assert np.allclose(got[:, 2], 0.25 + 0.5 * s * t + 0.75, atol=2e-3)  # bilinear of s t


FORMS = [
    'Ci = color texture("{tx}");',
    'Ci = float texture("{tx}"[2], s, t, "swidth", 2, "twidth", 0.5, "sblur", 0.01, '
    '"tblur", 0.02, "width", 1);',
    'Ci = color texture("{tx}", s, t, s + 0.01, t, s, t + 0.01, s + 0.01, t + 0.01, "blur", 0.1);',
    'Ci = color environment("{env}", normalize(I), "fill", 1);',
    'Ci = float environment("{env}"[1], I, I + dPdu, I + dPdv, I + dPdu + dPdv);',
    'Ci = 1 - occlusion(P, normalize(N), 4, "maxdist", 2);',
    'string m = "{tx}"; Ci = color texture(m, s, t) + float environment(m, I);',
]


@pytest.mark.bpy
@pytest.mark.parametrize("mode", ["exact", "physical"])
def test_every_form_compiles_with_cycles(mode: str) -> None:
    from rsl_bridge.api import compile_osl

    body = "\n".join("    " + f.format(tx=TEX / "checker.tx", env=TEX / "envlatl.exr")
                     for f in FORMS)
    tr = translate_text(f"surface forms()\n{{\n{body}\n    Ci *= diffuse(N);\n}}\n", "f.sl",
                        Options(mode=mode))
    assert tr.ok, [str(d) for d in tr.diagnostics]
    res = compile_osl(tr)
    assert res.ok, res.messages


def test_a_parameter_default_is_found_like_a_constant(tmp_path: Path) -> None:
    """The production form `string texname = "map.tx"`: the default becomes the absolute
    path of the file next to the shader; a default not found stays, for the render."""
    _copy(tmp_path, "checker.tx")
    src = tmp_path / "p.sl"
    src.write_text('surface p(string texname = "checker.tx"; string other = "gone.tx")\n'
                   '{ Ci = color texture(texname) + color texture(other); }\n')
    tr = translate_file(src)
    assert tr.ok, [str(d) for d in tr.diagnostics]
    assert f'string texname = "{(tmp_path / "checker.tx").resolve()}"' in tr.osl
    assert 'string other = "gone.tx"' in tr.osl


def test_maketx_command(tmp_path: Path, capsys) -> None:
    from rsl_bridge.commands import rsl_bridge_main

    out = tmp_path / "c.tx"
    assert rsl_bridge_main(["maketx", str(TEX / "checker.png"), "-o", str(out)]) == 0
    assert image_header(out).channels == 3  # a tiled TIFF with its MIP levels
    (tmp_path / "bad.png").write_text("not a png")
    assert rsl_bridge_main(["maketx", str(tmp_path / "bad.png")]) == 1
    assert "error[E0001]" in capsys.readouterr().err
    assert rsl_bridge_main(["maketx", str(tmp_path / "none.png")]) == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.png", "c.tx"]  # no partials


def test_a_light_files_texture_is_found_next_to_it(tmp_path: Path, capsys) -> None:
    """A gobo-style light file of the rig names its slide relative to its own folder; a
    missing one is E4007 pointing into the light's file."""
    lights = tmp_path / "lights"
    lights.mkdir()
    (lights / "gobo.sl").write_text(
        'light gobo(float intensity = 1; point from = point "shader" (0, 0, 3))\n{\n'
        '    illuminate(from) {\n'
        '        Cl = intensity * color texture("slide.tx", 0.5, 0.5) / (L . L);\n'
        '    }\n}\n')
    (tmp_path / "rig.toml").write_text('[[light]]\nname = "g"\nshader = "lights/gobo.sl"\n')
    shader = TEX.parent / "shaders" / "matte.sl"
    out = tmp_path / "o.osl"
    assert rsl2osl_main([str(shader), "--lights", str(tmp_path / "rig.toml"), "-o",
                         str(out)]) == 1
    err = capsys.readouterr().err
    assert "gobo.sl:4:40: error[E4007]" in err and not out.exists()
    _copy(lights, "checker.tx")
    shutil.move(lights / "checker.tx", lights / "slide.tx")
    assert rsl2osl_main([str(shader), "--lights", str(tmp_path / "rig.toml"), "-o",
                         str(out)]) == 0
    assert str((lights / "slide.tx").resolve()) in out.read_text()


def test_formats_without_a_read_header_are_accepted_by_suffix(tmp_path: Path) -> None:
    (tmp_path / "a.tga").write_bytes(b"\0\0\2" + b"\0" * 15)
    assert image_header(tmp_path / "a.tga").channels is None
    (tmp_path / "b.tx").write_bytes(b"\0\0\2" + b"\0" * 15)  # a .tx must be a TIFF
    with pytest.raises(TextureFileError, match="not an image file"):
        image_header(tmp_path / "b.tx")


def test_translation_lists_its_texture_files_and_relinks_by_name(tmp_path: Path) -> None:
    """Translation.textures: each file the shader names, once, with the file found (a
    constant name) or None (a parameter default that is missing: no error, its socket
    may name a file); ``Options.texture_map`` replaces a name as written (Relink)."""
    checker = TEX / "checker.tx"
    src = (f'surface t(string map = "nowhere.tx") {{ Ci = color texture("{checker}") '
           f'+ color texture("{checker}", s, t) + color texture(map, s, t); Oi = 1; }}')
    tr = translate_text(src, str(tmp_path / "t.sl"))
    assert tr.ok, tr.diagnostics
    assert [(u.name, u.path, u.param) for u in tr.textures] == [
        (str(checker), str(checker.resolve()), None), ("nowhere.tx", None, "map")]
    moved = {"nowhere.tx": str(TEX / "gradient.exr")}
    tr = translate_text(src, str(tmp_path / "t.sl"), Options(texture_map=moved))
    assert tr.textures[1].path == str((TEX / "gradient.exr").resolve())
    assert str((TEX / "gradient.exr").resolve()) in tr.osl


def test_cube_face_axes_follow_rispec() -> None:
    """RISpec's MakeCubeFaceEnvironment faces as cubemap.py maps them: px's top-left
    corner looks toward (+x, +y, +z), ny's toward (-x, -y, -z)... and a direction is read
    from the face of its largest component, at the texel that looks along it."""
    from rsl_bridge import cubemap

    corners = {f: cubemap.face_directions(2, f)[0, 0] * 2 for f in cubemap.FACES}
    assert {f: tuple(np.sign(v).astype(int)) for f, v in corners.items()} == {
        "px": (1, 1, 1), "nx": (-1, 1, -1), "py": (-1, 1, -1), "ny": (-1, -1, 1),
        "pz": (-1, 1, 1), "nz": (1, 1, -1)}
    faces = {f: np.full((4, 4, 1), float(k)) for k, f in enumerate(cubemap.FACES)}
    got = cubemap.lookup(faces, np.array([[2, 1, 0], [-2, 0, 1], [0, 3, 1], [0, -3, 1],
                                          [1, 0, 2], [1, 0, -2]], float))
    assert got[:, 0].tolist() == [0, 1, 2, 3, 4, 5]


def test_maketx_envcube_builds_a_lat_long_map(tmp_path: Path, capsys) -> None:
    from rsl_bridge.commands import rsl_bridge_main

    oiio = pytest.importorskip("OpenImageIO")
    faces = [str(TEX / f"cube_{f}.png") for f in ("px", "nx", "py", "ny", "pz", "nz")]
    out = tmp_path / "env.tx"
    assert rsl_bridge_main(["maketx", "--envcube", *faces, "-o", str(out)]) == 0
    spec = oiio.ImageInput.open(str(out)).spec()
    assert (spec.width, spec.height) == (64, 32)
    assert spec.get_string_attribute("textureformat") == "LatLong Environment"
    ts = oiio.TextureSystem(False)
    for d in ((1, 0, 0), (0, -0.8, 0.6), (0.6, 0, -0.8)):  # off the poles (a texel ring)
        got = ts.environment(str(out), oiio.TextureOpt(), d, (0, 0, 0), (0, 0, 0), 3)
        assert np.allclose(got, 0.5 + 0.5 * np.asarray(d), atol=0.02), (d, got)
    capsys.readouterr()
    # faces that do not fit together, a missing face, no -o: diagnostics, no partial file
    small = tmp_path / "small.png"
    buf = oiio.ImageBuf(oiio.ImageSpec(8, 8, 3, oiio.UINT8))
    buf.write(str(small))
    bad = tmp_path / "bad.tx"
    assert rsl_bridge_main(["maketx", "--envcube", str(small), *faces[1:], "-o",
                            str(bad)]) == 1
    assert "must have one size" in capsys.readouterr().err
    assert rsl_bridge_main(["maketx", "--envcube", *faces[:5], str(tmp_path / "no.png"),
                            "-o", str(bad)]) == 2
    assert "error[E0001]" in capsys.readouterr().err
    assert rsl_bridge_main(["maketx", "--envcube", *faces]) == 2
    assert "--envcube needs -o" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["env.tx", "small.png"]


def test_a_cube_face_map_in_environment_is_e4013(tmp_path: Path, capsys) -> None:
    """OpenImageIO's TIFF cube-face layout (textureformat "CubeFace Environment"), which
    Cycles would read as lat-long: E4013 at the name, pointing to maketx --envcube; the
    same file through texture() is an ordinary image."""
    oiio = pytest.importorskip("OpenImageIO")
    spec = oiio.ImageSpec(48, 32, 3, oiio.UINT8)
    spec.attribute("textureformat", "CubeFace Environment")
    out = oiio.ImageOutput.create(str(tmp_path / "cube.tif"))
    assert out.open(str(tmp_path / "cube.tif"), spec)
    out.write_image(np.zeros((32, 48, 3), np.uint8))
    out.close()
    src = _shader(tmp_path, 'color environment("cube.tif", vector(0, 0, 1))')
    assert rsl2osl_main([str(src), "-o", str(tmp_path / "out.osl")]) == 1
    err = capsys.readouterr().err
    assert "t.sl:3:" in err and "error[E4013]" in err and "^" in err
    assert "maketx --envcube" in err and not (tmp_path / "out.osl").exists()
    assert translate_file(_shader(tmp_path, 'color texture("cube.tif")', "u.sl")).ok


def test_maketx_envcube_fov(tmp_path: Path, capsys) -> None:
    """Faces rendered 100 degrees wide (they overlap) are read with --fov 100."""
    from rsl_bridge import cubemap
    from rsl_bridge.commands import rsl_bridge_main

    oiio = pytest.importorskip("OpenImageIO")
    names = []
    for face in cubemap.FACES:
        d = cubemap.face_directions(16, face, fov=100.0)
        d /= np.linalg.norm(d, axis=-1, keepdims=True)
        buf = oiio.ImageBuf(oiio.ImageSpec(16, 16, 3, oiio.FLOAT))
        buf.set_pixels(oiio.ROI(), (0.5 + 0.5 * d).astype(np.float32))
        names.append(str(tmp_path / f"{face}.exr"))
        assert buf.write(names[-1])
    out = tmp_path / "wide.tx"
    assert rsl_bridge_main(["maketx", "--envcube", *names, "--fov", "100", "-o", str(out)]) == 0
    ts = oiio.TextureSystem(False)
    d = np.array([0.3, 0.2, 0.93]) / np.linalg.norm([0.3, 0.2, 0.93])  # read as 90: 0.024 off
    got = ts.environment(str(out), oiio.TextureOpt(), tuple(d), (0, 0, 0), (0, 0, 0), 3)
    assert np.allclose(got, 0.5 + 0.5 * d, atol=0.01), got
    capsys.readouterr()
    assert rsl_bridge_main(["maketx", "--envcube", *names, "--fov", "180", "-o",
                            str(tmp_path / "x.tx")]) == 2
    assert "field of view" in capsys.readouterr().err
