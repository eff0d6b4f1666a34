"""How exact mode writes ``illuminance`` over a rig (osl/lightloop.py): a loop without
``break``/``continue``/``return`` is unrolled into one block per light; a light that
loops at ``P`` reach is run once at the body's start (unless the shader assigns ``P`` or
the light calls ``random()``); and the pictures still agree with the reference."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from rsl_bridge.api import translate_text
from rsl_bridge.rig import Light, Rig, default_rig

LOOPS = """surface loops(float Kd = 1) {
    normal Nf = faceforward(normalize(N), I);
    color c = 0, first = 0;
    illuminance(P, Nf, PI / 2) { c += Cl * (normalize(L) . Nf); }
    illuminance(P, Nf, PI / 2) { first = Cl; break; }
    Ci = Kd * c + 0.25 * first + 0.1 * diffuse(Nf);
}
"""
MOVED = LOOPS.replace("normal Nf = faceforward(normalize(N), I);",
                      "P += 0.05 * normalize(N);\n    normal Nf = faceforward(normalize(N), I);")
RANDOM_LIGHT = """light flicker(float intensity = 1; point from = point(0, 0, 3)) {
    illuminate(from) { Cl = intensity * random() / (L . L); }
}
"""


def two_lights() -> Rig:
    key = default_rig().by_name("key")
    spot = Light("spot", "spotlight", {"intensity": 60.0, "from": (3.0, -3.0, 3.0),
                                       "to": (0.0, 0.0, 0.0), "coneangle": 0.5})
    return Rig([key, spot])


def test_loops_without_jumps_are_unrolled_and_lights_run_once() -> None:
    tr = translate_text(LOOPS, "loops.sl", lights=two_lights())
    assert tr.ok, [d.message for d in tr.diagnostics]
    osl = tr.osl or ""
    # the first loop and diffuse()'s are unrolled; the one with a break stays a loop
    assert osl.count("illuminance over 2 light(s), unrolled: key, spot") == 2
    assert osl.count("for (int rsl_li") == 1 and "break;" in osl
    # each light runs once, at P, before the loops; the loops take its result
    assert osl.count("lights.key_rsl_lit = rsl_light_pointlight(g.P") == 1
    assert osl.count("lights.spot_rsl_lit = rsl_light_spotlight(g.P") == 1
    assert osl.count("rsl_lit = lights.key_rsl_lit;") == 3
    assert "(rsl_Ps" not in osl  # no light runs inside a loop
    assert "@rsl-light-cache" not in osl  # the writer's mark is always replaced


def test_a_light_no_written_loop_takes_is_not_run() -> None:
    """Physical mode maps ward's lighting function to a closure: the function and its
    loop are not written, so neither is the light's run at P."""
    from rsl_bridge.api import Options, translate_file

    seed = Path(__file__).parent / "seed"
    tr = translate_file(seed / "ward.sl", Options(mode="physical"))
    assert tr.ok and "_rsl_lit" not in (tr.osl or "")
    assert "@rsl-light-cache" not in (tr.osl or "")
    assert "lights.key_rsl_lit = " in (translate_file(seed / "ward.sl").osl or "")


def test_no_light_is_cached_where_P_moves_or_the_light_calls_random(tmp_path: Path) -> None:
    tr = translate_text(MOVED, "moved.sl", lights=two_lights())
    assert tr.ok and "_rsl_lit" not in (tr.osl or "")
    assert (tr.osl or "").count("rsl_lit = rsl_light_pointlight(rsl_Ps") == 3
    (tmp_path / "flicker.sl").write_text(RANDOM_LIGHT, encoding="utf-8")
    rig = Rig([Light("f", str(tmp_path / "flicker.sl"), {"intensity": 2.0})])
    tr = translate_text(LOOPS, "loops.sl", lights=rig)
    assert tr.ok, [d.message for d in tr.diagnostics]
    assert "f_rsl_lit" not in (tr.osl or "")
    assert "rsl_lit = rsl_light_flicker(rsl_Ps" in (tr.osl or "")


@pytest.mark.bpy
@pytest.mark.parametrize("source", [LOOPS, MOVED], ids=["cached", "P-moved"])
def test_unrolled_and_cached_loops_agree_with_the_reference(source: str, tmp_path: Path
                                                            ) -> None:
    from rsl_bridge.compare import compare

    path = tmp_path / "loops.sl"
    path.write_text(source, encoding="utf-8")
    cmp = compare(path, "sphere", "exact", 1, 40, lights=two_lights(), out_dir=tmp_path)
    assert np.ptp(cmp.reference) > 0.05, "a blank picture passes nothing"
    assert cmp.report["passes"], cmp.report


def test_a_loop_a_sampled_light_reaches_stays_a_loop_and_the_light_is_not_cached() -> None:
    """An area light's points differ per pass: its loop keeps the (light, point) loop and
    the light runs inside it; the point light beside it is still run once at P."""
    from rsl_bridge.scenes import area_rig

    rig = Rig([default_rig().by_name("key"), *area_rig(4).lights])
    tr = translate_text(LOOPS.replace("    illuminance(P, Nf, PI / 2) { first = Cl; break; }\n",
                                      ""), "loops.sl", lights=rig)
    assert tr.ok, [d.message for d in tr.diagnostics]
    osl = tr.osl or ""
    area = rig.lights[1].name
    assert "unrolled" not in osl
    assert re.search(r"for \(int rsl_li\d*_f = 0;", osl)  # the (light, point) loop
    assert f"{area}_rsl_lit" not in osl and "lights.key_rsl_lit = " in osl
    assert re.search(r"rsl_light_arealight\(rsl_Ps, .*\(float\)rsl_li\d*_s, L, Cl\)", osl)
