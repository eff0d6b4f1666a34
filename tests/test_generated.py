"""Generated programs (tests/genprog.py): random well-typed RSL expressions over every
usable builtin signature translate, compile with Cycles' compiler (a failure is E4003,
our bug) and agree with the reference evaluator on the plane. A fixed, derandomized draw
of CASES cases runs here; ``make fuzz-programs`` runs many more with fresh seeds."""

from __future__ import annotations

import importlib.util
import tempfile
from pathlib import Path

import pytest
from genprog import CASES_PER_SHADER, SIGNATURES, SIZE, cases, run_batch, shader_text
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rsl_bridge.api import translate_text
from rsl_bridge.sema import builtins as B

CASES = 160


def test_the_generator_reaches_most_of_the_table() -> None:
    names = {s.name for s in SIGNATURES}
    assert len(names) >= 40, sorted(names)
    assert {"noise", "mix", "smoothstep", "reflect", "pow", "clamp"} <= names
    assert names <= set(B.all_names())


@settings(max_examples=40, database=None, derandomize=True, deadline=None)
@given(st.lists(cases(), min_size=CASES_PER_SHADER, max_size=CASES_PER_SHADER))
def test_generated_programs_pass_the_checker(batch) -> None:
    tr = translate_text(shader_text(batch), "gen.sl")
    assert tr.ok, [f"{d.code}: {d.message}" for d in tr.diagnostics]


@pytest.fixture(scope="module")
def points():
    from rsl_bridge.scenes import shade_points

    return shade_points("plane", SIZE, SIZE)


@pytest.mark.bpy
@pytest.mark.slow
@pytest.mark.skipif(importlib.util.find_spec("bpy") is None, reason="needs the bpy module")
def test_generated_programs_compile_and_agree_with_the_reference(points) -> None:
    seen: list[str] = []

    @settings(max_examples=CASES // CASES_PER_SHADER, database=None, derandomize=True,
              deadline=None, phases=["generate"], suppress_health_check=list(HealthCheck))
    @given(st.lists(cases(), min_size=CASES_PER_SHADER, max_size=CASES_PER_SHADER))
    def one(batch) -> None:
        with tempfile.TemporaryDirectory() as tmp:
            status, verdicts = run_batch(batch, Path(tmp), points)
        assert status == "ok", f"{status}:\n{shader_text(batch)}"
        bad = [v for v in verdicts if not v.agrees]
        assert not bad, [(v.expr, v.bad_fraction, v.worst) for v in bad]
        seen.extend(expr for _ty, expr in batch)

    one()
    assert len(seen) == CASES
