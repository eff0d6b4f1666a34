"""Light shaders in physical mode: what the Blender lamp standing in for each rig light
cannot reproduce is named in a warning (W4003), never dropped silently (an RSL light
file's lamp runs the RSL code: tests/test_lamps.py)."""

from __future__ import annotations

from pathlib import Path

from rsl_bridge.api import Options, translate_file
from rsl_bridge.rig import Light, Rig, physical_drops

TESTS = Path(__file__).parent
PLASTIC = TESTS / "seed" / "plastic.sl"
LAMP = """\
light lamp(float intensity = 1; point from = point (0, 0, 5))
{
    illuminate(from) { Cl = intensity * color (1, 0.5, 0.25) / (L . L); }
}
"""


def _rig(tmp_path: Path) -> Path:
    (tmp_path / "lamp.sl").write_text(LAMP)
    rig = tmp_path / "rig.toml"
    rig.write_text('[[light]]\nname = "key"\nshader = "pointlight"\n\n'
                   '[[light]]\nname = "cone"\nshader = "spotlight"\n'
                   'params = { beamdistribution = 3 }\n\n'
                   '[[light]]\nname = "mine"\nshader = "lamp.sl"\n\n'
                   '[[light]]\nname = "fill"\nshader = "ambientlight"\n')
    return rig


def test_physical_mode_names_what_each_lamp_drops(tmp_path: Path) -> None:
    tr = translate_file(PLASTIC, Options(mode="physical"), lights=_rig(tmp_path))
    assert tr.ok
    got = {d.args["light"]: d.args["dropped"] for d in tr.diagnostics if d.code == "W4003"}
    # the point and ambient lights map exactly, and the RSL light file's lamp runs its
    # code (rsl_bridge/osl/lamp.py; what a lamp cannot express: tests/test_lamps.py)
    assert set(got) == {"cone"}
    assert got["cone"].startswith("beamdistribution 3 (the cos^3 falloff")


def test_exact_mode_runs_the_rsl_lights_and_warns_of_nothing(tmp_path: Path) -> None:
    tr = translate_file(PLASTIC, Options(mode="exact"), lights=_rig(tmp_path))
    assert tr.ok and not [d for d in tr.diagnostics if d.code == "W4003"]
    assert "rsl_light_lamp(" in tr.osl and "rsl_light_spotlight(" in tr.osl


def test_drops_of_the_standard_lights() -> None:
    assert physical_drops(Light("p", "pointlight")) == []
    assert physical_drops(Light("s", "spotlight", {"beamdistribution": 0.0})) == []
    (spot,) = physical_drops(Light("s", "spotlight"))  # RSL's default beamdistribution 2
    assert spot.startswith("beamdistribution 2")
    shadow = physical_drops(Light("h", "shadowspot", {"shadowname": "key.shad",
                                                      "beamdistribution": 0.0}))
    assert shadow == ["shadowname 'key.shad' (shadow maps; Cycles traces shadows)"]
    assert Rig([Light("x", "mine.sl")]).lights[0].is_standard is False
