"""The ray-tracing built-ins and the gather statement at translation time
(rsl_bridge/osl/tracecalls.py, rsl_bridge/ir/gather.py): the OSL they become, compiled
by Cycles' compiler, and each diagnostic they give, with its RSL location. Renders are
in tests/test_raytrace_render.py."""

from __future__ import annotations

import pytest

from rsl_bridge.api import Options, compile_osl, translate_text


def _surface(body: str, options: Options | None = None):
    text = "surface t()\n{\n" + "".join(f"    {line}\n" for line in body.splitlines()) + "}\n"
    return translate_text(text, "t.sl", options)


GATHER = """normal Nf = faceforward(normalize(N), I);
float hits = 0, len = 0;
point hp = 0; vector dir = 0; normal hn = 0, hg = 0; color c = 0, cs = 0; point o = 0;
gather("illuminance", P, Nf, 0.5, 9, "ray:length", len, "primitive:P", hp,
       "ray:direction", dir, "primitive:N", hn, "primitive:Ng", hg, "surface:Ci", c,
       "surface:Cs", cs, "ray:origin", o, "maxdist", 5) {
    hits += len;
    if (hits > 3) break;
} else {
    hits -= 1;
    continue;
}
Ci = hits + c + cs + color(hp) + color(dir) + color(hn) + color(hg) + color(o);"""


@pytest.mark.bpy
def test_every_form_compiles_with_cycles() -> None:
    body = GATHER + """
Ci += trace(P, N) + trace(P, N, "maxdist", 2) + transmission(P, P + N)
    + indirectdiffuse(P, N, 4) + indirectdiffuse(P, N, 4, "maxdist", 1)
    + visibility(P, point(0, 0, 3)) + raydepth() + raylevel();
float d = 0; string k = "";
Ci += rayinfo("depth", d) + rayinfo("type", k) + d;"""
    tr = _surface(body)
    assert tr.ok, [d.message for d in tr.diagnostics]
    res = compile_osl(tr)
    assert res.ok, res.messages
    for text in ('getmessage("trace", "hitdist"', 'getmessage("trace", "object:color"',
                 "rsl_cone_dir(", "rsl_transmission(", "rsl_rayinfo_type()"):
        assert text in tr.osl, text


def test_gather_is_one_loop_so_break_and_continue_act_on_it() -> None:
    tr = _surface(GATHER)
    assert tr.ok
    loops = [ln for ln in tr.osl.splitlines() if ln.strip().startswith(("for (", "while ("))]
    assert len(loops) == 1, loops
    assert "break;" in tr.osl and "continue;" in tr.osl


def _codes(tr) -> list[str]:
    return [d.code for d in tr.diagnostics]


def test_gather_category_other_than_illuminance_is_e4009() -> None:
    tr = _surface('gather("samplepattern", P, N, 0.5, 4) { Ci += 1; }')
    assert _codes(tr) == ["E4009"] and not tr.ok
    d = tr.diagnostics[0]
    assert '"samplepattern"' in d.message and d.span is not None
    tr = _surface('string cat = "illuminance";\ngather(cat, P, N, 0.5, 4) { Ci += 1; }')
    assert _codes(tr) == ["E4009"] and "run time" in tr.diagnostics[0].message


def test_gather_output_of_the_wrong_type_is_e4010() -> None:
    tr = _surface('color len = 0;\ngather("illuminance", P, N, 0.5, 4, "ray:length", len) '
                  "{ Ci += len; }")
    assert _codes(tr) == ["E4010"] and not tr.ok
    assert "float" in tr.diagnostics[0].message and "color" in tr.diagnostics[0].message
    tr = _surface('gather("illuminance", P, N, 0.5, 4, "ray:length", 2) { Ci += 1; }')
    assert _codes(tr) == ["E4010"] and "a value" in tr.diagnostics[0].message


@pytest.mark.bpy
def test_gather_into_a_parameter_and_a_global_compiles() -> None:
    """An output variable may be a shader parameter (the writer copies it) or a
    writable global."""
    text = ('surface t(float len = 0)\n{\n    gather("illuminance", P, N, 0.5, 4, '
            '"ray:length", len, "surface:Ci", Ci) { Oi = len; }\n}\n')
    tr = translate_text(text, "t.sl")
    assert tr.ok, [d.message for d in tr.diagnostics]
    res = compile_osl(tr)
    assert res.ok, res.messages


def test_gather_output_without_an_answer_is_w4008_and_left_unchanged() -> None:
    tr = _surface('color o = 0.5;\ngather("illuminance", P, N, 0.5, 4, "surface:Oi", o) '
                  "{ Ci += o; }")
    assert _codes(tr) == ["W4008"] and tr.ok
    assert "surface:Oi" in tr.diagnostics[0].message
    assert "surface:Oi" not in tr.osl  # nothing sets the variable


def test_dropped_sampling_options_are_w4007() -> None:
    tr = _surface('Ci = trace(P, N, "samples", 4, "bias", 0.01);\n'
                  'gather("illuminance", P, N, 0.5, 4, "distribution", "cosine") { Ci += 1; }')
    assert _codes(tr).count("W4007") == 3 and tr.ok
    trace_warnings = [d for d in tr.diagnostics if "trace()" in d.message]
    assert trace_warnings and all(d.where and d.where[1] == 3 for d in trace_warnings)
    tr = _surface('Ci = trace(P, N, "colour", 4);')
    assert _codes(tr) == ["E4001"]


def test_rayinfo_of_an_unanswered_name_is_w4002() -> None:
    tr = _surface('float v = 0;\nCi = rayinfo("speculardepth", v) + v;')
    assert _codes(tr) == ["W4002"] and tr.ok
    assert "rayinfo" in tr.diagnostics[0].message


def test_physical_mode_mirror_is_a_reflection_closure() -> None:
    tr = _surface("normal Nf = faceforward(normalize(N), I);\n"
                  "Ci = 0.5 * trace(P, reflect(I, Nf)) + Cs * diffuse(Nf);",
                  Options(mode="physical"))
    assert tr.ok and not _codes(tr)
    assert "reflection(normal(" in tr.osl and "rsl_hit_color" not in tr.osl


def test_physical_mirror_through_a_local_declared_once() -> None:
    """`vector R = reflect(I, Nf); ... trace(P, R)` is the same mirror; a direction that
    is assigned again, or whose normal is, keeps the traced ray (W4006)."""
    mirror = ("normal Nf = faceforward(normalize(N), I);\n"
              "vector R = reflect(I, Nf);\nCi = 0.8 * trace(P, R);")
    tr = _surface(mirror, Options(mode="physical"))
    assert tr.ok and not _codes(tr) and "reflection(normal(" in tr.osl
    for change in ("R = -R;", "Nf = -Nf;"):
        body = mirror.replace("Ci =", change + "\nCi =")
        tr = _surface(body, Options(mode="physical"))
        assert tr.ok and _codes(tr) == ["W4006"] and "reflection(" not in tr.osl, change


def test_the_ir_dump_shows_gather() -> None:
    from rsl_bridge.ir.dump import dump_shader

    tr = _surface(GATHER)
    text = dump_shader(tr.shader)
    assert "gather position=" in text and "ray:length=" in text and "\n" in text
    assert text.count("else") >= 1
