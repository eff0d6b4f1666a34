"""The semantic checker's own CPU time (issue 16): ``sema.typecheck.check`` alone, per
test shader (tests/seed, tests/shaders, tests/compat: those that translate), for this
checkout and, in the same run, another one (``--before DIR``: a checkout or an unpacked
``git archive``), the two taking turns, with the Python calls per check (cProfile: a
count the machine's load does not move).

Each shader is preprocessed and parsed ``--repeat`` times first (a check annotates the
tree it is given, so each check gets a fresh one), then each tree is checked once with
``time.process_time_ns`` around ``check`` and the cyclic collector paused (as
``pipeline.front_end`` runs it); per shader the median, then the median over the shaders;
the fastest of ``--rounds`` rounds. Nothing is kept from one check to the next but what
the checker keeps per process (built-in overload choices, the globals' tables).

    python bench/check_speed.py [--before DIR] [--rounds N] [--repeat N]
"""

from __future__ import annotations

from pathlib import Path

from ab import arguments, child_json, rounds  # (bench/ab.py: this folder is on the path)

ROOT = Path(__file__).resolve().parents[1]

CHILD = r"""
import cProfile, gc, json, pstats, statistics, sys, time
from pathlib import Path
import rsl_bridge.api as api
import rsl_bridge.pipeline as pl
from rsl_bridge.diagnostics import Reporter
from rsl_bridge.sema.typecheck import check
repeat = int(sys.argv[1])
paths = [p for d in ("tests/seed", "tests/shaders", "tests/compat")
         for p in sorted(Path(d).glob("*.sl"))]
paths = [p for p in paths if api.translate_file(p).ok]
opts = pl.with_rig_coshaders(api.Options(), None)
def trees(p):
    catalogue = pl.load_coshaders(opts, Reporter(), "getlights" in p.read_text())
    out = []
    for _ in range(repeat):
        rep = Reporter()
        out.append((pl.parse_front(pl.read_source(p, rep), opts, rep), rep, catalogue))
    return out
per = []
gc.disable()
for p in paths:
    spent = []
    for fe, rep, catalogue in trees(p):
        t = time.process_time_ns()
        check(fe.program, rep, catalogue)
        spent.append(time.process_time_ns() - t)
    per.append(statistics.median(spent) / 1e3)
gc.enable()
prof = cProfile.Profile()
for p in paths:
    fe, rep, catalogue = trees(p)[0]
    prof.enable()
    check(fe.program, rep, catalogue)
    prof.disable()
calls = pstats.Stats(prof).total_calls / len(paths)
print(json.dumps({"us": statistics.median(per), "calls": calls, "shaders": len(paths)}))
"""


def main() -> None:
    args, trees = arguments(__doc__, rounds=3, repeat=30)
    got = rounds(trees, args.rounds, lambda tree: child_json(CHILD, tree, str(args.repeat)))
    print(f"load average {open('/proc/loadavg').read().split()[:3]}, "
          f"{got[ROOT][0]['shaders']} shaders, check CPU us (median over the shaders, "
          f"the fastest of {args.rounds} rounds), Python calls per check")
    for tree in trees:
        best = min(r["us"] for r in got[tree])
        print(f"{tree}: {best:.1f} us, {got[tree][0]['calls']:.0f} calls")
    if len(trees) == 2:
        a, b = (min(r["us"] for r in got[t]) for t in trees)
        ca, cb = (got[t][0]["calls"] for t in trees)
        print(f"after/before: time {b / a:.3f}, calls {cb / ca:.3f}")


if __name__ == "__main__":
    main()
