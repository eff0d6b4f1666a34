"""Where a translation's time goes (issue 16): the CPU time of each step of
``api.translate_file`` (the front end, lowering, the IR analyses after it, the rig steps,
the OSL writer), median over the test shaders (tests/seed, tests/shaders, tests/compat),
for this checkout and, in the same run, another one (``--before DIR``: a checkout or an
unpacked ``git archive`` of the revision to compare with), the two taking turns.

Each step is timed with ``time.process_time`` around the function ``api`` calls (the
wrapper's own cost, well under a microsecond a call, is in both columns); per shader the
median of ``--repeat`` translations, then the median over the shaders of each step and
of "lowering + analyses" (``lower_front``, ``with_atmosphere``, ``named_spaces``)
together. Also the Python calls per lowering (cProfile: a count the machine's load does
not move), each checked program lowered ``--repeat`` times.

    python bench/translate_phases.py [--before DIR] [--rounds N] [--repeat N]
    # prints the table and writes it to bench/results/translate_phases.md

Compare the two checkouts within one run: absolute times move with the load (printed).
"""

from __future__ import annotations

import json
from pathlib import Path

from ab import arguments, child_json, rounds  # (bench/ab.py: this folder is on the path)

ROOT = Path(__file__).resolve().parents[1]
STEPS = ("front_end", "lower_front", "with_atmosphere", "named_spaces",
         "with_rig_coshaders", "load_rig", "light_shaders", "write_osl")
IR_PART = ("lower_front", "with_atmosphere", "named_spaces")

CHILD = r"""
import cProfile, json, pstats, statistics, sys, time
from pathlib import Path
import rsl_bridge.api as api
from rsl_bridge.diagnostics import Reporter
from rsl_bridge.pipeline import front_end, lower_front, read_source, with_rig_coshaders
steps, repeat, ir = json.loads(sys.argv[1]), int(sys.argv[2]), json.loads(sys.argv[3])
spent = dict.fromkeys(steps, 0.0)
def timed(name, fn):
    def run(*a, **k):
        t = time.process_time()
        try:
            return fn(*a, **k)
        finally:
            spent[name] += time.process_time() - t
    return run
for name in steps:
    setattr(api, name, timed(name, getattr(api, name)))
paths = [p for d in ("tests/seed", "tests/shaders", "tests/compat")
         for p in sorted(Path(d).glob("*.sl"))]
paths = [p for p in paths if api.translate_file(p).ok]
per = {name: [] for name in (*steps, "total", "ir")}
for p in paths:
    runs = []
    for _ in range(repeat):
        for name in steps:
            spent[name] = 0.0
        t = time.process_time()
        api.translate_file(p)
        runs.append({**spent, "total": time.process_time() - t})
    for name in (*steps, "total"):
        per[name].append(statistics.median(r[name] for r in runs) * 1e3)
    per["ir"].append(statistics.median(sum(r[s] for s in ir) for r in runs) * 1e3)
fronts = []
for p in paths:
    rep = Reporter()
    options = with_rig_coshaders(api.Options(), None)
    fronts.append(front_end(read_source(p, rep), options, rep))
prof = cProfile.Profile()
prof.enable()
for fe in fronts:
    for _ in range(repeat):
        lower_front(fe, Reporter())
prof.disable()
calls = pstats.Stats(prof).total_calls / (len(fronts) * repeat)
print(json.dumps({"ms": {k: statistics.median(v) for k, v in per.items()},
                  "calls": calls, "shaders": len(paths)}))
"""


def main() -> None:
    args, trees = arguments(__doc__, rounds=2, repeat=9)
    got = rounds(trees, args.rounds, lambda tree: child_json(
        CHILD, tree, json.dumps(STEPS), str(args.repeat), json.dumps(IR_PART)))
    best = {t: {k: min(r["ms"][k] for r in rs) for k in rs[0]["ms"]} for t, rs in got.items()}
    lines = [f"load average {open('/proc/loadavg').read().split()[:3]}, "
             f"{got[ROOT][0]['shaders']} shaders, CPU ms (median over the shaders; the "
             f"fastest of {args.rounds} rounds)", ""]
    names = ["ir", *STEPS, "total"]
    label = {"ir": "lowering + analyses", "total": "whole translation"}
    head = "| step | " + " | ".join(str(t) for t in trees) + (" | after/before |" if
                                                              len(trees) == 2 else " |")
    lines += [head, "|---" * (len(trees) + 1 + (len(trees) == 2)) + "|"]
    for name in names:
        cells = [f"{best[t][name]:.4f}" for t in trees]
        if len(trees) == 2:
            before = best[trees[0]][name]
            cells.append(f"{best[ROOT][name] / before:.2f}" if before > 0 else "-")
        lines.append(f"| {label.get(name, name)} | " + " | ".join(cells) + " |")
    calls = [got[t][0]["calls"] for t in trees]
    lines += ["", "Python calls per lowering: " + ", ".join(f"{c:.0f}" for c in calls) +
              (f" (after/before {calls[1] / calls[0]:.2f})" if len(calls) == 2 else "")]
    text = "# Translation steps (bench/translate_phases.py)\n\n" + "\n".join(lines) + "\n"
    print(text)
    out = ROOT / "bench" / "results" / "translate_phases.md"
    out.write_text(text, encoding="utf-8")


if __name__ == "__main__":
    main()
