"""Render OSL in a child Blender (bpy) process, from a process that must not import bpy
(tests, the compare tool, ``make demo``). This module imports neither bpy nor anything that
does; it reads the EXR back with the PyPI OpenImageIO (fine here: no bpy in this process).

    result = render_subprocess(osl_text, "plane", rig, resolution=32, samples=1,
                               out_dir="out/")
    result["combined"]          # (H, W, 4) float32, row 0 = top
    result["Position"], ...     # Normal, UV, Depth
    result["seconds"]           # the render itself; "wall_seconds": the whole child

The child is ``python -m rsl_bridge.blender.render_worker JOB.json`` run with
``sys.executable`` (or ``python=``), this checkout first on PYTHONPATH. A failure raises
:class:`RenderError` with the worker's message (oslc's errors for a compile failure).

:class:`Worker` is a persistent child (``render_worker --serve``, protocol in
rsl_bridge.blender.serve) that renders many tasks, for the batch engine::

    with Worker(log_path="w0.log") as w:
        reply = w.request({"op": "render", ...}, timeout=300)

The child dies with this process (it watches its parent; Linux ``PR_SET_PDEATHSIG``).
A request that takes longer than ``timeout`` seconds kills the child and raises
RenderError(kind="timeout"); a child that dies raises RenderError(kind="crash"); the
next request starts a fresh child.
"""

from __future__ import annotations

import json
import os
import selectors
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from ..rig import Rig

PROJECT_ROOT = Path(__file__).resolve().parents[2]


class RenderError(RuntimeError):
    """The child render failed: ``kind`` is compile, job, render or crash."""

    def __init__(self, message: str, kind: str = "render", log: str = "") -> None:
        self.kind = kind
        self.log = log
        super().__init__(message)


def _rig_file(rig: Rig | str | Path | None, out_dir: Path) -> str | None:
    if rig is None:
        return None
    if isinstance(rig, Rig):
        return str(rig.write_toml(out_dir / "rig.toml"))
    return str(Path(rig).resolve())


def _child_env() -> dict[str, str]:
    env = dict(os.environ)
    paths = [str(PROJECT_ROOT)] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p]
    env["PYTHONPATH"] = os.pathsep.join(paths)
    env["RSL_BRIDGE_PARENT_PID"] = str(os.getpid())
    return env


class Worker:
    """A persistent render child (see the module docstring); not thread-safe: one
    thread talks to one Worker."""

    def __init__(self, python: str | None = None, log_path: str | Path | None = None,
                 start_timeout: float = 120.0) -> None:
        self.python = python or sys.executable
        self.log_path = Path(log_path) if log_path else None
        self.start_timeout = start_timeout
        self.proc: subprocess.Popen[bytes] | None = None
        self.tasks = 0
        self._buffer = b""

    @property
    def pid(self) -> int | None:
        return self.proc.pid if self.proc is not None else None

    def start(self) -> None:
        """Start the child (when none runs) and wait for its ready line."""
        if self.proc is not None and self.proc.poll() is None:
            return
        log = open(self.log_path, "ab") if self.log_path else subprocess.DEVNULL  # noqa: SIM115
        try:
            self.proc = subprocess.Popen(
                [self.python, "-m", "rsl_bridge.blender.render_worker", "--serve"],
                stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=log, env=_child_env())
        finally:
            if log is not subprocess.DEVNULL:
                log.close()
        self._buffer, self.tasks = b"", 0
        ready = self._read_line(self.start_timeout)
        if not ready.get("ready"):
            self.kill()
            raise RenderError(f"the render worker did not start: {ready}", "crash")

    def request(self, req: dict[str, Any], timeout: float = 300.0) -> dict[str, Any]:
        """Send one request and return the reply (RenderError on timeout or crash)."""
        self.start()
        assert self.proc is not None and self.proc.stdin is not None
        try:
            self.proc.stdin.write((json.dumps(req) + "\n").encode("utf-8"))
            self.proc.stdin.flush()
        except OSError:
            self.kill()
            raise RenderError(f"the render worker died{self._log_tail()}", "crash") from None
        self.tasks += 1
        return self._read_line(timeout)

    def _read_line(self, timeout: float) -> dict[str, Any]:
        assert self.proc is not None and self.proc.stdout is not None
        fd = self.proc.stdout.fileno()
        deadline = time.monotonic() + timeout
        with selectors.DefaultSelector() as sel:
            sel.register(fd, selectors.EVENT_READ)
            while b"\n" not in self._buffer:
                left = deadline - time.monotonic()
                if left <= 0 or not sel.select(left):
                    self.kill()
                    raise RenderError(f"the render did not finish in {timeout:g} s "
                                      "(the worker was stopped)", "timeout")
                chunk = os.read(fd, 65536)
                if not chunk:
                    code = self.kill()
                    raise RenderError(f"the render worker died (exit {code})"
                                      f"{self._log_tail()}", "crash")
                self._buffer += chunk
        line, _, self._buffer = self._buffer.partition(b"\n")
        try:
            return json.loads(line)
        except ValueError:
            self.kill()
            raise RenderError(f"the render worker sent {line[:200]!r}", "crash") from None

    def _log_tail(self) -> str:
        if self.log_path is None or not self.log_path.is_file():
            return ""
        tail = self.log_path.read_bytes()[-1500:].decode("utf-8", "replace").strip()
        return f":\n{tail}" if tail else ""

    def kill(self) -> int | None:
        """SIGKILL the child (when it runs) and reap it; returns its exit status."""
        if self.proc is None:
            return None
        proc, self.proc = self.proc, None
        if proc.poll() is None:
            proc.send_signal(signal.SIGKILL)
        code = proc.wait()
        for stream in (proc.stdin, proc.stdout):
            if stream is not None:
                stream.close()
        return code

    def close(self, timeout: float = 10.0) -> None:
        """Ask the child to quit (its stdin ends) and reap it; kill it if it lingers."""
        if self.proc is None:
            return
        try:
            assert self.proc.stdin is not None
            self.proc.stdin.close()
            self.proc.wait(timeout)
        except (OSError, subprocess.TimeoutExpired):
            pass
        self.kill()

    def __enter__(self) -> Worker:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def run_worker(job: dict[str, Any], out_dir: Path, python: str | None = None,
               timeout: float = 300.0) -> dict[str, Any]:
    """Write ``job`` to ``out_dir/job.json``, run the worker, return its result JSON."""
    job_path = out_dir / "job.json"
    job.setdefault("result", str(out_dir / "result.json"))
    job_path.write_text(json.dumps(job, indent=1), encoding="utf-8")
    cmd = [python or sys.executable, "-m", "rsl_bridge.blender.render_worker", str(job_path)]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout,
                              env=_child_env(), cwd=str(out_dir))
    except subprocess.TimeoutExpired as exc:
        raise RenderError(f"the render did not finish in {timeout:.0f} s", "crash") from exc
    log = (proc.stdout or "") + (proc.stderr or "")
    try:
        result = json.loads(Path(job["result"]).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        if "No module named 'bpy'" in log:
            raise RenderError("the bpy module is not installed in this Python", "crash",
                              log) from None
        raise RenderError(f"the render process failed (exit {proc.returncode}):\n"
                          f"{log[-3000:]}", "crash", log) from None
    if not result.get("ok"):
        raise RenderError(result.get("error", "unknown error"), result.get("kind", "render"),
                          log)
    result["log"] = log
    return result


def read_exr(path: str | Path) -> dict[str, Any]:
    """The passes of a Cycles multilayer EXR, read with the PyPI OpenImageIO."""
    import OpenImageIO

    from ..imageio import read_passes

    return read_passes(path, OpenImageIO)


def render_subprocess(
    osl_text: str,
    scene: str | Path,
    rig: Rig | str | Path | None = None,
    resolution: int = 64,
    samples: int = 1,
    out_dir: str | Path = ".",
    *,
    png: bool = False,
    passes: bool = True,
    shader_kind: str | None = None,
    python: str | None = None,
    timeout: float = 300.0,
    filter_width: float | None = None,
    volume: Any = None,
    interior: Any = None,
    max_bounces: int | None = None,
) -> dict[str, Any]:
    """Render ``osl_text`` on ``scene`` (a built-in scene name or a .blend) in a child
    process; files go to ``out_dir`` (shader.osl, job.json, render.exr, result.json and,
    with ``png``, render.png). ``filter_width``: Cycles' pixel filter width in pixels
    (Blackman-Harris; None keeps the exact-comparison 0.01). ``volume``: a Cycles
    volume for the atmosphere (``api.Translation.volume``, ir/fogmap.py); ``interior``:
    one inside the shaded object, its material's Volume (``Translation.interior``).
    ``max_bounces``: Cycles' bounce limit (0: direct light only; None: the scene's). Returns {"combined", "Position", "Normal", "UV", "Depth",
    "seconds", "compile_seconds", "setup_seconds", "total_seconds", "wall_seconds",
    "exr", "png"}. Raises :class:`RenderError`."""
    start = time.perf_counter()
    out = Path(out_dir).resolve()
    out.mkdir(parents=True, exist_ok=True)
    osl_path = out / "shader.osl"
    osl_path.write_text(osl_text, encoding="utf-8")
    is_blend = str(scene).endswith(".blend")
    job: dict[str, Any] = {
        "osl": str(osl_path),
        "scene": str(Path(scene).resolve()) if is_blend else str(scene),
        "rig": _rig_file(rig, out),
        "resolution": int(resolution),
        "samples": int(samples),
        "output": str(out / "render.exr"),
        "png": str(out / "render.png") if png else None,
        "passes": passes,
        "kind": shader_kind,
        "filter_width": filter_width,
        "max_bounces": max_bounces,
        "volume": _medium(volume),
        "interior": _medium(interior),
    }
    result = run_worker(job, out, python, timeout)
    layers = read_exr(result["exr"])
    images: dict[str, Any] = {"combined": layers["Combined"]}
    images.update({k: v for k, v in layers.items() if k != "Combined"})
    keys = ("seconds", "compile_seconds", "setup_seconds", "total_seconds", "exr", "png",
            "log", "camera", "coordsys")
    images.update({k: result.get(k) for k in keys})
    images["wall_seconds"] = time.perf_counter() - start
    return images


def _medium(volume: Any) -> dict[str, Any] | None:
    """A ``fogmap.VolumeMap`` as the job's JSON."""
    if volume is None:
        return None
    return {"sigma": volume.sigma, "background": list(volume.background), "osl": volume.osl}


_SAVE_SCENE = """
import sys, bpy
from rsl_bridge.blender.scenes import build_scene
from rsl_bridge.rig import Rig
name, rig_path, path, bounces = sys.argv[1:5]
scene = build_scene(name, Rig.from_toml(rig_path) if rig_path else None, ambient_world=True)
if bounces:
    scene.cycles.max_bounces = int(bounces)
bpy.ops.wm.save_as_mainfile(filepath=path, compress=True, check_existing=False)
"""


def save_scene_blend(scene: str, path: str | Path, rig: Rig | None = None,
                     max_bounces: int | None = None, python: str | None = None,
                     timeout: float = 120.0) -> Path:
    """Write built-in ``scene`` under ``rig`` as a .blend in a child process, with the
    rig's ambient lights as the world colour (so physical mode's closures see them, as
    in the sample .blend files) and, when given, Cycles' ``max_bounces`` (0: direct light
    only). Raises :class:`RenderError` when the child fails."""
    out = Path(path).resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    rig_path = _rig_file(rig, out.parent) or ""
    bounces = "" if max_bounces is None else str(int(max_bounces))
    cmd = [python or sys.executable, "-c", _SAVE_SCENE, scene, rig_path, str(out), bounces]
    done = subprocess.run(cmd, env=_child_env(), capture_output=True, text=True,
                          timeout=timeout, check=False)
    if done.returncode != 0 or not out.is_file():
        raise RenderError(f"could not write {out.name}: {done.stderr.strip()[-2000:]}")
    return out
