"""RSL ``time`` and ``dtime`` that follow the frame of an animation render.

The translator maps RSL ``time``/``dtime`` to OSL's globals, which Cycles sets from the
ray's time inside the shutter (0.5 in a still render), not from the frame. For a batch
with frames, :func:`with_frame_time` rewrites the generated OSL so that ``time`` and
``dtime`` read two shader parameters instead, and the renderer sets them per frame:

- ``time`` = the frame's time in seconds, ``frame / fps`` with Blender's frame rate
  (``scene.render.fps / scene.render.fps_base``; built-in scenes: 24 fps). Frame 0 is
  time 0, frame 24 is 1 s at 24 fps. It is the same for every sample of the frame.
- ``dtime`` = the shutter length in seconds: ``motion_blur_shutter / fps`` when the
  scene has motion blur on, else 0.

Stills (no frames) keep Cycles' value (0.5), as ``rsl-bridge render`` and ``compare`` do.
This module is text only (no bpy); :data:`TIME_INPUT` and :data:`DTIME_INPUT` are the
parameter (socket) names the renderer sets.
"""

from __future__ import annotations

import re

from ..osl.assemble import GLOBAL_INIT

TIME_INPUT = "rsl_time_in"
DTIME_INPUT = "rsl_dtime_in"
_INITS = {"time": TIME_INPUT, "dtime": DTIME_INPUT}
_HELP = {"time": "RSL time: the frame's time in seconds (frame / fps), set per frame",
         "dtime": "RSL dtime: the shutter length in seconds, set per frame"}
_DEFAULT = {"time": "0.5", "dtime": "0"}


def uses_time(osl: str) -> bool:
    """Whether the generated shader reads RSL ``time`` or ``dtime``."""
    return any(GLOBAL_INIT[name] in osl for name in _INITS)


def with_frame_time(osl: str) -> str:
    """``osl`` whose ``time``/``dtime`` come from :data:`TIME_INPUT`/:data:`DTIME_INPUT`
    (unchanged when it reads neither)."""
    header = re.search(r"^shader \w+\($", osl, re.M)
    if header is None or not uses_time(osl):
        return osl
    params = []
    for name, socket in _INITS.items():
        init = GLOBAL_INIT[name]  # the writer's own line, e.g. "g.time = time;"
        if init in osl:
            osl = osl.replace(init, f"g.{name} = {socket};  // the frame's (rsl_bridge.batch)")
            params.append(f'    float {socket} = {_DEFAULT[name]} [[ string label = '
                          f'"{name} (frame)", string help = "{_HELP[name]}" ]],\n')
    cut = header.end() + 1
    return osl[:cut] + "".join(params) + osl[cut:]


def frame_time(frame: int, fps: float) -> float:
    """RSL ``time`` of ``frame`` at ``fps`` frames per second (see the module docstring)."""
    return frame / fps
