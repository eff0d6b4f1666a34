"""The OSL back end: every seed shader translates in both modes, matches its golden OSL
snapshot and IR dump, and compiles with Cycles' own OSL compiler."""

from __future__ import annotations

import difflib
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from rsl_bridge.api import Options, translate_file, translate_text
from rsl_bridge.ir.dump import dump_shader
from rsl_bridge.kinds import MODES

TESTS = Path(__file__).parent
SEED = sorted((TESTS / "seed").glob("*.sl"))
SNAP = TESTS / "snapshots"
UPDATE = os.environ.get("UPDATE_SNAPSHOTS") == "1"


def _check_snapshot(path: Path, text: str) -> None:
    """The committed snapshot must equal ``text``. Only ``UPDATE_SNAPSHOTS=1`` writes it
    (a failing run leaves it as it was, so running again fails again)."""
    if UPDATE:
        path.write_text(text)
        return
    if not path.exists():
        pytest.fail(f"{path.name} is missing: run with UPDATE_SNAPSHOTS=1 and commit it")
    old = path.read_text()
    if old != text:
        diff = "".join(difflib.unified_diff(old.splitlines(True), text.splitlines(True),
                                            str(path), "now", n=2))
        pytest.fail(f"{path.name} differs (UPDATE_SNAPSHOTS=1 rewrites it if the change is "
                    f"intended):\n{diff[:4000]}")


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("path", SEED, ids=lambda p: p.stem)
def test_seed_translates_and_matches_snapshot(path: Path, mode: str) -> None:
    tr = translate_file(path, Options(mode=mode))
    errors = [d for d in tr.diagnostics if d.is_error]
    assert tr.ok and not errors, errors
    assert tr.osl is not None
    _check_snapshot(SNAP / f"{path.stem}.{mode}.osl", tr.osl)
    if mode == "exact":
        assert tr.shader is not None
        _check_snapshot(SNAP / f"{path.stem}.ir", dump_shader(tr.shader))


def test_physical_mode_maps_plastic_to_closures() -> None:
    tr = translate_file(TESTS / "seed" / "plastic.sl", Options(mode="physical"))
    osl = tr.osl or ""
    assert "diffuse(Nf)" in osl and 'microfacet("beckmann", Nf' in osl
    assert "illuminance" not in osl  # Cycles lights it: no rig loop remains
    assert "key_intensity" not in osl  # only the ambient light is still a parameter
    assert not [d for d in tr.diagnostics if d.code == "W4001"]


def test_physical_mode_falls_back_with_a_warning() -> None:
    src = ("surface s(float Kd = 1) {\n normal Nf = normalize(N);\n color c = diffuse(Nf);\n"
           " if (c[0] > 0.5) c = 1;\n Ci = c;\n}\n")
    tr = translate_text(src, "s.sl", Options(mode="physical"))
    assert tr.ok
    warns = [d for d in tr.diagnostics if d.code == "W4001"]
    assert warns and "diffuse()" in warns[0].message
    assert "illuminance over 1 light(s), unrolled: key" in (tr.osl or "")  # evaluated over the rig instead


def test_model_only_what_the_scene_requires() -> None:
    """No light code for an unlit shader, no prelude helper it does not call."""
    tr = translate_text("surface s() { Ci = color(s, t, 0); }", "s.sl")
    osl = tr.osl or ""
    assert "RslLights" not in osl and "rsl_light_" not in osl
    assert "@helper" not in osl
    lit = translate_file(TESTS / "seed" / "userlines.sl").osl or ""
    # ptlined maps to OSL's 3-argument distance() (osl/builtins.py)
    assert "distance(P1_local, P2_local, Here)" in lit


def test_unsupported_constructs_are_diagnosed_not_translated() -> None:
    src = 'surface s() { Ci = photonmap("caustics.map", P, N); }'
    tr = translate_text(src, "s.sl")
    assert not tr.ok and tr.osl is None
    err = next(d for d in tr.diagnostics if d.code == "E4001")
    assert "photonmap" in err.message and "Cycles" in (err.help_text or "")
    tr = translate_text("volume fog() { Ci = Ci * 0.5; }", "fog.sl")
    assert not tr.ok and any(d.code == "E4001" and "volume" in d.message
                             for d in tr.diagnostics)


_COMPILE_ALL = r"""
import json, sys
import bpy, _cycles
results = {}
for src in sys.argv[1:]:
    results[src] = bool(_cycles.osl_compile(src, src + ".oso"))
print("RESULT " + json.dumps(results))
"""


@pytest.mark.bpy
def test_every_translation_compiles_with_cycles(tmp_path: Path) -> None:
    sources = []
    for path in SEED:
        for mode in MODES:
            tr = translate_file(path, Options(mode=mode))
            assert tr.osl is not None, path
            out = tmp_path / f"{path.stem}.{mode}.osl"
            out.write_text(tr.osl)
            sources.append(str(out))
    proc = subprocess.run([sys.executable, "-c", _COMPILE_ALL, *sources],
                          capture_output=True, text=True, timeout=300)
    line = next((ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT ")), None)
    assert line is not None, proc.stdout[-3000:] + proc.stderr[-3000:]
    results = json.loads(line[7:])
    failed = [Path(s).name for s, ok in results.items() if not ok]
    assert not failed, (failed, proc.stdout[-4000:])
    assert len(results) == 2 * len(SEED)


@pytest.mark.bpy
def test_compile_flag_and_compiler_errors_map_to_rsl_lines(tmp_path: Path, capsys) -> None:
    from rsl_bridge.api import compile_osl
    from rsl_bridge.cli import rsl2osl_main

    assert rsl2osl_main(["--compile", "-o", str(tmp_path / "p.osl"),
                         str(TESTS / "seed" / "plastic.sl")]) == 0
    assert (tmp_path / "p.osl").exists()
    broken = "shader s(output color c = 0)\n{\n    // probe.sl:7\n    c = undefined_thing;\n}\n"
    res = compile_osl(broken)
    assert not res.ok
    err = res.diagnostics[0]
    assert err.code == "E4003" and "bug in rsl_bridge" in err.message
    assert "OSL line 4 (from RSL probe.sl:7)" in (err.help_text or "")
    assert "undefined_thing" in (err.help_text or "")


LIGHT_FILE = """
light beam(float intensity = 2; color lightcolor = 1; point from = point "shader" (0, 0, 4);
           string __category = "")
{
    illuminate(from, vector(0, 0, -1), radians(20))
        Cl = intensity * lightcolor / (L . L);
}
"""

RIG = """
[[light]]
name = "beam"
shader = "beam.sl"
category = "spot"
shadows = true
[light.params]
intensity = 3.0

[[light]]
name = "rim"
shader = "pointlight"
category = "rim"
[light.params]
intensity = 9.0
from = [4.0, 0.0, 1.0]
"""

CATEGORY_SURFACE = """
surface lit()
{
    normal Nf = faceforward(normalize(N), I);
    color c = 0;
    illuminance("spot", P, Nf, PI/2) { c += Cl * (normalize(L) . Nf); }
    Ci = c;
}
"""


def test_rig_file_with_a_light_shader_file_categories_and_shadows(tmp_path: Path,
                                                                  capsys) -> None:
    from rsl_bridge.cli import rsl2osl_main

    (tmp_path / "beam.sl").write_text(LIGHT_FILE)
    (tmp_path / "rig.toml").write_text(RIG)
    (tmp_path / "lit.sl").write_text(CATEGORY_SURFACE)
    code = rsl2osl_main(["--lights", str(tmp_path / "rig.toml"), "-o", "-",
                         str(tmp_path / "lit.sl")])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert "int rsl_light_beam(point Ps, float intensity" in out  # the file's light
    assert "beam_intensity = 3.0" in out  # the rig's value as the socket default
    assert "illuminance over 1 light(s), unrolled: beam" in out  # "rim" is not in category "spot"
    assert "rsl_light_pointlight" not in out  # so its code is not written at all
    assert "rsl_unshadowed(rsl_Ps, L, length(L))" in out  # shadows = true traces
    assert "rsl_incone(L, vector(0.0, 0.0, -1.0)" in out  # the light's own cone


def test_bad_rig_is_a_clear_error(tmp_path: Path, capsys) -> None:
    from rsl_bridge.cli import rsl2osl_main

    (tmp_path / "rig.toml").write_text('[[light]]\nshader = "laser"\n')
    code = rsl2osl_main(["--lights", str(tmp_path / "rig.toml"), "-o", "-",
                         str(TESTS / "seed" / "plastic.sl")])
    _, err = capsys.readouterr()
    assert code == 1
    assert "error[E4005]: malformed light rig" in err and "laser" in err
    code = rsl2osl_main(["--lights", str(tmp_path / "none.toml"), "-o", "-",
                         str(TESTS / "seed" / "plastic.sl")])
    _, err = capsys.readouterr()
    assert code == 2 and "error[E0005]: cannot read light rig" in err


@pytest.mark.bpy
def test_a_shader_that_never_touches_Oi_compiles() -> None:
    from rsl_bridge.api import compile_osl

    tr = translate_file(TESTS / "shaders" / "control.sl", shader="bare")
    assert tr.ok and tr.shader is not None and tr.shader.name == "bare"
    res = compile_osl(tr)
    assert res.ok, res.messages


def test_back_end_diagnostics(tmp_path: Path, capsys) -> None:
    from rsl_bridge.cli import rsl2osl_main

    # a file of functions only: nothing to translate (E0004)
    code = rsl2osl_main(["-o", "-", str(TESTS / "seed" / "errors" / "ward_c1.sl").replace(
        "errors/ward_c1", "ward")])
    assert code == 0  # ward.sl has its shader
    funcs = tmp_path / "funcs.sl"
    funcs.write_text("float sq(float x) { return x * x; }\n")
    assert rsl2osl_main(["-o", "-", str(funcs)]) == 1
    assert "error[E0004]: the input has no shader definition" in capsys.readouterr().err
    # recursion cannot be inlined into OSL (E4006)
    rec = tmp_path / "rec.sl"
    rec.write_text("float f(float x) { return x > 0 ? f(x - 1) : 0; }\n"
                   "surface s() { Ci = f(3); }\n")
    assert rsl2osl_main(["-o", "-", str(rec)]) == 1
    assert "error[E4006]: recursive call to 'f'" in capsys.readouterr().err
    # a rig naming a light shader file that does not exist (E4004), and a light whose
    # default is not a constant the rig could place (E4002)
    (tmp_path / "rig.toml").write_text('[[light]]\nname = "a"\nshader = "missing.sl"\n')
    assert rsl2osl_main(["--lights", str(tmp_path / "rig.toml"), "-o", "-",
                         str(TESTS / "seed" / "plastic.sl")]) == 1
    err = capsys.readouterr().err
    assert "error[E4004]: light shader" in err and "missing.sl' not found" in err
    (tmp_path / "odd.sl").write_text("light odd(float k = sin(time)) { illuminate(point(0)) "
                                     "Cl = k; }\n")
    (tmp_path / "rig2.toml").write_text('[[light]]\nname = "b"\nshader = "odd.sl"\n')
    assert rsl2osl_main(["--lights", str(tmp_path / "rig2.toml"), "-o", "-",
                         str(TESTS / "seed" / "plastic.sl")]) == 1
    err = capsys.readouterr().err
    assert "error[E4002]" in err and "'k' is not a constant" in err


def test_printf_and_format_map_rsl_conversions() -> None:
    src = ('surface pf(float k = 2) {\n  string msg = format("k=%f c=%c at %p", k, Cs, P);\n'
           '  printf("%s n=%n m=%m\\n", msg, N, matrix 1);\n  Ci = Cs;\n}\n')
    tr = translate_text(src, "pf.sl")
    assert tr.ok, [d.message for d in tr.diagnostics]
    osl = tr.osl or ""
    assert 'format("k=%f c=%g at %g", k, g.Cs, g.P)' in osl
    assert 'printf("%s n=%g m=%g\\n", msg, g.N, matrix(1.0))' in osl


# Each translated with exit 0 into OSL that Cycles' compiler rejected (found by fuzzing);
# the fix named beside each. (name, RSL, file name)
_ONCE_BROKEN = [
    # stdlib.sl's symbols and the user's had the same uids: lowering mixed their variables
    ("user_function_and_diffuse",
     "float f(float m) { return m; }\n"
     "surface a() { Ci = f(1) * diffuse(normalize(N)); }", "a.sl"),
    # xcomp() of an expression emitted (...)[0]: it goes through rsl_comp now
    ("xcomp_of_an_expression", "surface b() { Ci = xcomp(N + I); }", "b.sl"),
    # Nout = g.N needs N in RslGlobals even when the shader never reads N
    ("displacement_without_N", "displacement c(float Km = 0.1) { P += Km * normalize(Ng); }",
     "c.sl"),
    # an RSL parameter named like an output socket is renamed (two 'Nout' parameters)
    ("parameter_named_Nout", "displacement d(float Nout = 0.1) { P += Nout * N; }", "d.sl"),
    # a light shader's user functions are written (they were written before the light
    # function that calls them had marked them used)
    ("light_calls_a_function",
     "float half(float x) { return x / 2; }\n"
     "light e(float intensity = 1) { illuminate(point(0, 0, 5)) Cl = half(intensity); }",
     "e.sl"),
    # -(-1.25) was written --1.25, OSL's decrement (found by tests/genprog.py)
    ("double_minus", "surface g() { float a = -(-1.25); Ci = -(-a) * -(-Cs); }", "g.sl"),
    # a constant index past the array was written as a huge OSL int (found by make fuzz)
    ("constant_index_clamped", "surface h() { float e[2] = {1, 2}; Ci = e[1e20]; }", "h.sl"),
    # Ol inside illuminance was never declared (found by make fuzz)
    ("Ol_in_illuminance", "surface i() { color C = 0; illuminance (P) { C += Ol; } Ci = C; }",
     "i.sl"),
    # a method's local hiding a class parameter (found by make fuzz)
    ("method_local_hides_a_class_parameter",
     "class j(float k = 1) { public void surface(output color Ci, Oi) "
     "{ float k = 2; Ci = k; } }", "j.sl"),
    # variables declared at file scope were never declared in the OSL (found by make fuzz)
    ("file_scope_variables",
     "point P2 = point(0.7, 0.7, 0);\nfloat k = 0.5;\n"
     "float f(float x) { extern float k; return x * k; }\n"
     "surface fs() { Ci = f(distance(P, P2)); }", "fs.sl"),
    # a file name holding a newline and a #define: comments stay comments
    ("hostile_file_name", "surface f() { Ci = 1; }", "x\n#define Ci Cs\ny.sl"),
]


@pytest.mark.bpy
@pytest.mark.parametrize(("name", "source", "file"), _ONCE_BROKEN, ids=[c[0] for c in _ONCE_BROKEN])
def test_once_broken_translations_compile(name: str, source: str, file: str,
                                          tmp_path: Path) -> None:
    from rsl_bridge.api import compile_osl

    tr = translate_text(source, file)
    assert tr.ok, [d.message for d in tr.diagnostics]
    assert tr.osl is not None
    if name == "parameter_named_Nout":
        assert tr.osl.count("output normal Nout") == 1 and "float Nout_ =" in tr.osl
    if name == "hostile_file_name":
        assert not any(line.startswith("#define") for line in tr.osl.splitlines())
    res = compile_osl(tr)
    assert res.ok, res.messages[-2000:]


@pytest.mark.bpy
def test_an_empty_rig_still_compiles(tmp_path: Path) -> None:
    """``light = []``: diffuse() sees no light, and its function still takes the lights
    (the struct was missing; found by make fuzz)."""
    from rsl_bridge.api import compile_osl

    rig = tmp_path / "rig.toml"
    rig.write_text("light = []\n")
    tr = translate_file(TESTS / "seed" / "plastic.sl", lights=rig)
    assert tr.ok and tr.osl is not None and "struct RslLights { int rsl_none; };" in tr.osl
    res = compile_osl(tr)
    assert res.ok, res.messages[-2000:]


def test_reference_runs_a_user_function_next_to_diffuse() -> None:
    """The same uid collision broke the reference evaluator (a numpy broadcast error)."""
    import numpy as np

    from rsl_bridge.reference.images import evaluate_scene

    tr = translate_text(_ONCE_BROKEN[0][1], "a.sl")
    img = evaluate_scene(tr, "sphere", 16)
    plain = evaluate_scene(translate_text(
        "surface a() { Ci = diffuse(normalize(N)); }", "a.sl"), "sphere", 16)
    assert img["Ci"].max() > 0.1
    np.testing.assert_allclose(img["Ci"], plain["Ci"], rtol=0, atol=1e-12)  # f(1) == 1


def test_compiler_report_starts_with_the_first_error_in_rsl_terms() -> None:
    """What the add-on's text block and rsl2osl --compile show when Cycles rejects our
    OSL: errors before warnings, each with its RSL line, no temporary paths."""
    from rsl_bridge.api import compiler_messages

    osl = "shader s()\n{\n    // plastic.sl:7\n    float a = 1;\n    // plastic.sl:9\n    b = 2;\n}\n"
    printed = ("/tmp/tmpab12_x.osl:4: warning: unused variable a\n"
               "<osl>:6: error: 'b' was not declared in this scope\n")
    report = compiler_messages(printed, osl)
    first, second = report.splitlines()
    assert first == "OSL line 6 (from RSL plastic.sl:9): error: 'b' was not declared in this scope"
    assert second.startswith("OSL line 4 (from RSL plastic.sl:7): warning")
    assert "/tmp" not in report
