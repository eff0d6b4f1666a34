"""``make bench``: run every benchmark in this folder and record its results in
bench/results/ (one JSON file each). Benchmarks measure; tests assert behaviour."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
BENCHMARKS = ["parse_speed.py", "reference_speed.py", "model_only.py", "occlusion.py",
              "speed_accuracy.py", "batch.py",  # occlusion.py's rows go on the plots
              "volume_physical.py", "trade.py", "translate_speed.py", "shading_cost.py"]


def main() -> int:
    failed = []
    for name in BENCHMARKS:
        script = HERE / name
        if not script.exists():
            print(f"[bench] {name}: not written yet, skipped")
            continue
        print(f"[bench] {name} ...", flush=True)
        t0 = time.perf_counter()
        proc = subprocess.run([sys.executable, str(script)], text=True, capture_output=True)
        dt = time.perf_counter() - t0
        if proc.returncode != 0:
            failed.append(name)
            print(proc.stdout[-2000:], proc.stderr[-4000:], sep="\n")
            print(f"[bench] {name}: FAILED after {dt:.1f} s")
            continue
        last = proc.stdout.strip().splitlines()[-1] if proc.stdout.strip() else "{}"
        try:
            summary = json.loads(last)
        except json.JSONDecodeError:
            summary = last
        print(f"[bench] {name}: {dt:.1f} s  {summary}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
