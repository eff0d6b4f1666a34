"""Shared by the A/B benchmarks that time this checkout against another in one run
(check_speed.py, translate_phases.py): a child Python per checkout, the checkouts taking
turns round after round.

    args, trees = arguments(__doc__, rounds=2, repeat=9)  # --before DIR, --rounds, --repeat
    got = rounds(trees, args.rounds, lambda tree: child_json(CODE, tree, *more))
    # got[tree] = one child's JSON answer per round, in order
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from collections.abc import Callable, Sequence
from pathlib import Path


def child_json(code: str, tree: Path, *args: str) -> dict:
    """The last JSON line that ``python -c code args...`` prints, run in ``tree`` with
    ``tree`` first on the path; exits with the child's error text when it fails."""
    env = {**os.environ, "PYTHONPATH": str(tree)}
    proc = subprocess.run([sys.executable, "-c", code, *args], cwd=tree, env=env,
                          capture_output=True, text=True, check=False)
    if proc.returncode:
        sys.exit(proc.stderr[-3000:])
    return json.loads(proc.stdout.strip().splitlines()[-1])


def rounds(trees: Sequence[Path], n: int,
           measure: Callable[[Path], dict]) -> dict[Path, list[dict]]:
    """``measure(tree)`` for each tree in turn, ``n`` rounds: one answer per round."""
    got: dict[Path, list[dict]] = {t: [] for t in trees}
    for _ in range(n):
        for tree in trees:
            got[tree].append(measure(tree))
    return got


def arguments(doc: str, rounds: int, repeat: int) -> tuple[argparse.Namespace, list[Path]]:
    """The A/B benchmarks' options (``--before DIR``, ``--rounds``, ``--repeat``, with
    these defaults; ``doc``'s first paragraph as the description) and the checkouts to
    time: the other one first, then this one."""
    ap = argparse.ArgumentParser(description=doc.split("\n\n")[0])
    ap.add_argument("--before", type=Path, help="a checkout to compare with")
    ap.add_argument("--rounds", type=int, default=rounds)
    ap.add_argument("--repeat", type=int, default=repeat)
    args = ap.parse_args()
    root = Path(__file__).resolve().parents[1]
    return args, [t for t in (args.before, root) if t is not None]
