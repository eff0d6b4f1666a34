"""Co-shaders, the rest of RSL 2.0's handles (issue 13): ``getlights()`` (the rig's lights
as handles: ``light()`` runs one at ``P``, its parameters are members), ``getvar()``,
``hasvar()``, ``hasmethod()`` on a handle, and a co-shader's own ``getshader()``; all
resolved at translation time. Cycles renders each surface as the reference evaluates it,
and the reference agrees with the same surface written without handles."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rsl_bridge.api import Options, compile_osl, translate_file, translate_text
from rsl_bridge.reference.images import evaluate_scene
from rsl_bridge.rig import Light, Rig
from rsl_bridge.scenes import get_scene, shade_scene

SHADERS = Path(__file__).parent / "shaders" / "coshaders"
LIGHTLIST, PROBED = SHADERS / "lightlist.sl", SHADERS / "probed.sl"
WRAPPED, BANDED, STRIPES = SHADERS / "wrapped.sl", SHADERS / "banded.sl", SHADERS / "stripes.sl"
SHADED, LIT = SHADERS / "shaded.sl", Options(coshaders={"lit": SHADERS / "lambert.sl"})
WITH_STRIPES = Options(coshaders={"pattern": STRIPES})
BOTH = Options(coshaders={"wrap": BANDED, "pattern": STRIPES})

#: two lights: a warm point "key" (intensity above 1) and a cool distant "rim"
RIG = Rig([Light("key", "pointlight", {"intensity": 40.0, "from": (-3.0, -4.0, 5.0)},
                 category="front"),
           Light("rim", "distantlight", {"intensity": 0.6, "lightcolor": (0.4, 0.6, 1.0),
                                         "from": (4.0, 2.0, 3.0), "to": (0.0, 0.0, 0.0)},
                 category="back")])

# lightlist.sl as an illuminance loop: what the light handles must mean
LOOP = """\
surface loop(float Kd = 0.8; color warm = color(1, 0.8, 0.6)) {
    normal Nf = faceforward(normalize(N), I);
    color sum = 0;
    illuminance(P) {
        float power = 0;
        color tint = 1;
        if (lightsource("intensity", power) != 0 && power > 1) tint = warm;
        sum += tint * Cl * max(0, Nf . normalize(L));
    }
    Oi = Os;
    Ci = Oi * Kd * sum;
}
"""


def codes(tr) -> list[str]:
    return [d.code for d in tr.diagnostics]


def close(a: dict, b: dict) -> bool:
    hit = a["hit"]
    return bool(hit.sum() > 100 and np.allclose(a["Ci"][hit], b["Ci"][hit], rtol=0,
                                                 atol=1e-12))


# ------------------------------------------------------------------ getlights()

def test_light_handles_run_the_rigs_lights_as_an_illuminance_loop_does() -> None:
    tr = translate_file(LIGHTLIST, lights=RIG)
    assert tr.ok and codes(tr) == [], [d.message for d in tr.diagnostics]
    assert "float lights_[64] = {1.0, 2.0};" in tr.osl  # the rig's two lights, in order
    assert tr.osl.count("its light() at P") == 2
    assert compile_osl(tr).ok
    got = evaluate_scene(tr, "sphere", 32)
    want = evaluate_scene(translate_text(LOOP, "loop.sl", lights=RIG), "sphere", 32)
    assert close(got, want)
    hit = got["hit"]
    # both lights reach the sphere, and getvar() read each one's own intensity: the
    # warm tint of the key (intensity 40) and the rim's blue (0.6, untinted) both show
    assert np.ptp(got["Ci"][hit][:, 2] / np.maximum(got["Ci"][hit][:, 0], 1e-9)) > 0.3


def test_getlights_by_category_and_handles_after_the_co_shaders() -> None:
    text = LIGHTLIST.read_text().replace("getlights()", 'getlights("category", "back")')
    tr = translate_text(text, "back.sl", WITH_STRIPES, lights=RIG)
    assert tr.ok and codes(tr) == []
    # the co-shader "pattern" is handle 1 (not fetched here), the lights 2 and 3
    assert "float lights_[64] = {3.0};" in tr.osl
    assert "rsl_light_pointlight" not in tr.osl  # only the light fetched is compiled in
    got = evaluate_scene(tr, "sphere", 24)
    loop = LOOP.replace("illuminance(P)", 'illuminance("back", P)')
    assert close(got, evaluate_scene(translate_text(loop, "l.sl", lights=RIG), "sphere", 24))


def test_a_light_handle_answers_queries_and_members() -> None:
    src = ("surface q() { shader l[] = getlights(); color c = 0;\n"
           "  c = color(hasmethod(l[0], \"light\") + hasvar(l[1], \"to\"),\n"
           "            hasvar(l[0], \"to\") + getvar(l[1], \"intensity\"), l[1]->intensity);\n"
           "  Ci = c; }\n")
    tr = translate_text(src, "q.sl", lights=RIG)
    assert tr.ok and codes(tr) == [] and compile_osl(tr).ok
    got = evaluate_scene(tr, "plane", 8)
    assert np.allclose(got["Ci"][got["hit"]], [2.0, 1.0, 0.6], atol=1e-12)


def test_the_default_rig_gives_its_lights_to_a_path_as_to_a_translation() -> None:
    ref = evaluate_scene(LIGHTLIST, "sphere", 32)  # the scene's own (default) rig
    tr = translate_file(LIGHTLIST)
    assert tr.ok and "float lights_[64] = {1.0, 2.0};" in tr.osl  # key, then fill
    assert close(evaluate_scene(tr, "sphere", 32), ref)


def test_a_co_shader_fetches_the_lights_itself() -> None:
    tr = translate_file(SHADED, LIT, lights=RIG)
    assert tr.ok and codes(tr) == [] and compile_osl(tr).ok
    assert "float ls[64] = {2.0, 3.0};" in tr.osl  # "lit" is 1, the lights 2 and 3
    loop = ("surface w() { normal Nf = faceforward(normalize(N), I); Oi = Os; Ci = 0;\n"
            "  illuminance(P) { Ci += 0.8 * Cl * max(0, Nf . normalize(L)); } }")
    assert close(evaluate_scene(tr, "sphere", 32),
                 evaluate_scene(translate_text(loop, "w.sl", lights=RIG), "sphere", 32))


# ------------------------------------------------------------------ getvar and friends

def _probed_by_hand(pts: dict, present: bool, kd: float = 0.8) -> np.ndarray:
    """probed.sl's colour before lighting, by hand; and its additive terms."""
    s = pts["s"][pts["hit"]]
    base = np.array([0.9, 0.6, 0.3]) * np.ones((len(s), 1))
    if not present:
        return base, 0.1 * np.array([0.0, 1.0, 0.0]) * np.ones((len(s), 1))
    ink = np.array([0.1, 0.2, 0.8])
    phase = 0.5 + 0.5 * np.sin(2 * np.pi * 4 * s)
    base = (base + (ink - base) * phase[:, None]) * (0.5 + 4 / 16)
    return base, (0.25 * phase)[:, None] + 0.2 * ink


@pytest.mark.parametrize("present", [True, False], ids=["present", "missing"])
def test_getvar_hasvar_hasmethod_choose_on_the_handle(present: bool) -> None:
    tr = translate_file(PROBED, WITH_STRIPES if present else Options())
    assert tr.ok and compile_osl(tr).ok
    assert codes(tr) == ([] if present else ["W4011", "W4012"])
    if present:
        assert "rsl_getvar_phase_float" in tr.osl and "rsl_getvar_ink_color" in tr.osl
    else:
        assert "rsl_getvar" not in tr.osl  # nothing has them: getvar() is 0
    # Kd = 0: the unlit part (0.1 * base) and the added terms, against the hand values
    got = evaluate_scene(tr, "plane", 16, params={"Kd": 0.0})
    base, extra = _probed_by_hand(shade_scene(get_scene("plane"), 16, 16), present)
    assert np.allclose(got["Ci"][got["hit"]], 0.1 * base + extra, rtol=0, atol=1e-12)


def test_getvar_reads_a_parameter_as_the_material_sets_it() -> None:
    tr = translate_file(PROBED, Options(coshaders={"pattern": STRIPES},
                                        params={"pattern_freq": 8.0, "Kd": 0.0}))
    got = evaluate_scene(tr, "plane", 12, params={"pattern_freq": 8.0, "Kd": 0.0})
    s = shade_scene(get_scene("plane"), 12, 12)["s"][got["hit"]]
    phase = 0.5 + 0.5 * np.sin(2 * np.pi * 8 * s)
    red = (0.9 + (0.1 - 0.9) * phase) * (0.5 + 8 / 16)
    assert np.allclose(got["Ci"][got["hit"]][:, 0], 0.1 * red + 0.25 * phase + 0.02,
                       atol=1e-12)


# ------------------------------------------------------------------ a co-shader's getshader()

def test_a_co_shader_fetches_another_which_is_compiled_in_with_it() -> None:
    tr = translate_file(WRAPPED, BOTH)
    assert tr.ok and codes(tr) == [] and compile_osl(tr).ok
    assert "wrap_tint(" in tr.osl and "pattern_tint(" in tr.osl
    # the co-shader it fetches is set up (begin()) before the surface's statements
    assert tr.osl.index("pattern_phase = 0.5") < tr.osl.index("float w = 1.0;")
    got = evaluate_scene(tr, "plane", 16, params={"Kd": 0.0})
    pts = shade_scene(get_scene("plane"), 16, 16)
    s, t = pts["s"][got["hit"]], pts["t"][got["hit"]]
    phase = 0.5 + 0.5 * np.sin(2 * np.pi * 4 * s)
    c = np.array([0.9, 0.6, 0.3]) + (np.array([0.1, 0.2, 0.8]) - [0.9, 0.6, 0.3]) * phase[:, None]
    c = c * (0.75 + 0.25 * np.cos(2 * np.pi * 5 * t))[:, None]
    assert np.allclose(got["Ci"][got["hit"]], 0.1 * c, atol=1e-12)
    # without "pattern", banded's own getshader() gives null (W4011, in its own file)
    alone = translate_file(WRAPPED, Options(coshaders={"wrap": BANDED}))
    assert alone.ok and codes(alone) == ["W4011", "W4012"]
    assert alone.diagnostics[0].origin[0].name.endswith("banded.sl")


# ------------------------------------------------------------------ diagnostics

def test_handle_query_diagnostics(tmp_path: Path) -> None:
    bad = translate_text('surface s(string n = "phase") { shader h = getshader("pattern");\n'
                         "  float v = 0; float r = getvar(h, n, v) + hasvar(h, n)\n"
                         '    + hasmethod(h, "tint"); Ci = r; }', "s.sl", WITH_STRIPES)
    assert codes(bad) == ["E3033", "E3033"] and not bad.ok
    assert "getvar()" in bad.diagnostics[0].message
    for call in ['getlights("kind", "back")', 'getlights("category", "a", "x", "y")',
                 'getlights("category", s > 0.5 ? "a" : "b")']:
        tr = translate_text(f"surface s() {{ shader l[] = {call}; Ci = 0; }}", "s.sl",
                            lights=RIG)
        assert "E3034" in codes(tr) and not tr.ok, call


def test_a_missing_light_method_names_the_rigs_lights() -> None:
    # the help of W4012 lists what getlights() returns, not only the co-shaders
    text = ("surface s() { shader l[] = getlights(); vector L = 0; color c = 0;\n"
            "  if (arraylength(l) > 0) l[0]->glow(L, c); Ci = c; }")
    (w,) = translate_text(text, "s.sl", lights=RIG).diagnostics
    assert w.code == "W4012" and "rig light" in w.message
    names = ", ".join(f"'{u.name}'" for u in RIG.lights)
    assert w.help_text == f"co-shaders present: none; lights (getlights()): {names}"


def test_a_co_shader_that_fetches_itself_is_e3035(tmp_path: Path) -> None:
    me = tmp_path / "me.sl"
    me.write_text('class me() {\n  public color tint(color c) {\n'
                  '    shader h = getshader("pattern");\n    return h->tint(c);\n  }\n}\n')
    tr = translate_file(SHADERS / "patterned.sl", Options(coshaders={"pattern": me}))
    (e,) = [d for d in tr.diagnostics if d.is_error]
    assert e.code == "E3035" and not tr.ok and "pattern -> pattern" in e.message
    assert e.origin is not None and e.origin[0].name.endswith("me.sl")
    a, b = tmp_path / "a.sl", tmp_path / "b.sl"
    a.write_text('class a() { public color tint(color c) { shader o = getshader("b");\n'
                 "  return o->tint(c); } }\n")
    b.write_text('class b() { public color tint(color c) { shader o = getshader("pattern");\n'
                 "  return o->tint(c); } }\n")
    tr = translate_file(SHADERS / "patterned.sl", Options(coshaders={"pattern": a, "b": b}))
    errors = [d for d in tr.diagnostics if d.is_error]
    assert [d.code for d in errors] == ["E3035"] and "pattern -> b -> pattern" in \
        errors[0].message and errors[0].origin[0].name.endswith("b.sl")


# ------------------------------------------------------------------ Cycles

@pytest.mark.bpy
@pytest.mark.parametrize("case", ["lights", "lights-physical", "probed", "probed-missing",
                                  "wrapped", "shaded"])
def test_handle_surfaces_render_as_the_reference(case: str, tmp_path: Path) -> None:
    """Exact mode; and physical mode, where light() falls back to exact (W4001) and
    what the surface makes of it is its emission."""
    from rsl_bridge.compare import compare

    mode = "physical" if case.endswith("-physical") else "exact"
    path, opts, lights = {
        "lights-physical": (LIGHTLIST, Options(), RIG),
        "lights": (LIGHTLIST, Options(), RIG),
        "probed": (PROBED, WITH_STRIPES, None),
        "probed-missing": (PROBED, Options(), None),
        "wrapped": (WRAPPED, BOTH, None),
        "shaded": (SHADED, LIT, RIG),
    }[case]
    cmp = compare(path, "sphere", mode, 1, 48, lights=lights, out_dir=tmp_path,
                  options=opts)
    r = cmp.report
    assert r["hit_pixels"] > 200 and r["passes"], r
    assert any(w.startswith("W4001") for w in r["warnings"]) == (mode == "physical")
    assert np.ptp(cmp.reference) > 0.2
