"""Generated RSL programs: random well-typed expressions over the builtin table's
signatures, packed into probe shaders that Cycles and the reference evaluator both run.

The generator (Hypothesis strategies) draws, for each case, an expression of a random
type built from the table's pure, deterministic signatures that both back ends implement
(``osl/builtins.py``, ``reference/builtins_np.py``: no lights, derivatives, strings,
outputs or textures), the four arithmetic operators, unary minus, literals and the
globals ``s``, ``t``, ``P``, ``normalize(N)`` and ``I``. ``CASES_PER_SHADER`` cases share
one shader, each in its own horizontal band of the ``plane`` scene (as the agreement
probes do), so one render judges several cases.

Each case's value is written as ``color(min(abs(v), 1e4))`` per channel: negative light
does not reach the picture in every case (docs/numerics.md), and float32 overflows where
float64 does not.

The judging rule (:func:`judge`): a case disagrees when more than ``EDGE_FRACTION`` of its
pixels' channels are off by more than ``TOLERANCE`` relative (``|d| / max(1, |ref|)``).
Isolated pixels (a threshold of floor/step/mod/cellnoise falling on the other side of a
float32 value) are allowed up to that fraction; a wrong translation is off almost
everywhere.

``python tests/genprog.py --cases N --seed S`` runs N cases outside pytest and prints the
counts (cases, E4003 found, disagreements found); ``make fuzz-programs`` calls it.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from hypothesis import strategies as st

from rsl_bridge.osl.builtins import OSL
from rsl_bridge.reference.builtins_np import REFERENCE
from rsl_bridge.sema import builtins as B

TYPES = ("float", "color", "point", "vector")
CASES_PER_SHADER = 8
SIZE = 128  # the plane scene at 128 px: 72 x 72 shaded pixels, 9 rows a band
TOLERANCE = 2e-3
EDGE_FRACTION = 0.03
#: never generated: a CPU-dependent result at some inputs (docs/cycles.md), or a float
#: that is really an integer selector of an overload family best probed by hand
EXCLUDED = frozenset({"depth", "spline"})
_LEAVES = {"float": ("s", "t", "0.5", "2", "-1.25", "0.1"),
           "point": ("P", "point(s, t, 0.5)"),
           "vector": ("normalize(N)", "I", "vector(t, -s, 1)"),
           "color": ("color(s, t, 0.25)", "Cs")}


def usable(sig: B.Signature) -> bool:
    """Whether the generator may call ``sig``: pure, of plain value types, and done by
    both back ends without conditions."""
    osl, ref = OSL[sig.name], REFERENCE[sig.name]
    simple = all(not p.output and p.type.array is None and p.type.base in (*TYPES, "normal")
                 for p in sig.params)
    return (simple and sig.pure and not sig.reads and not sig.needs_derivs
            and not sig.needs_lights and sig.contexts is None and sig.only_in is None
            and not sig.channel and sig.variadic in (None, "repeat")
            and sig.ret.base in (*TYPES, "normal") and sig.ret.array is None
            and osl.how in ("native", "helper", "emit") and ref.kernel is not None
            and ref.limit is None and sig.name not in EXCLUDED)


SIGNATURES = [s for s in B.BUILTINS if usable(s)]


def _base(t: str) -> str:
    return "vector" if t == "normal" else t


def expressions(ty: str, depth: int) -> st.SearchStrategy[str]:
    """RSL text of an expression of type ``ty``."""
    leaves = st.sampled_from(_LEAVES[ty])
    if depth <= 0:
        return leaves
    sigs = [s for s in SIGNATURES if _base(s.ret.base) == ty]
    options = [leaves, _binary(ty, depth), _unary(ty, depth)]
    if sigs:
        options.append(st.sampled_from(sigs).flatmap(lambda s: _call(s, depth)))
    if ty != "float":  # a float promoted to the triple
        options.append(expressions("float", depth - 1).map(lambda e: f"{ty}({e})"))
    return st.one_of(options)


def _call(sig: B.Signature, depth: int) -> st.SearchStrategy[str]:
    args = [expressions(_base(p.type.base), depth - 1) for p in sig.params]
    return st.tuples(*args).map(lambda a: f"{sig.name}({', '.join(a)})")


def _binary(ty: str, depth: int) -> st.SearchStrategy[str]:
    sub = expressions(ty, depth - 1)
    right = st.one_of(sub, expressions("float", depth - 1)) if ty != "float" else sub
    return st.tuples(sub, st.sampled_from("+-*/"), right).map(
        lambda t: f"({t[0]} {t[1]} {t[2]})")


def _unary(ty: str, depth: int) -> st.SearchStrategy[str]:
    return expressions(ty, depth - 1).map(lambda e: f"(-{e})")


@st.composite
def cases(draw) -> tuple[str, str]:
    ty = draw(st.sampled_from(TYPES))
    return ty, draw(expressions(ty, draw(st.integers(1, 3))))


def shader_text(batch: list[tuple[str, str]], name: str = "gen") -> str:
    """One probe shader: case i in band i of t."""
    k = len(batch)
    lines = [f"surface {name}()", "{", f"    float band = floor(t * {k});", "    color c = 0;"]
    for i, (ty, expr) in enumerate(batch):
        lines.append(f"    {'if' if i == 0 else '} else if'} (band == {i}) {{")
        lines.append(f"        {ty} v = {expr};")
        if ty == "float":
            lines.append("        c = color(v);")
        elif ty == "color":
            lines.append("        c = v;")
        else:
            lines.append("        c = color(xcomp(v), ycomp(v), zcomp(v));")
    lines += ["    }",
              "    Ci = color(min(abs(comp(c, 0)), 1e4), min(abs(comp(c, 1)), 1e4),",
              "               min(abs(comp(c, 2)), 1e4));", "    Oi = 1;", "}"]
    return "\n".join(lines) + "\n"


@dataclass
class Verdict:
    case: int
    expr: str
    bad_fraction: float
    worst: float

    @property
    def agrees(self) -> bool:
        return self.bad_fraction <= EDGE_FRACTION


def judge(cycles: np.ndarray, reference: np.ndarray, t: np.ndarray, hit: np.ndarray,
          batch: list[tuple[str, str]]) -> list[Verdict]:
    """Each case of ``batch`` judged on its band (see the module docstring)."""
    k = len(batch)
    f = t * k
    out = []
    for i, (_ty, expr) in enumerate(batch):
        m = hit & (np.floor(f) == i) & (np.abs(f - np.round(f)) > 1e-3)  # not on an edge
        cyc, ref = cycles[m], reference[m]
        err = np.abs(cyc - ref) / np.maximum(1.0, np.abs(ref))
        finite = np.isfinite(cyc).all() and np.isfinite(ref).all()
        bad = float(np.mean(err > TOLERANCE)) if finite else 1.0
        out.append(Verdict(i, expr, bad, float(err.max()) if finite else math.inf))
    return out


def run_batch(batch: list[tuple[str, str]], work: Path, points: dict) -> tuple[str, list]:
    """(status, verdicts): status "ok", "E4003" (Cycles rejected our OSL) or another
    translation failure's code."""
    from rsl_bridge.blender.client import RenderError
    from rsl_bridge.compare import compare
    from rsl_bridge.diagnostics import CompileError

    src = work / "gen.sl"
    src.write_text(shader_text(batch), encoding="utf-8")
    try:
        cmp = compare(src, "plane", "exact", 1, SIZE, out_dir=work)
    except CompileError as exc:
        return ",".join(sorted({d.code for d in exc.diagnostics})) or "error", []
    except RenderError as exc:  # Cycles' compiler rejected the OSL: our bug
        return ("E4003" if "compil" in str(exc) else "render"), []
    return "ok", judge(cmp.cycles, cmp.reference, points["t"], points["hit"], batch)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cases", type=int, default=400)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--report", type=Path, help="write the counts and failures as JSON")
    args = p.parse_args(argv)
    from hypothesis import HealthCheck, given, settings

    from rsl_bridge.scenes import shade_points

    points = shade_points("plane", SIZE, SIZE)
    counts = {"cases": 0, "E4003": 0, "other_errors": 0, "disagreements": 0}
    failures: list[dict] = []
    started = time.time()
    batches = max(1, args.cases // CASES_PER_SHADER)

    @settings(max_examples=batches, database=None, deadline=None, derandomize=False,
              suppress_health_check=list(HealthCheck), phases=["generate"])
    @given(st.lists(cases(), min_size=CASES_PER_SHADER, max_size=CASES_PER_SHADER))
    def one(batch: list[tuple[str, str]]) -> None:
        with tempfile.TemporaryDirectory() as tmp:
            status, verdicts = run_batch(batch, Path(tmp), points)
        counts["cases"] += len(batch)
        if status == "E4003":
            counts["E4003"] += len(batch)
            failures.append({"status": status, "shader": shader_text(batch)})
        elif status != "ok":
            counts["other_errors"] += len(batch)
            failures.append({"status": status, "shader": shader_text(batch)})
        for v in verdicts:
            if not v.agrees:
                counts["disagreements"] += 1
                failures.append({"status": "disagrees", "expr": v.expr,
                                 "bad_fraction": v.bad_fraction, "worst": v.worst})
        done = counts["cases"]
        print(f"\r{done}/{batches * CASES_PER_SHADER} cases, {counts['E4003']} E4003, "
              f"{counts['disagreements']} disagreements, {time.time() - started:.0f} s",
              end="", file=sys.stderr, flush=True)

    import random

    random.seed(args.seed)
    one()
    print(file=sys.stderr)
    counts["seconds"] = round(time.time() - started, 1)
    print(json.dumps(counts))
    if args.report:
        args.report.write_text(json.dumps({"counts": counts, "failures": failures}, indent=1))
    return 0 if not (counts["E4003"] or counts["disagreements"]) else 1


if __name__ == "__main__":
    sys.exit(main())
