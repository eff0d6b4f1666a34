"""The light rig: RSL defaults, TOML round trip, error messages, Blender unit conversions."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from rsl_bridge.rig import (
    STANDARD_LIGHTS,
    Light,
    Rig,
    RigError,
    blender_light_settings,
    default_rig,
    from_blender_area,
    from_blender_point,
    from_blender_spot,
    from_blender_sun,
    from_blender_world,
)
from rsl_bridge.scenes import lights_rig


def defaults(shader: str) -> dict:
    return {k: spec.default for k, spec in STANDARD_LIGHTS[shader].items()}


def test_rispec_defaults() -> None:
    assert defaults("pointlight") == {
        "intensity": 1.0,
        "lightcolor": (1.0, 1.0, 1.0),
        "from": (0.0, 0.0, 0.0),
    }
    assert defaults("distantlight")["from"] == (0.0, 0.0, 0.0)
    assert defaults("distantlight")["to"] == (0.0, 0.0, 1.0)
    spot = defaults("spotlight")
    assert spot["coneangle"] == pytest.approx(math.radians(30))
    assert spot["conedeltaangle"] == pytest.approx(math.radians(5))
    assert spot["beamdistribution"] == 2.0
    assert defaults("ambientlight") == {"intensity": 1.0, "lightcolor": (1.0, 1.0, 1.0)}
    shadow = defaults("shadowspot")
    assert shadow["shadowname"] == "" and shadow["samples"] == 16.0 and shadow["width"] == 1.0
    assert {k: shadow[k] for k in spot} == spot


def test_resolved_params_fill_defaults() -> None:
    light = Light("k", "spotlight", {"intensity": 3.0})
    full = light.resolved_params()
    assert full["intensity"] == 3.0 and full["beamdistribution"] == 2.0
    assert list(full) == list(STANDARD_LIGHTS["spotlight"])
    assert Light("f", "my.sl", {"a": 1.0}).resolved_params() == {"a": 1.0}


def test_default_rig() -> None:
    rig = default_rig()
    assert [(li.name, li.shader) for li in rig.lights] == [
        ("key", "pointlight"),
        ("fill", "ambientlight"),
    ]
    assert rig.by_name("fill").params["intensity"] == 0.05


def full_rig() -> Rig:
    return Rig(
        [
            Light("fill", "ambientlight", {"intensity": 0.05}),
            Light(
                'spot "one"',
                "shadowspot",
                {"to": (0.0, 0.0, 0.0), "shadowname": "raytrace", "coneangle": 0.1},
                category="key,rim",
                shadows=True,
            ),
            Light("file", "lights/my light.sl", {"k": 2.5, "c": (1.0, 0.5, 0.25), "s": "x\ny"}),
            Light("odd", "distantlight", {"intensity": 1e30, "to": (1e-30, -0.0, 3.0)}),
            *lights_rig().lights,
        ]
    )


def test_toml_round_trip() -> None:
    rig = full_rig()
    text = rig.to_toml()
    again = Rig.from_toml_text(text)
    assert again == rig
    assert again.to_toml() == text


def test_toml_reading_conveniences() -> None:
    rig = Rig.from_toml_text(
        """
[[light]]
shader = "pointlight"
params = { intensity = 2, lightcolor = 0.5 }

[[light]]
shader = "ambientlight"
"""
    )
    first, second = rig.lights
    assert first.name == "pointlight_1" and second.name == "ambientlight_2"
    assert first.params == {"intensity": 2.0, "lightcolor": (0.5, 0.5, 0.5)}
    assert isinstance(first.params["intensity"], float)
    assert Rig.from_toml_text("") == Rig([])


def test_from_toml_file_resolves_shader_paths(tmp_path: Path) -> None:
    path = tmp_path / "rig.toml"
    path.write_text('[[light]]\nshader = "sub/l.sl"\n[[light]]\nshader = "/abs/m.sl"\n')
    rig = Rig.from_toml(path)
    assert rig.lights[0].shader == str(tmp_path / "sub" / "l.sl")
    assert rig.lights[1].shader == "/abs/m.sl"
    with pytest.raises(OSError):
        Rig.from_toml(tmp_path / "missing.toml")
    (tmp_path / "bad.toml").write_bytes(b"\xff\xfe")
    with pytest.raises(RigError) as err:
        Rig.from_toml(tmp_path / "bad.toml")
    assert err.value.message.startswith("the rig file is not UTF-8 text")


def rig_error(text: str) -> RigError:
    with pytest.raises(RigError) as err:
        Rig.from_toml_text(text, "rig.toml")
    return err.value


@pytest.mark.parametrize(
    ("text", "line", "message"),
    [
        (
            '[[light]]\nname = "a"\nshader = "pointlite"\n',
            3,
            "unknown light type 'pointlite': expected one of ambientlight, distantlight,"
            " pointlight, spotlight, shadowspot, arealight, or the path of an RSL light shader (.sl)",
        ),
        (
            '[[light]]\nshader = "pointlight"\n\n[[light]]\nname = "b"\nshader = "spotlight"\n'
            '[light.params]\nconeangle = 0.5\nfrom = "up"\n',
            9,
            "light 'b': parameter 'from' of spotlight is a point ([x, y, z]), got \"up\"",
        ),
        (
            '[[light]]\nshader = "pointlight"\n[light.params]\nintensity = true\n',
            4,
            "light 'pointlight_1': parameter 'intensity' of pointlight is a float (a finite number),"
            " got true",
        ),
        (
            '[[light]]\nshader = "ambientlight"\n[light.params]\nlightcolor = [1, 2]\n',
            4,
            "light 'ambientlight_1': parameter 'lightcolor' of ambientlight is a color"
            " ([r, g, b] or one number), got [1, 2]",
        ),
        (
            '[[light]]\nshader = "pointlight"\n[light.params]\nintensty = 1\n',
            4,
            "light 'pointlight_1': pointlight has no parameter 'intensty' (it has intensity,"
            " lightcolor, from)",
        ),
        (
            '[[light]]\nshader = "x.sl"\n[light.params]\nm = [[1]]\n',
            4,
            "light 'x_1': parameter 'm' must be a finite number, a string or a list of 3 finite numbers,"
            " got [[1]]",
        ),
        (
            '[[light]]\nshader = "pointlight"\nintensity = 3\n',
            3,
            "unknown key 'intensity' in a light (expected one of name, shader, category,"
            " shadows, params; shader parameters go in [light.params])",
        ),
        ('[[light]]\nname = "k"\n', 1, "a light needs a 'shader' string"),
        (
            '[[light]]\nname = "k"\nshader = "pointlight"\n[[light]]\nname = "k"\n'
            'shader = "ambientlight"\n',
            5,
            "duplicate light name 'k'",
        ),
        (
            '[[light]]\nshader = "pointlight"\nshadows = "yes"\n',
            3,
            "light 'shadows' must be true or false",
        ),
        (
            '[rig]\nname = "x"\n',
            1,
            "unknown top-level key 'rig': a rig holds only [[light]], [coordsys.NAME] "
            "and [coshaders] tables",
        ),
    ],
)
def test_error_messages(text: str, line: int, message: str) -> None:
    err = rig_error(text)
    assert err.message == message
    assert err.line == line
    assert str(err) == f"rig.toml:{line}: {message}"


def test_malformed_toml_reports_its_line() -> None:
    err = rig_error('[[light]]\nshader = "pointlight"\nname = \n')
    assert err.line == 3
    assert err.message.startswith("malformed TOML: ")
    assert "line" not in err.message


def test_casts_shadows() -> None:
    assert not Light("a", "shadowspot").casts_shadows
    assert Light("a", "shadowspot", {"shadowname": "raytrace"}).casts_shadows
    assert Light("a", "pointlight", shadows=True).casts_shadows
    assert not Light("a", "pointlight").casts_shadows


def test_blender_units() -> None:
    point = from_blender_point(1000.0, (1, 0.5, 0.25), (1, 2, 3))
    assert point.params["intensity"] == pytest.approx(1000.0 / (4 * math.pi**2))
    assert point.params["from"] == (1.0, 2.0, 3.0)
    sun = from_blender_sun(3.0, (1, 1, 1), (0, 0, -1), location=(0, 0, 10))
    assert sun.params["intensity"] == pytest.approx(3.0 / math.pi)
    assert sun.params["to"] == (0.0, 0.0, 9.0)
    spot = from_blender_spot(100.0, (1, 1, 1), (0, 0, 0), (1, 0, 0), math.radians(40), 0.25)
    assert spot.params["coneangle"] == pytest.approx(math.radians(20))
    assert spot.params["conedeltaangle"] == pytest.approx(math.radians(5))
    assert spot.params["beamdistribution"] == 0.0
    area = from_blender_area(50.0, (1, 1, 1), (0, 1, 0))
    # an area light lights 4 times as much as a point light of its power (measured)
    assert area.shader == "arealight"
    assert area.params["intensity"] == pytest.approx(4 * point.params["intensity"] / 20)
    assert area.params["to"] == (0.0, 1.0, -1.0) and area.params["samples"] == 16.0
    world = from_blender_world((0.1, 0.2, 0.3), 2.0)
    assert world.params == {"intensity": 2.0, "lightcolor": (0.1, 0.2, 0.3)}


def test_blender_round_trip() -> None:
    for light in lights_rig().lights:
        b = blender_light_settings(light)
        assert b is not None
        if b.kind == "POINT":
            back = from_blender_point(b.energy, b.color, b.location, light.name)
        elif b.kind == "SUN":
            back = from_blender_sun(b.energy, b.color, b.direction, light.name, b.location)
        elif b.kind == "SPOT":
            back = from_blender_spot(
                b.energy, b.color, b.location, b.direction, b.spot_size, b.spot_blend, light.name
            )
            assert b.extra == {"beamdistribution": 0.0}
        else:
            back = from_blender_world(b.color, b.energy, light.name)
        assert back.shader == light.shader
        for key, value in light.params.items():
            assert back.params[key] == pytest.approx(value, rel=1e-12, abs=1e-12), key
    assert blender_light_settings(Light("f", "my.sl")) is None
    shadow = blender_light_settings(Light("s", "shadowspot", {"shadowname": "raytrace"}))
    assert shadow is not None and shadow.kind == "SPOT"
    assert shadow.extra == {
        "beamdistribution": 2.0,
        "shadowname": "raytrace",
        "samples": 16.0,
        "width": 1.0,
    }
    assert shadow.spot_size == pytest.approx(math.radians(60))
    assert shadow.spot_blend == pytest.approx(5 / 30)
