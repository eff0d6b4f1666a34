"""A small run of the mutation fuzzer (rsl_bridge.fuzz; ``make fuzz`` is the big one): no
exit 3, hang, dead worker, traceback, flood or partial output file, and every exit-0 output
compiles with Cycles' compiler."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

from rsl_bridge import fuzz

needs_bpy = pytest.mark.skipif(importlib.util.find_spec("bpy") is None,
                               reason="bpy is not installed in this Python")


def test_cases_follow_from_the_seed_and_mutate() -> None:
    corpus = fuzz.load_corpus(list(fuzz.DEFAULT_CORPUS))
    assert len(corpus) >= 20
    first = list(fuzz.cases(7, 50, corpus))
    assert first == list(fuzz.cases(7, 50, corpus))
    assert first != list(fuzz.cases(8, 50, corpus))
    assert sum(data not in corpus for _, _, data, _ in first) >= 45
    assert {mode for _, mode, _, _ in first} == {"exact", "physical"}
    rigs = [rig for *_, rig in fuzz.cases(7, 200, corpus) if rig is not None]
    assert 5 <= len(rigs) <= 40
    assert sum(rig != fuzz.RIG_TOML for rig in rigs) >= 0.7 * len(rigs)


@needs_bpy
def test_compile_many_tells_good_from_bad(tmp_path: Path) -> None:
    good, bad = tmp_path / "good.osl", tmp_path / "bad.osl"
    good.write_text("shader good(output color c = 0) { c = color(1); }\n")
    bad.write_text("shader bad(output color c = 0) { c = undeclared; }\n")
    assert fuzz.compile_many([good, bad]) == {good: True, bad: False}


@needs_bpy
def test_a_small_fuzz_run_is_clean(tmp_path: Path) -> None:
    counts = fuzz.run(300, seed=2, out=tmp_path / "fuzz", jobs=2, time_limit=30.0)
    summary = json.loads((tmp_path / "fuzz" / "summary.json").read_text())
    assert summary["cases"] == counts.cases == 300
    assert counts.exit0 + counts.exit1 + counts.exit2 == 300
    assert counts.exit0 > 20 and counts.compiled == counts.distinct_osl > 20
    problems = {k: v for k, v in summary.items() if k in (
        "exit3", "hangs", "died", "out_of_memory", "tracebacks", "floods", "partial", "e4003",
        "compiler_crashes") and v}
    saved = sorted(p.name for p in (tmp_path / "fuzz").rglob("*.sl") if p.parent.name != "osl")
    assert not problems, (problems, saved)


def test_cases_over_the_time_limit_count_as_hangs(tmp_path: Path) -> None:
    """Half a millisecond per case is less than any translation takes: each worker is
    killed and replaced, and the case is saved."""
    counts = fuzz.run(6, seed=5, out=tmp_path / "f", jobs=2, time_limit=0.0005,
                      compile_=False)
    assert counts.cases == 6 and counts.hangs >= 4
    assert counts.hangs + counts.exit0 + counts.exit1 == 6
    assert len(list((tmp_path / "f" / "cases" / "hang").glob("*.sl"))) == counts.hangs


def test_cases_over_the_memory_limit_are_counted(tmp_path: Path) -> None:
    """A 4 MB shader of 800,000 lines needs far more than the 1 MiB a worker gets here."""
    corpus = tmp_path / "corpus"
    corpus.mkdir()
    (corpus / "big.sl").write_text("// x\n" * 800_000 + "surface a() { Ci = 1; }\n")
    counts = fuzz.run(4, seed=5, out=tmp_path / "f", jobs=1, megabytes=1, compile_=False,
                      corpus_dirs=[corpus])
    assert counts.cases == 4 and counts.out_of_memory + counts.died >= 2
    assert counts.out_of_memory + counts.died + counts.exit0 + counts.exit1 == 4
    assert counts.exit3 == 0 and not counts.clean
    saved = sorted((tmp_path / "f" / "cases" / "memory").glob("*.txt"))
    assert len(saved) == counts.out_of_memory
    assert all(p.read_text().endswith("\nMemoryError\n") for p in saved)
