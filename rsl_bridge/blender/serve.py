"""A persistent bpy render worker: many tasks in one process (bpy only).

Started by :class:`rsl_bridge.blender.client.Worker` as
``python -m rsl_bridge.blender.render_worker --serve``.

Protocol: one JSON object per line on stdin, one JSON reply per line on the process's
original stdout; at startup, before importing bpy's scene code, file descriptor 1 is
pointed at stderr, so what Blender and oslc print never mixes with the replies. The first
reply is ``{"ready": true, "pid": PID}``. Requests::

    {"op": "render", "osl_text": "...", "scene": "sphere" | "/abs/x.blend",
     "rig": TOML text | null, "resolution": 32, "samples": 1, "frame": null | 12,
     "kind": null, "png_tmp": "/abs/.a.123.tmp.png",
     "png": "/abs/a.png", "record": {...}, "record_path": "/abs/r.json", "events": "..."}
    {"op": "quit"}

A render writes the 8-bit sRGB PNG of Combined (RGB) to ``png_tmp`` (and, with
``exr_tmp``, the float multilayer EXR there); with ``record_path`` it then commits
(:func:`rsl_bridge.batch.store.commit`: the record with the render's fields added, then
``exr_tmp`` renamed to ``exr``, then ``png_tmp`` to ``png``). The reply is ``{"ok": true, "seconds"
(Cycles' render), "compile_seconds", "setup_seconds", "total_seconds", "mean",
"reused_scene", "reused_material", "rss_mb"}`` or ``{"ok": false, "kind": "compile" |
"job" | "render", "error"}``.

Reset between tasks: the scene (a built-in scene or a .blend, with its rig) is kept while
consecutive tasks name the same scene and rig; each task sets its own resolution,
samples, frame and material, and the mesh's original materials are put back first.
Compiled materials are kept by OSL text (OSL compiled once per shader) for the last
:data:`MATERIAL_CACHE` shaders; older ones are removed with their text blocks and the
orphan data purged. A task that raises drops the scene, so the next one starts clean.
Frames: ``frame`` sets ``scene.frame_set(frame)`` (a .blend's animated objects follow)
and, when the OSL has the inputs of :mod:`rsl_bridge.batch.frametime`, RSL time and
dtime. With ``scene_rig`` (the TOML of the .blend's lights the OSL was translated with,
``rig`` null, ``mode``), the light sockets are then set from the .blend's lights at that
frame (rsl_bridge.blender.lights.apply_scene_lights; lights that differ in layout are a
``"kind": "lights"`` failure) and the record gets ``frame_rig``, the rig of the frame.
Named coordinate systems are set from their objects at each frame
(rsl_bridge.blender.coordsys; a missing one is a ``"kind": "coordsys"`` failure, E0010)
and the record gets ``coordsys`` (name -> the 16 numbers of the matrix used). ``turntable_degrees`` turns the shaded object about world Z from its own rotation
(which every task puts back first).
"""

from __future__ import annotations

import ctypes
import hashlib
import json
import math
import os
import resource
import signal
import sys
import threading
import time
import traceback
from collections import OrderedDict
from pathlib import Path
from typing import Any, TextIO

#: How many compiled materials a worker keeps (the current scene's).
MATERIAL_CACHE = 4
#: Environment variable with the parent's process id (the worker dies with it).
PARENT_ENV = "RSL_BRIDGE_PARENT_PID"
_PR_SET_PDEATHSIG = 1


def die_with_parent() -> None:
    """Ask Linux to SIGKILL this process when its parent dies, and watch the parent id
    (a fallback where prctl is missing, and for a parent that died before the call)."""
    wanted = int(os.environ.get(PARENT_ENV, "0") or 0)
    try:
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    except (OSError, AttributeError):
        pass
    if wanted and os.getppid() != wanted:
        os._exit(3)

    def watch() -> None:
        first = os.getppid()
        while True:
            time.sleep(0.25)
            if os.getppid() != first:
                os._exit(3)

    threading.Thread(target=watch, name="parent-watch", daemon=True).start()


class Session:
    """The scene and compiled materials kept between tasks (see the module docstring)."""

    def __init__(self) -> None:
        self.key: tuple[str, str] | None = None
        self.scene: Any = None
        self.obj: Any = None
        self.originals: list[Any] = []
        self.rotation: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self.materials: OrderedDict[str, tuple[Any, Any]] = OrderedDict()
        self.count = 0

    def drop(self) -> None:
        self.key, self.scene, self.obj = None, None, None
        self.originals, self.materials = [], OrderedDict()

    def open(self, scene: str, rig_text: str | None) -> bool:
        """Make ``scene`` current (rebuilt unless it is the one kept); True when kept."""
        from ..rig import Rig
        from .render import open_scene, setup_osl_path, shaded_object

        setup_osl_path()  # before the first scene (else Cycles complains at exit)
        key = (scene, rig_text or "")
        if key == self.key and self.scene is not None:
            return True
        self.drop()
        rig = Rig.from_toml_text(rig_text) if rig_text else None
        self.scene = open_scene(scene, rig)
        self.obj = shaded_object(self.scene)
        self.originals = [slot.material for slot in self.obj.material_slots]
        self.rotation = tuple(self.obj.rotation_euler)
        for material in self.originals:  # unused while a task's material is on: keep them
            if material is not None:
                material.use_fake_user = True
        self.key = key
        return False

    def material(self, osl_text: str, kind: str | None) -> tuple[Any, Any, bool]:
        """The compiled material of ``osl_text`` (made and cached when new)."""
        import bpy

        from .render import make_script_material

        digest = hashlib.sha256(osl_text.encode("utf-8")).hexdigest()
        if digest in self.materials:
            self.materials.move_to_end(digest)
            return (*self.materials[digest], True)
        self.count += 1
        material, node = make_script_material(f"RSL {self.count}", osl_text, kind)
        material.use_fake_user = True  # kept by the cache, not by the purge below
        self.materials[digest] = (material, node)
        while len(self.materials) > MATERIAL_CACHE:
            _, (old, old_node) = self.materials.popitem(last=False)
            text = old_node.script
            bpy.data.materials.remove(old)
            if text is not None:
                bpy.data.texts.remove(text)
            bpy.data.orphans_purge(do_recursive=True)
        return material, node, False


def _set_frame(scene: Any, node: Any, frame: int | None) -> None:
    from ..batch.frametime import DTIME_INPUT, TIME_INPUT, frame_time

    if frame is None:
        return
    scene.frame_set(int(frame))
    fps = scene.render.fps / (scene.render.fps_base or 1.0)
    shutter = scene.render.motion_blur_shutter / fps if scene.render.use_motion_blur else 0.0
    values = {TIME_INPUT: frame_time(int(frame), fps), DTIME_INPUT: shutter}
    for socket in node.inputs:
        if socket.identifier in values:
            socket.default_value = values[socket.identifier]


def _prepare(session: Session, req: dict[str, Any]) -> dict[str, Any]:
    from .coordsys import apply_coordsys
    from .render import assign_material, link_uv_maps, set_passes

    reused_scene = session.open(str(req["scene"]), req.get("rig"))
    scene, obj = session.scene, session.obj
    size = int(req.get("resolution", 64))
    scene.render.resolution_x = scene.render.resolution_y = size
    scene.render.resolution_percentage = 100
    scene.cycles.samples = max(1, int(req.get("samples", 1)))
    set_passes(scene, False)
    compiled = time.perf_counter()
    material, node, reused_material = session.material(req["osl_text"], req.get("kind"))
    compile_seconds = time.perf_counter() - compiled
    for slot, original in zip(obj.material_slots, session.originals, strict=False):
        slot.material = original
    assign_material(obj, material)
    if not reused_material:
        link_uv_maps(material, node, [obj])
    _set_frame(scene, node, req.get("frame"))
    frame_rig = _scene_lights(scene, node, req)
    spaces = apply_coordsys(node, scene)  # named spaces follow their objects per frame
    obj.rotation_mode = "XYZ"
    obj.rotation_euler = session.rotation  # a turntable turns it again below
    if req.get("turntable_degrees"):
        obj.rotation_euler[2] = session.rotation[2] + math.radians(req["turntable_degrees"])
    info = {"reused_scene": reused_scene, "reused_material": reused_material,
            "compile_seconds": compile_seconds}
    if frame_rig is not None:
        info["frame_rig"] = frame_rig
    if spaces:
        info["coordsys"] = spaces
    return info


def _scene_lights(scene: Any, node: Any, req: dict[str, Any]) -> str | None:
    """With ``scene_rig`` (the .blend's lights the OSL was translated with), set the light
    sockets from the lights at this frame (lights.apply_scene_lights); the frame's rig as
    TOML, else None."""
    if not req.get("scene_rig"):
        return None
    from ..rig import Rig
    from .lights import apply_scene_lights

    rig = apply_scene_lights(scene, node, str(req.get("mode") or "exact"),
                             Rig.from_toml_text(req["scene_rig"]))
    return rig.to_toml()


def render_task(session: Session, req: dict[str, Any]) -> dict[str, Any]:
    """Render one request (see the module docstring) and commit it when asked."""
    import numpy as np

    from . import scenes
    from .render import save_png

    start = time.perf_counter()
    info = _prepare(session, req)
    png_tmp = Path(req["png_tmp"])
    png_tmp.parent.mkdir(parents=True, exist_ok=True)
    exr = png_tmp.with_name(png_tmp.name + ".exr")
    setup = time.perf_counter() - start
    t0 = time.perf_counter()
    scenes.render(exr, session.scene)
    seconds = time.perf_counter() - t0
    rgb = scenes.read_passes(exr)["Combined"][..., :3]
    files = {str(png_tmp): str(req.get("png"))}
    if req.get("exr_tmp"):
        os.replace(exr, req["exr_tmp"])
        files[str(req["exr_tmp"])] = str(req["exr"])
    else:
        exr.unlink(missing_ok=True)
    save_png(png_tmp, rgb)
    result = {"ok": True, "seconds": seconds, "setup_seconds": setup,
              "mean": float(np.mean(rgb)), "width": int(rgb.shape[1]),
              "height": int(rgb.shape[0]), **info}
    result["total_seconds"] = time.perf_counter() - start
    if req.get("record_path"):
        from ..batch.store import commit

        record = dict(req.get("record") or {}, status="done", **_render_fields(result))
        for key in ("frame_rig", "coordsys"):
            if key in result:
                record[key] = result[key]
        commit(record, req["record_path"], files, req.get("events"))
    result["rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    return result


def _render_fields(result: dict[str, Any]) -> dict[str, Any]:
    keys = ("seconds", "setup_seconds", "compile_seconds", "total_seconds", "mean")
    out = {f"render_{k}" if k != "mean" else "mean": result[k] for k in keys}
    out["worker_pid"] = os.getpid()
    return out


def handle(session: Session, req: dict[str, Any]) -> dict[str, Any]:
    """One request to one reply; an exception becomes ``{"ok": false}``."""
    from .coordsys import CoordSysError
    from .lights import SceneLightsError
    from .render import OSLCompileError

    try:
        if not isinstance(req.get("osl_text"), str) or not req.get("png_tmp"):
            return {"ok": False, "kind": "job", "error": "a render needs osl_text and png_tmp"}
        return render_task(session, req)
    except OSLCompileError as exc:
        session.drop()
        return {"ok": False, "kind": "compile", "error": str(exc)}
    except SceneLightsError as exc:
        session.drop()
        return {"ok": False, "kind": "lights", "error": str(exc)}
    except CoordSysError as exc:
        session.drop()
        return {"ok": False, "kind": "coordsys", "error": str(exc)}
    except Exception as exc:  # the next task starts from a clean scene
        traceback.print_exc()
        session.drop()
        return {"ok": False, "kind": "render", "error": f"{type(exc).__name__}: {exc}"}


def _reply(out: TextIO, data: dict[str, Any]) -> None:
    out.write(json.dumps(data) + "\n")
    out.flush()


def serve() -> int:
    """The request loop (see the module docstring); returns the exit status."""
    die_with_parent()
    out = os.fdopen(os.dup(1), "w", encoding="utf-8")
    sys.stdout.flush()
    os.dup2(2, 1)
    from .render import setup_osl_path

    setup_osl_path()
    session = Session()
    _reply(out, {"ready": True, "pid": os.getpid()})
    for line in sys.stdin:
        try:
            req = json.loads(line)
        except ValueError as exc:
            _reply(out, {"ok": False, "kind": "job", "error": f"bad request: {exc}"})
            continue
        if not isinstance(req, dict) or req.get("op") == "quit":
            break
        _reply(out, handle(session, req))
    return 0
