"""Physical mode's closure plan (rsl_bridge/osl/physical.py) when the colour holding the
closures is changed after the lighting call: ``Ci *= Oi`` at the end of a shader, or a
change inside a branch. The closure terms must follow every later linear change, and a
change they cannot follow must leave that lighting in exact mode (W4001), never drop
the change silently."""

from __future__ import annotations

from pathlib import Path

import pytest

from rsl_bridge.api import Options, translate_text

SCALED = """surface scaled(float Kd = 0.8; float k = 0.5)
{
    normal Nf = faceforward(normalize(N), I);
    Ci = Kd * Cs * diffuse(Nf);
    Ci *= k;
    Oi = Os;
    Ci = Ci * Oi;
}
"""

BRANCHED = """surface branched(float Kd = 0.8)
{
    normal Nf = faceforward(normalize(N), I);
    Ci = Kd * Cs * diffuse(Nf);
    if (s > 0.5)
        Ci *= 0.25;
}
"""

CLAMPED = """surface clamped(float Kd = 0.8)
{
    normal Nf = faceforward(normalize(N), I);
    Ci = Kd * Cs * diffuse(Nf);
    Ci = clamp(Ci, color(0), color(0.3));
}
"""


def _physical(text: str, name: str):
    tr = translate_text(text, f"{name}.sl", Options(mode="physical"))
    assert tr.ok and tr.osl is not None
    return tr


def test_later_linear_changes_scale_the_closures() -> None:
    tr = _physical(SCALED, "scaled")
    assert "W4001" not in [d.code for d in tr.diagnostics]
    osl = tr.osl
    assert "closure color rsl_closure1 = k * rsl_closure0;" in osl
    assert "closure color rsl_closure2 = g.Oi * rsl_closure1;" in osl
    assert "Cout = g.Ci * emission() + rsl_closure2;" in osl


@pytest.mark.parametrize("text,name", [(BRANCHED, "branched"), (CLAMPED, "clamped")])
def test_changes_the_closures_cannot_follow_keep_the_lighting_exact(text: str,
                                                                    name: str) -> None:
    tr = _physical(text, name)
    (w,) = [d for d in tr.diagnostics if d.code == "W4001"]
    assert "diffuse()" in w.message
    assert "diffuse(Nf)" not in tr.osl  # no Cycles closure: the light sum, as emission


@pytest.mark.bpy
@pytest.mark.parametrize("text,name", [(SCALED, "scaled"), (BRANCHED, "branched")])
def test_the_changed_colour_renders_as_the_reference(text: str, name: str,
                                                     tmp_path: Path) -> None:
    """One sample, a point light, a diffuse closure: Cycles' physical render is the
    reference's picture (a dropped `Ci *= k` would be off by half)."""
    from rsl_bridge.compare import compare

    src = tmp_path / f"{name}.sl"
    src.write_text(text)
    cmp = compare(src, "plane", "physical", 1, 32, out_dir=tmp_path)
    assert cmp.report["passes"] and cmp.report["max_abs_error"] < 1e-3, cmp.report
    assert cmp.reference.max() > 0.05


RETURNS = """surface early(float Kd = 0.8)
{
    normal Nf = faceforward(normalize(N), I);
    Ci = Kd * Cs * diffuse(Nf);
    if (s > 0.5)
        return;
    Oi = Os;
}
"""

RETURN_BEFORE_CHANGE = RETURNS.replace("    Oi = Os;\n", "    Ci *= 0.5;\n")


def test_a_closure_captured_before_a_return_is_in_scope_at_the_output() -> None:
    """A shader with a return runs in a loop (RSL return -> break): the closure is
    declared before it, so the output sees it (it was E4003, an undeclared closure);
    a change after the return, which may not run, keeps the lighting exact."""
    from rsl_bridge.api import compile_osl

    tr = _physical(RETURNS, "early")
    assert "W4001" not in [d.code for d in tr.diagnostics]
    assert compile_osl(tr.osl).ok and "+ rsl_closure0;" in tr.osl
    tr = _physical(RETURN_BEFORE_CHANGE, "late")
    assert "W4001" in [d.code for d in tr.diagnostics] and compile_osl(tr.osl).ok


def test_a_class_pipeline_gives_closures_through_its_stages() -> None:
    """tests/shaders/pipeline.sl: lighting() captures the diffuse closure inside its own
    block, postlighting() scales it; both are declared where the output sees them."""
    from rsl_bridge.api import compile_osl, translate_file

    tr = translate_file(Path(__file__).parent / "shaders" / "pipeline.sl",
                        Options(mode="physical"))
    assert tr.ok and "W4001" not in [d.code for d in tr.diagnostics]
    assert "rsl_closure1 = k * g.Oi * rsl_closure0;" in tr.osl
    assert compile_osl(tr.osl).ok


@pytest.mark.bpy
def test_the_class_pipeline_renders_in_physical_mode_as_the_reference(tmp_path: Path
                                                                      ) -> None:
    from rsl_bridge.compare import compare

    cmp = compare(Path(__file__).parent / "shaders" / "pipeline.sl", "plane", "physical",
                  1, 32, out_dir=tmp_path)
    assert cmp.report["passes"] and cmp.report["max_abs_error"] < 1e-3, cmp.report
    assert cmp.reference.max() > 0.05
