"""A mutation fuzzer for ``rsl2osl`` over the project's own test shaders.

    python -m rsl_bridge.fuzz --cases 100000 --jobs 2 --out fuzz_out     (``make fuzz``)

Contract
- Input: a corpus of RSL files (default: every ``.sl`` under ``tests/seed`` and
  ``tests/shaders``). Each case is one corpus file with 1 to 4 mutations: byte mutations
  (flip, insert, delete, duplicate a range, splice in a range of another file) and token
  mutations (delete, duplicate or swap tokens, insert or replace with a token from a
  hostile dictionary: huge numbers, deep brackets, directives, keywords, built-in names),
  or shape-keeping ones (a number, name or operator for another, a line deleted, doubled
  or moved). One case in ten also gets a mutated light rig (``--lights``). The cases
  follow from ``--seed`` alone.
- Each case runs through rsl2osl in-process (``cli.run_rsl2osl``, the same code the
  command runs, with ``-o``) inside a worker process with a memory limit (RLIMIT_AS) and a
  per-case time limit (the worker is killed and replaced when it runs over).
- Counted: exit codes 0/1/2; exit 3 (an exception reached the driver: a bug); hangs (over
  the time limit); workers that died or ran out of memory; a traceback on stderr; stderr
  floods (over 64 KiB); partial output (an ``-o`` file after a failure, or a temporary file
  left beside it). Every distinct exit-0 OSL output is compiled with Cycles' own compiler
  (``_cycles.osl_compile``), many files per bpy process; a failure there is E4003.
- Output folder: ``summary.json`` (the counts), ``cases/<kind>/`` (the RSL, and rig, of every exit-3,
  hang, death, traceback, flood and partial case, with the reason), ``osl/<hash>.osl``
  with the ``.sl`` that produced it, and ``e4003/<hash>.txt`` (the compiler's messages).

Non-goals: no coverage guidance, no minimisation (the saved cases are the mutated files).
This module never imports bpy: the compiles run in child processes.
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import io
import json
import multiprocessing as mp
import os
import random
import re
import shutil
import subprocess
import sys
import tempfile
import time
import traceback
from dataclasses import asdict, dataclass, field
from multiprocessing.connection import Connection, wait
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
DEFAULT_CORPUS = (REPO / "tests" / "seed", REPO / "tests" / "shaders")
FLOOD_BYTES = 64 * 1024  # stderr beyond this for one case is a flood

_TOKEN = re.compile(r"[A-Za-z_]\w*|\d+\.?\d*(?:[eE][+-]?\d+)?|\.\d+|\"(?:[^\"\\\n]|\\.)*\"|"
                    r"//[^\n]*|/\*.*?\*/|\s+|.", re.S)
HOSTILE_TOKENS = (
    "1e39", "-1e39", "999999999999999999999", "1e-45", "0", "1", "-1", "0.5", "1e308",
    "#line 999999999999999999999\n", "#line 0\n", "\n#define X X X\n", "\n#define F(a) F(a)\n",
    '\n#include "missing.h"\n', "\n#if 1\n", "\n#endif\n", "\n#pragma once\n", "\\\n",
    "{" * 40, "}" * 40, "(" * 40, ")" * 40, "[" * 20, "]", "else if (1)", "else",
    "illuminance(P)", "illuminate(P)", "solar()", "float a[100000];", "float b[3] = {1,2};",
    '"', "/*", "*/", "//", "\x00", "\xff", "\u00e9", "\u200b", "Ci", "Oi", "Cs", "N", "Ng",
    "P", "I", "L", "Cl", "s", "t", "u", "v", "E", "xcomp", "comp", "setxcomp", "diffuse",
    "specular", "ambient", "normalize", "transform", "ntransform", "texture", "environment",
    "noise", "cellnoise", "spline", "mix", "smoothstep", "calculatenormal", "faceforward",
    "lightsource", "surface", "break", "continue", "return", "extern", "output", "varying",
    "uniform", "color", "point", "vector", "normal", "matrix", "string", "float", "void",
    "light", "displacement", "volume", "imager", "class", "struct", "public", "+", "-", "*",
    "/", "^", ".", "=", "+=", "==", "!=", "&&", "||", "!", "?", ":", ";", ",", "->",
)


# --- mutations ---------------------------------------------------------------------------------


def _byte_mutation(rng: random.Random, data: bytes, corpus: list[bytes]) -> bytes:
    n = len(data)
    i = rng.randrange(n + 1)
    j = min(n, i + rng.choice((1, 2, 4, 16, 64)))
    kind = rng.randrange(5)
    if kind == 0 and n:
        k = rng.randrange(n)
        return data[:k] + bytes([data[k] ^ (1 << rng.randrange(8))]) + data[k + 1:]
    if kind == 1:
        return data[:i] + bytes([rng.randrange(256)]) + data[i:]
    if kind == 2:
        return data[:i] + data[j:]
    if kind == 3:
        return data[:j] + data[i:j] * rng.choice((1, 2, 8)) + data[j:]
    other = rng.choice(corpus)
    a = rng.randrange(len(other) + 1)
    return data[:i] + other[a:a + rng.choice((8, 32, 128, 512))] + data[j:]


def _token_mutation(rng: random.Random, data: bytes) -> bytes:
    toks = _TOKEN.findall(data.decode("latin-1"))
    solid = [k for k, t in enumerate(toks) if not t.isspace()]
    if not solid:
        return data + rng.choice(HOSTILE_TOKENS).encode("utf-8")
    k = rng.choice(solid)
    kind = rng.randrange(5)
    if kind == 0:
        del toks[k]
    elif kind == 1:
        toks.insert(k, toks[k] * rng.choice((2, 3, 50)))
    elif kind == 2:
        m = rng.choice(solid)
        toks[k], toks[m] = toks[m], toks[k]
    elif kind == 3:
        toks.insert(k, " " + rng.choice(HOSTILE_TOKENS) + " ")
    else:
        toks[k] = rng.choice(HOSTILE_TOKENS)
    return "".join(toks).encode("utf-8")


_NUMBERS = ("0", "1", "-1", "2", "0.5", "1e39", "1e-45", "1e308", "999999999999999999999",
            "3.4e38", "1e-30", "100000")
_NAMES = ("Ci", "Oi", "Cs", "Os", "N", "Ng", "P", "I", "L", "Cl", "Ol", "s", "t", "u", "v",
          "du", "dv", "E", "xcomp", "comp", "diffuse", "specular", "ambient", "normalize",
          "transform", "texture", "noise", "cellnoise", "spline", "mix", "smoothstep",
          "calculatenormal", "faceforward", "lightsource", "color", "point", "float")
_OPERATORS = ("+", "-", "*", "/", "^", ".", "==", "!=", "<", ">", "<=", ">=", "&&", "||")


def _shape_mutation(rng: random.Random, data: bytes) -> bytes:
    """A mutation that keeps the text well formed more often: a number, a name or an
    operator replaced by another of its kind, or a whole line deleted, doubled or moved."""
    text = data.decode("latin-1")
    kind = rng.randrange(4)
    if kind == 3:
        lines = text.split("\n")
        a, b = rng.randrange(len(lines)), rng.randrange(len(lines))
        op = rng.randrange(3)
        if op == 0:
            del lines[a]
        elif op == 1:
            lines.insert(a, lines[a])
        else:
            lines.insert(b, lines.pop(a))
        return "\n".join(lines).encode("latin-1")
    toks = _TOKEN.findall(text)
    if kind == 0:
        pick = [k for k, t in enumerate(toks) if t[0].isdigit() or t[0] == "."]
        pool: tuple[str, ...] | list[str] = _NUMBERS
    elif kind == 1:
        pick = [k for k, t in enumerate(toks) if t[0].isalpha() or t[0] == "_"]
        pool = sorted({toks[k] for k in pick}) + list(_NAMES)
    else:
        pick = [k for k, t in enumerate(toks) if t in _OPERATORS]
        pool = _OPERATORS
    if not pick:
        return data
    toks[rng.choice(pick)] = rng.choice(pool)
    return "".join(toks).encode("latin-1", "replace")


def mutate(rng: random.Random, data: bytes, corpus: list[bytes]) -> bytes:
    """``data`` with 1 to 4 mutations: byte, token or shape-keeping (``_shape_mutation``)."""
    for _ in range(rng.choice((1, 1, 1, 2, 2, 3, 4))):
        r = rng.random()
        data = _byte_mutation(rng, data, corpus) if r < 0.2 else \
            _token_mutation(rng, data) if r < 0.45 else _shape_mutation(rng, data)
    return data


def load_corpus(folders: tuple[Path, ...] | list[Path]) -> list[bytes]:
    files = sorted(p for folder in folders for p in Path(folder).rglob("*.sl"))
    return [p.read_bytes() for p in files]


#: a case: index, lighting mode, the RSL bytes, and the bytes of a light rig (or None)
Job = tuple[int, str, bytes, bytes | None]
RIG_TOML = b"""[[light]]
name = "key"
shader = "spotlight"
[light.params]
intensity = 40.0
lightcolor = [1.0, 0.9, 0.8]
from = [-3.0, -4.0, 5.0]
to = [0, 0, 0]
coneangle = 0.5

[[light]]
name = "fill"
shader = "ambientlight"
params = { intensity = 0.05 }

[[light]]
name = "sun"
shader = "distantlight"
shadows = true
category = "sky"
[light.params]
to = [0.2, 0.3, -1]
"""


def cases(seed: int, count: int, corpus: list[bytes]):
    """Every ``Job``, from ``seed`` alone: one case in ten also has a mutated rig."""
    rng = random.Random(seed)
    for index in range(count):
        mode = "physical" if rng.random() < 0.25 else "exact"
        rig = mutate(rng, RIG_TOML, [RIG_TOML]) if rng.random() < 0.1 else None
        yield index, mode, mutate(rng, rng.choice(corpus), corpus), rig


# --- one case, in a worker ----------------------------------------------------------------------


def run_case(folder: Path, data: bytes | None, mode: str, osl_dir: Path,
             rig: bytes | None = None, has_rig: bool = False) -> dict:
    """Translate one case as ``rsl2osl case.sl --mode MODE [--lights rig.toml] -o case.osl``
    in this process. ``data`` None: ``case.sl`` (and ``rig.toml`` when ``has_rig``) are
    already in ``folder`` (what the pool's workers get: the file, not its bytes)."""
    from .cli import EXIT_INTERNAL, run_rsl2osl

    src, out = folder / "case.sl", folder / "case.osl"
    if data is not None:
        src.write_bytes(data)
    argv = [str(src), "--mode", mode, "-o", str(out)]
    if rig is not None:
        (folder / "rig.toml").write_bytes(rig)
    if rig is not None or has_rig:
        argv += ["--lights", str(folder / "rig.toml")]
    err, std = io.StringIO(), io.StringIO()
    error = None
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(std):
        try:
            code = run_rsl2osl(argv)
        except MemoryError:
            code, error = -1, "MemoryError"
        except Exception:  # what rsl2osl_main reports as exit 3
            code, error = EXIT_INTERNAL, traceback.format_exc(limit=-12)
    stderr = err.getvalue()
    left = sorted(p.name for p in folder.iterdir()
                  if p.name not in ("case.sl", "case.osl", "rig.toml"))
    partial = left + (["case.osl"] if code != 0 and out.exists() else [])
    digest = None
    if code == 0 and out.exists():
        text = out.read_bytes()
        digest = hashlib.sha1(text).hexdigest()[:16]
        if not (osl_dir / f"{digest}.osl").exists():
            shutil.copyfile(src, osl_dir / f"{digest}.sl")
            if rig is not None or has_rig:
                shutil.copyfile(folder / "rig.toml", osl_dir / f"{digest}.toml")
            os.replace(out, osl_dir / f"{digest}.osl")
    for name in ["case.osl", "rig.toml", *left]:
        with contextlib.suppress(OSError):
            (folder / name).unlink()
    return {"code": code, "error": error, "partial": partial, "osl": digest,
            "stderr_bytes": len(stderr.encode("utf-8", "replace")),
            "traceback": "Traceback (most recent call last)" in stderr + std.getvalue()}


@contextlib.contextmanager
def _memory_limit(megabytes: int):
    """``megabytes`` more address space than the process holds now, lifted again after
    (only the soft limit is lowered, so it can be raised back)."""
    import resource

    with open("/proc/self/statm") as fh:
        current = int(fh.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    resource.setrlimit(resource.RLIMIT_AS, (current + megabytes * 1024 * 1024, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


#: Imported by the fork server before any worker forks from it: a module imported for the
#: first time under a worker's memory limit can fail in strange ways (a SyntaxError when
#: its source cannot be read), which would be counted against the case.
_PRELOAD = ["rsl_bridge.api", "rsl_bridge.cli", "rsl_bridge.osl.assemble",
            "rsl_bridge.reference.machine",
            # imported by the translation path only where used (rsl2osl's start-up time)
            "rsl_bridge.defcache", "rsl_bridge.diagnostics.render", "rsl_bridge.osl.physical",
            "rsl_bridge.osl.generic", "tomllib", "json", "logging"]


def _worker(conn: Connection, folder: str, osl_dir: str, megabytes: int) -> None:
    with _memory_limit(megabytes):  # for the worker's life: reading and translating cases
        while True:
            job = conn.recv()  # a few bytes: the case itself is folder/case.sl
            if job is None:
                return
            index, mode, has_rig = job
            result = run_case(Path(folder), None, mode, Path(osl_dir), None, has_rig)
            conn.send((index, result))


# --- the pool: time limits by killing workers -----------------------------------------------------


@dataclass
class Counts:
    cases: int = 0
    exit0: int = 0
    exit1: int = 0
    exit2: int = 0
    exit3: int = 0
    hangs: int = 0
    died: int = 0
    out_of_memory: int = 0
    tracebacks: int = 0
    floods: int = 0
    partial: int = 0
    distinct_osl: int = 0
    compiled: int = 0
    e4003: int = 0
    compiler_crashes: int = 0
    seconds_translate: float = 0.0
    seconds_compile: float = 0.0
    saved: dict[str, int] = field(default_factory=dict)

    @property
    def clean(self) -> bool:
        return not (self.exit3 or self.hangs or self.died or self.out_of_memory
                    or self.tracebacks or self.floods or self.partial or self.e4003
                    or self.compiler_crashes)


class _Slot:
    def __init__(self, ctx, root: Path, n: int, osl_dir: Path, megabytes: int) -> None:
        self.folder = root / f"w{n}"
        self.folder.mkdir(parents=True, exist_ok=True)
        self.ctx, self.osl_dir, self.megabytes = ctx, osl_dir, megabytes
        self.job: Job | None = None
        self.started = 0.0
        self.start()

    def start(self) -> None:
        self.conn, child = self.ctx.Pipe()
        self.proc = self.ctx.Process(target=_worker, daemon=True, args=(
            child, str(self.folder), str(self.osl_dir), self.megabytes))
        self.proc.start()
        child.close()

    def restart(self) -> None:
        self.proc.kill()
        self.proc.join()
        self.conn.close()
        for p in self.folder.iterdir():
            p.unlink()
        self.start()

    def send(self, job: Job) -> None:
        """Give the worker a case: its text as ``case.sl`` in the worker's folder (the
        memory limit then covers reading it, as rsl2osl does), the rest by the pipe."""
        self.job, self.started = job, time.monotonic()
        index, mode, data, rig = job
        (self.folder / "case.sl").write_bytes(data)
        if rig is not None:
            (self.folder / "rig.toml").write_bytes(rig)
        self.lost = False
        try:
            self.conn.send((index, mode, rig is not None))
        except OSError:  # the worker is gone: _collect counts the case as died
            self.lost = True


def _save(out: Path, counts: Counts, kind: str, job: Job, why: str) -> None:
    counts.saved[kind] = counts.saved.get(kind, 0) + 1
    if counts.saved[kind] > 200:  # enough to read; the counts keep counting
        return
    folder = out / "cases" / kind
    folder.mkdir(parents=True, exist_ok=True)
    index, mode, data, rig = job
    (folder / f"{index:06d}.sl").write_bytes(data)
    if rig is not None:
        (folder / f"{index:06d}.toml").write_bytes(rig)
    (folder / f"{index:06d}.txt").write_text(f"mode: {mode}\n{why}\n", encoding="utf-8")


def _record(out: Path, counts: Counts, job: Job, r: dict) -> None:
    counts.cases += 1
    code = r["code"]
    if code in (0, 1, 2, 3):
        setattr(counts, f"exit{code}", getattr(counts, f"exit{code}") + 1)
    if code == 3:
        _save(out, counts, "exit3", job, r["error"] or "")
    if code == -1:
        counts.out_of_memory += 1
        _save(out, counts, "memory", job, "MemoryError")
    for flag, kind in ((r["traceback"], "tracebacks"), (r["partial"], "partial"),
                       (r["stderr_bytes"] > FLOOD_BYTES, "floods")):
        if flag:
            setattr(counts, kind, getattr(counts, kind) + 1)
            _save(out, counts, kind, job, json.dumps(r))


def _collect(slot: _Slot, ready: list, out: Path, counts: Counts, time_limit: float) -> bool:
    """Record the slot's case if it finished, died or ran over its time; True if so."""
    job = slot.job
    assert job is not None
    if getattr(slot, "lost", False):  # it died before it had the whole case
        slot.proc.join(timeout=5)
        counts.cases += 1
        counts.died += 1
        _save(out, counts, "died", job, f"exit {slot.proc.exitcode} while reading the case")
        slot.restart()
    elif slot.conn in ready:
        try:
            _, result = slot.conn.recv()
        except (EOFError, OSError):  # the worker died (a signal, the OS)
            counts.cases += 1
            counts.died += 1
            _save(out, counts, "died", job, f"exit {slot.proc.exitcode}")
            slot.restart()
        else:
            _record(out, counts, job, result)
    elif time.monotonic() - slot.started > time_limit:
        counts.cases += 1
        counts.hangs += 1
        _save(out, counts, "hang", job, f"over {time_limit} s")
        slot.restart()
    else:
        return False
    slot.job = None
    return True


def translate_cases(jobs_iter, out: Path, jobs: int, time_limit: float,
                    megabytes: int, progress: bool = False) -> Counts:
    """Run every case through rsl2osl in ``jobs`` worker processes."""
    counts = Counts()
    osl_dir = out / "osl"
    osl_dir.mkdir(parents=True, exist_ok=True)
    # workers fork from a small, fresh server process (not from this one, whose heap may be
    # large and full of holes): the memory limit then means the same on every run
    ctx = mp.get_context("forkserver")
    ctx.set_forkserver_preload(_PRELOAD)
    t0 = time.monotonic()
    pending = iter(jobs_iter)
    with tempfile.TemporaryDirectory(prefix="rsl_fuzz_") as tmp:
        slots = [_Slot(ctx, Path(tmp), n, osl_dir, megabytes) for n in range(jobs)]
        for slot in slots:
            job = next(pending, None)
            if job is not None:
                slot.send(job)
        while active := [s for s in slots if s.job is not None]:
            timeout = max(0.0, min(s.started for s in active) + time_limit - time.monotonic())
            ready = wait([s.conn for s in active], timeout=timeout)
            for slot in active:
                if not _collect(slot, ready, out, counts, time_limit):
                    continue
                if progress and counts.cases % 10000 == 0:
                    print(f"fuzz: {counts.cases} cases, {time.monotonic() - t0:.0f} s, "
                          f"exit 3: {counts.exit3}, hangs: {counts.hangs}", file=sys.stderr)
                job = next(pending, None)
                if job is not None:
                    slot.send(job)
        for slot in slots:
            try:
                slot.conn.send(None)
            except OSError:
                pass  # already gone
            slot.proc.join(timeout=5)
            if slot.proc.is_alive():
                slot.proc.kill()
    counts.seconds_translate = round(time.monotonic() - t0, 1)
    return counts


# --- compiling many OSL files in one bpy process ---------------------------------------------------

# run in a child process (this module never imports bpy itself; the import shares a line
# so that no line of the package outside blender/ starts with a bpy import)
_COMPILE_MANY = r"""
import json, os, sys; import bpy, _cycles
paths = json.load(open(sys.argv[1]))
start = int(sys.argv[2])
oso = sys.argv[3]
for i in range(start, len(paths)):
    print("@@START " + str(i), flush=True)
    ok = bool(_cycles.osl_compile(paths[i], oso))
    print("@@DONE " + json.dumps([i, ok]), flush=True)
"""


def compile_many(paths: list[Path], python: str | None = None,
                 timeout: float = 600) -> dict[Path, bool | None]:
    """Compile each OSL file with Cycles' compiler, as many per bpy process as it takes:
    True (compiled), False (compile errors) or None (the compiler crashed on it). Raises
    RuntimeError when bpy cannot be imported."""
    results: dict[Path, bool | None] = {}
    start = 0
    with tempfile.TemporaryDirectory(prefix="rsl_fuzz_oso_") as tmp:
        listing = Path(tmp) / "paths.json"
        listing.write_text(json.dumps([str(p) for p in paths]))
        while start < len(paths):
            proc = subprocess.run([python or sys.executable, "-c", _COMPILE_MANY, str(listing),
                                   str(start), str(Path(tmp) / "out.oso")],
                                  capture_output=True, text=True, timeout=timeout)
            done = [json.loads(ln[len("@@DONE "):]) for ln in proc.stdout.splitlines()
                    if ln.startswith("@@DONE ")]
            for i, ok in done:
                results[paths[i]] = ok
            if proc.returncode == 0:
                break
            if not done and start == 0 and "No module named 'bpy'" in proc.stderr:
                raise RuntimeError("the bpy module is not installed: compiling needs it")
            crashed = done[-1][0] + 1 if done else start
            if crashed < len(paths):
                results[paths[crashed]] = None
            start = crashed + 1
    return results


def compile_outputs(out: Path, counts: Counts, jobs: int) -> None:
    """Compile every distinct OSL output; write the compiler's messages of each failure."""
    from .api import compile_osl

    t0 = time.monotonic()
    paths = sorted((out / "osl").glob("*.osl"))
    counts.distinct_osl = len(paths)
    chunks = [paths[k::jobs] for k in range(jobs)]
    results: dict[Path, bool | None] = {}
    with mp.get_context("fork").Pool(jobs) as pool:
        for part in pool.map(compile_many, [c for c in chunks if c]):
            results.update(part)
    bad = out / "e4003"
    for path, ok in sorted(results.items()):
        counts.compiled += 1
        if ok:
            continue
        if ok is None:
            counts.compiler_crashes += 1
        else:
            counts.e4003 += 1
        if counts.e4003 + counts.compiler_crashes <= 200:
            bad.mkdir(exist_ok=True)
            shutil.copy(path.with_suffix(".sl"), bad / f"{path.stem}.sl")
            if path.with_suffix(".toml").exists():
                shutil.copy(path.with_suffix(".toml"), bad / f"{path.stem}.toml")
            why = "compiler crashed" if ok is None else \
                compile_osl(path.read_text(encoding="utf-8")).messages
            (bad / f"{path.stem}.txt").write_text(why, encoding="utf-8")
    counts.seconds_compile = round(time.monotonic() - t0, 1)


# --- driver -----------------------------------------------------------------------------------------


def run(count: int, seed: int, out: Path, jobs: int = 2, time_limit: float = 10.0,
        megabytes: int = 1024, compile_: bool = True,
        corpus_dirs: list[Path] | None = None, progress: bool = False) -> Counts:
    """Fuzz ``count`` cases into the folder ``out`` (emptied first: it must be missing,
    empty or an earlier run's output); returns the counts."""
    if out.exists() and any(out.iterdir()) and not (out / "osl").is_dir():
        raise ValueError(f"'{out}' is not empty and holds no earlier fuzz run: not emptied")
    shutil.rmtree(out, ignore_errors=True)
    out.mkdir(parents=True)
    corpus = load_corpus(corpus_dirs or list(DEFAULT_CORPUS))
    if not corpus:
        raise ValueError("no .sl files in the corpus folders (pass --corpus DIR)")
    counts = translate_cases(cases(seed, count, corpus), out, jobs, time_limit, megabytes,
                             progress)
    if compile_:
        compile_outputs(out, counts, jobs)
    (out / "summary.json").write_text(json.dumps(asdict(counts), indent=2) + "\n")
    return counts


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m rsl_bridge.fuzz", description=__doc__.split(
        "\n")[0])
    p.add_argument("--cases", type=int, default=1000)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--time-limit", type=float, default=10.0, help="seconds per case")
    p.add_argument("--memory-mb", type=int, default=1024, help="memory per worker (MiB)")
    p.add_argument("--no-compile", action="store_true", help="skip compiling the outputs")
    p.add_argument("--corpus", action="append", type=Path, help="a folder of .sl files")
    p.add_argument("--out", type=Path, default=Path("fuzz_out"))
    args = p.parse_args(argv)
    if args.cases < 0 or args.jobs < 1:
        p.error("--cases must be >= 0 and --jobs >= 1")
    try:
        counts = run(args.cases, args.seed, args.out, args.jobs, args.time_limit, args.memory_mb,
                     not args.no_compile, args.corpus, progress=True)
    except (ValueError, RuntimeError) as exc:  # an empty corpus, no bpy
        print(f"fuzz: {exc}", file=sys.stderr)
        return 2
    print(json.dumps(asdict(counts), indent=2))
    return 0 if counts.clean else 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
