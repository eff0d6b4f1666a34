"""Translation speed (issue 16): how long translating takes next to Cycles' own OSL
compile of the result, how fast ``rsl2osl`` starts, and how long the add-on's reload of a
changed shader takes, for this checkout ("after") and, in the same run, for an older
revision ("before", default: where this branch left main).

- ratios: in one bpy process per checkout and round, ``api.translate_file`` (median of
  5, after a first untimed call) against ``_cycles.osl_compile`` of its output (median
  of 5), for every test shader (tests/seed, tests/shaders, tests/compat); the checkouts
  take turns for ``--ratio-rounds`` rounds, and per shader each time is its fastest
  round's; the median ratio, of wall times and of CPU times (``time.process_time``, less
  moved by other work on the machine);
- cold start: ``rsl2osl tests/seed/plastic.sl -o OUT`` as the console script runs it,
  wall time, median of 10 (and the median CPU time of the process, user + system), the
  two checkouts taking turns; bytecode compiled (as an
  installed package has it), the built-in definitions cache warm (its own folder per
  checkout), empty (a fresh folder each run) and off; ``python -c pass`` for scale;
- reload: in one bpy process per checkout, each seed shader imported into its own
  material of sample_blends/plane.blend, then its file changed and
  ``bpy.ops.rsl_bridge.reload_shader`` run (translate + compile + socket update) followed
  by a depsgraph update; median of 5.

    python bench/translate_speed.py [--before REV|none] [--rounds N] [--ratio-rounds N]
    # writes bench/results/translate_speed.json and .md

Absolute times depend on the machine's load (the load average is recorded); compare the
two checkouts within one run.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "bench" / "results"
SEED = "tests/seed"
SHADER_DIRS = ("tests/seed", "tests/shaders", "tests/compat")
CLI = "import sys; from rsl_bridge.cli import rsl2osl_main; sys.exit(rsl2osl_main())"
TARGETS = {"ratio_median": 0.10, "cold_start_s": 0.1, "reload_ms": 100.0}


# ----------------------------------------------------------------- child: translate / compile


def child_ratios(tree: Path) -> dict:
    import _cycles  # noqa: F401  (bpy first)

    from rsl_bridge.api import translate_file

    rows = {}
    work = Path(tempfile.mkdtemp(prefix="rsl_bridge_tspeed_"))
    for folder in SHADER_DIRS:
        for path in sorted((tree / folder).glob("*.sl")):
            tr = translate_file(path)
            if not tr.ok:
                continue
            tt, tcpu = [], []
            for _ in range(5):
                t0, c0 = time.perf_counter(), time.process_time()
                translate_file(path)
                tt.append(time.perf_counter() - t0)
                tcpu.append(time.process_time() - c0)
            src = work / f"{path.stem}.osl"
            src.write_text(tr.osl, encoding="utf-8")
            ct, ccpu = [], []
            for _ in range(5):
                t0, c0 = time.perf_counter(), time.process_time()
                ok = _cycles.osl_compile(str(src), str(src.with_suffix(".oso")))
                ct.append(time.perf_counter() - t0)
                ccpu.append(time.process_time() - c0)
            if not ok:
                continue
            rows[f"{folder}/{path.name}"] = {
                "translate_ms": statistics.median(tt) * 1e3,
                "compile_ms": statistics.median(ct) * 1e3,
                "translate_cpu_ms": statistics.median(tcpu) * 1e3,
                "compile_cpu_ms": statistics.median(ccpu) * 1e3}
    return rows


def best_rows(rounds: list[dict]) -> dict:
    """Per shader, the fastest round's median of each time (a burst of other work on the
    machine slows one round, not all) and the ratios of those."""
    rows = {}
    for name in rounds[0]:
        got = [r[name] for r in rounds if name in r]
        best = {k: min(g[k] for g in got) for k in got[0]}
        rows[name] = {"translate_ms": round(best["translate_ms"], 3),
                      "compile_ms": round(best["compile_ms"], 3),
                      "ratio": round(best["translate_ms"] / best["compile_ms"], 3),
                      "ratio_cpu": round(best["translate_cpu_ms"] / best["compile_cpu_ms"], 3)}
    return rows


# ----------------------------------------------------------------- child: add-on reload


def child_reload(tree: Path) -> dict:
    import bpy

    import rsl_bridge

    rsl_bridge.register()
    bpy.ops.wm.open_mainfile(filepath=str(tree / "sample_blends" / "plane.blend"))
    scene = bpy.context.scene
    plane = scene.objects["plane"]
    for obj in scene.objects:
        obj.select_set(obj == plane)
    bpy.context.view_layer.objects.active = plane
    work = Path(tempfile.mkdtemp(prefix="rsl_bridge_reload_"))
    rows = {}
    for path in sorted((tree / SEED).glob("*.sl")):
        src = work / path.name
        src.write_text(path.read_text(encoding="utf-8"), encoding="utf-8")
        before = set(bpy.data.materials)
        if "FINISHED" not in bpy.ops.rsl_bridge.import_shader(filepath=str(src), target="NEW"):
            continue
        mat = next(m for m in bpy.data.materials if m not in before)
        node = next(n for n in mat.node_tree.nodes if n.bl_idname == "ShaderNodeScript")
        times = []
        for i in range(5):
            with open(src, "a", encoding="utf-8") as fh:
                fh.write(f"\n// edited {i}\n")  # a changed file, as an editor saves it
            t0 = time.perf_counter()
            res = bpy.ops.rsl_bridge.reload_shader(material=mat.name, node=node.name)
            bpy.context.evaluated_depsgraph_get().update()
            times.append(time.perf_counter() - t0)
            assert "FINISHED" in res, res
        rows[path.name] = {"reload_ms": round(statistics.median(times) * 1e3, 2),
                           "runs_ms": [round(t * 1e3, 2) for t in times]}
    return rows


def run_child(kind: str, tree: Path) -> dict:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    proc = subprocess.run([sys.executable, str(Path(__file__).resolve()), f"--child-{kind}",
                           str(tree)], env=env, capture_output=True, text=True, timeout=1800)
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    if proc.returncode != 0 or not lines:
        raise RuntimeError(f"{kind} child for {tree} failed:\n{proc.stderr[-3000:]}")
    return json.loads(lines[-1])


# ----------------------------------------------------------------- cold start


_CPU: dict[str, list[float]] = {}  # label -> the children's CPU times (user + system)


def _wall(cmd: list[str], env: dict, cwd: Path, label: str = "") -> float:
    """Wall time of running ``cmd``; its CPU time (less moved by the machine's load) is
    appended to ``_CPU[label]``."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, env=env, cwd=cwd, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)
    err = proc.stderr.read()
    _, status, usage = os.wait4(proc.pid, 0)
    dt = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    proc.stderr.close()
    if proc.returncode != 0:
        raise RuntimeError(f"{cmd} failed: {err[-2000:].decode(errors='replace')}")
    _CPU.setdefault(label, []).append(usage.ru_utime + usage.ru_stime)
    return dt


def cold_start(trees: dict[str, Path], rounds: int, work: Path) -> dict:
    """Median wall times of rsl2osl on plastic, the checkouts taking turns each round."""
    variants = []
    for label, tree in trees.items():
        env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
        env["PYTHONPATH"] = str(tree)
        cache = work / f"cache_{label}"
        variants.append((f"{label}", tree, {**env, "RSL_BRIDGE_CACHE": str(cache)}, None))
        variants.append((f"{label}_cache_off", tree, {**env, "RSL_BRIDGE_CACHE": "off"}, None))
        variants.append((f"{label}_cache_empty", tree, env, work / f"fresh_{label}"))
    times: dict[str, list[float]] = {v[0]: [] for v in variants}
    times["python_pass"] = []
    for _label, tree, env, _ in variants:  # bytecode and the warm cache written once
        _wall([sys.executable, "-c", CLI, f"{SEED}/plastic.sl", "-o", str(work / "x.osl")],
              {**env, "RSL_BRIDGE_CACHE": env.get("RSL_BRIDGE_CACHE", "off")}, tree)
    for r in range(rounds):
        times["python_pass"].append(_wall([sys.executable, "-c", "pass"], dict(os.environ),
                                          ROOT, "python_pass"))
        for label, tree, env, fresh in variants:
            if fresh is not None:
                env = {**env, "RSL_BRIDGE_CACHE": str(fresh / str(r))}
            cmd = [sys.executable, "-c", CLI, f"{SEED}/plastic.sl", "-o", str(work / "x.osl")]
            times[label].append(_wall(cmd, env, tree, label))
    return {k: {"median_s": round(statistics.median(v), 4), "min_s": round(min(v), 4),
                "cpu_median_s": round(statistics.median(_CPU[k][-len(v):]), 4),
                "runs_s": [round(x, 4) for x in v]} for k, v in times.items()}


# ----------------------------------------------------------------- driver


def extract(rev: str, dest: Path) -> Path:
    """The files of git revision ``rev`` in ``dest`` (git archive)."""
    dest.mkdir(parents=True)
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", "--format=tar", rev],
                             capture_output=True, check=True).stdout
    tar = dest.with_suffix(".tar")
    tar.write_bytes(archive)
    with tarfile.open(tar) as tf:
        tf.extractall(dest, filter="data")
    tar.unlink()
    return dest


def _git(*args: str) -> str:
    proc = subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True)
    return proc.stdout.strip() if proc.returncode == 0 else ""


def default_before() -> str | None:
    """Where this branch left main; None on main itself (or without git)."""
    base = _git("merge-base", "HEAD", "main")
    return base if base and base != _git("rev-parse", "HEAD") else None


def summarise(ratios: dict, reload: dict) -> dict:
    r = [row["ratio"] for row in ratios.values()]
    seed = [row["ratio"] for k, row in ratios.items() if k.startswith(SEED)]
    ms = [row["reload_ms"] for row in reload.values()]
    cpu = [row["ratio_cpu"] for row in ratios.values()]
    return {"ratio_median": round(statistics.median(r), 3), "ratio_min": min(r),
            "ratio_cpu_median": round(statistics.median(cpu), 3),
            "ratio_max": max(r), "ratio_median_seed": round(statistics.median(seed), 3),
            "translate_ms_median": round(statistics.median(
                [row["translate_ms"] for row in ratios.values()]), 3),
            "compile_ms_median": round(statistics.median(
                [row["compile_ms"] for row in ratios.values()]), 3),
            "shaders": len(r), "reload_ms_median": round(statistics.median(ms), 2),
            "reload_ms_max": max(ms)}


def _cold(row: dict) -> str:
    cpu = f", CPU {row['cpu_median_s']}" if "cpu_median_s" in row else ""
    return f"{row['median_s']} ({row['min_s']}{cpu})"


def markdown(result: dict) -> str:
    labels = list(result["checkouts"])
    lines = [f"# Translation speed (issue 16)\n\nOne run, {result['when']}, load average "
             f"{result['load_average_before']} before and {result['load_average_after']} "
             f"after; {result['machine']}. Checkouts: "
             + ", ".join(f"{k} = {v}" for k, v in result["checkouts"].items())
             + f". Translate and compile times: per shader the fastest of "
             f"{result.get('ratio_rounds', 1)} rounds (the checkouts taking turns).\n",
             "| measure | target | " + " | ".join(labels) + " |",
             "|---|---|" + "---|" * len(labels)]
    rows = [("translate / compile, median over the test shaders", "<= 0.10",
             lambda s, c: s["ratio_median"]),
            ("... in CPU time (process_time), median", "<= 0.10",
             lambda s, c: s["ratio_cpu_median"]),
            ("translate / compile, range", "",
             lambda s, c: f"{s['ratio_min']}-{s['ratio_max']}"),
            ("translate ms, median", "", lambda s, c: s["translate_ms_median"]),
            ("OSL compile ms, median", "", lambda s, c: s["compile_ms_median"]),
            ("rsl2osl plastic cold start s, median (min, CPU median), cache warm", "<= 0.1",
             lambda s, c: _cold(c[""])),
            ("... cache off", "", lambda s, c: _cold(c["_cache_off"])),
            ("... cache empty (first run)", "", lambda s, c: _cold(c["_cache_empty"])),
            ("add-on reload ms, median over the seed shaders", "< 100",
             lambda s, c: s["reload_ms_median"]),
            ("add-on reload ms, worst seed shader", "< 100", lambda s, c: s["reload_ms_max"])]
    for name, target, fn in rows:
        cells = []
        for label in labels:
            cold = {k.removeprefix(label): v for k, v in result["cold_start"].items()
                    if k.startswith(label)}
            cells.append(str(fn(result["summary"][label], cold)))
        lines.append(f"| {name} | {target} | " + " | ".join(cells) + " |")
    lines.append(f"\n`python -c pass`: {_cold(result['cold_start']['python_pass'])} s.\n")
    lines.append("| shader | " + " | ".join(f"{lb} translate ms | compile ms | ratio"
                                            for lb in labels) + " |")
    lines.append("|---|" + "---|---|---|" * len(labels))
    for name in result["ratios"][labels[-1]]:
        cells = []
        for lb in labels:
            row = result["ratios"][lb].get(name, {})
            cells += [str(row.get(k, "")) for k in ("translate_ms", "compile_ms", "ratio")]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    lines.append("\n| seed shader | " + " | ".join(f"{lb} reload ms" for lb in labels) + " |")
    lines.append("|---|" + "---|" * len(labels))
    for name in result["reload"][labels[-1]]:
        lines.append(f"| {name} | " + " | ".join(
            str(result["reload"][lb].get(name, {}).get("reload_ms", "")) for lb in labels) + " |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--before", default=None, help="git revision to compare with "
                    "(default: merge-base of HEAD and main unless that is HEAD; 'none' for "
                    "no comparison)")
    ap.add_argument("--rounds", type=int, default=10)
    ap.add_argument("--ratio-rounds", type=int, default=3,
                    help="rounds of the translate/compile children, the checkouts taking "
                    "turns; per shader the fastest round counts (default 3)")
    args = ap.parse_args(argv)
    rev = default_before() if args.before is None else args.before
    load0 = os.getloadavg()
    with tempfile.TemporaryDirectory(prefix="rsl_bridge_tspeed_") as tmp:
        work = Path(tmp)
        trees = {}
        if rev and rev != "none":
            try:
                trees["before"] = extract(rev, work / "before")
            except (OSError, subprocess.CalledProcessError, tarfile.TarError) as exc:
                print(f"no 'before' checkout ({rev}): {exc}", file=sys.stderr)
        trees["after"] = ROOT
        cold = cold_start(trees, args.rounds, work)
        rounds: dict[str, list[dict]] = {k: [] for k in trees}
        for _ in range(args.ratio_rounds):  # the checkouts taking turns
            for k, t in trees.items():
                rounds[k].append(run_child("ratios", t))
        ratios = {k: best_rows(rs) for k, rs in rounds.items()}
        reload = {k: run_child("reload", t) for k, t in trees.items()}
    head = _git("rev-parse", "--short", "HEAD") or "this checkout"
    dirty = _git("status", "--porcelain", "--untracked-files=no", "--", ".",
                 ":!bench/results")
    result = {
        "benchmark": "translate_speed", "python": platform.python_version(),
        "when": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "machine": f"{os.cpu_count()} CPUs, {platform.machine()}",
        "load_average_before": [round(x, 2) for x in load0],
        "load_average_after": [round(x, 2) for x in os.getloadavg()],
        "checkouts": {**({"before": rev[:10]} if "before" in trees else {}),
                      "after": head + (" (with uncommitted changes)" if dirty else "")},
        "targets": TARGETS, "ratio_rounds": args.ratio_rounds,
        "summary": {k: summarise(ratios[k], reload[k]) for k in trees},
        "cold_start": cold, "ratios": ratios, "reload": reload,
    }
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "translate_speed.json").write_text(json.dumps(result, indent=2) + "\n")
    (OUT / "translate_speed.md").write_text(markdown(result))
    return {"summary": result["summary"],
            "cold_start_s": {k: v["median_s"] for k, v in cold.items()}}


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1].startswith("--child-"):
        tree = Path(sys.argv[2])
        sys.path.insert(0, str(tree))
        import bpy  # noqa: F401  (the child measures inside a bpy process)

        fn = {"--child-ratios": child_ratios, "--child-reload": child_reload}[sys.argv[1]]
        print(json.dumps(fn(tree)))
    else:
        print(json.dumps(main()))
