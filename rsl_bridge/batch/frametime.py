"""RSL ``time`` and ``dtime`` that follow the frame of an animation render.

Cycles' own OSL ``time`` is the ray's time inside the shutter (0.5 in a still render),
not the frame's, so the translator gives a shader that reads RSL ``time``/``dtime`` two
inputs instead (``kinds.TIME_SOCKET`` = ``rsl_time_in``, default 0.5, and
``kinds.DTIME_SOCKET`` = ``rsl_dtime_in``, default 0), which the renderer sets per frame:

- ``time`` = the frame's time in seconds, ``frame / fps`` with Blender's frame rate
  (``scene.render.fps / scene.render.fps_base``; built-in scenes: 24 fps). Frame 0 is
  time 0, frame 24 is 1 s at 24 fps. It is the same for every sample of the frame.
- ``dtime`` = the shutter length in seconds: ``motion_blur_shutter / fps`` when the
  scene has motion blur on, else 0.

Stills (no frames) keep the default 0.5, as ``rsl-bridge render`` and ``compare`` do.
The add-on drives the same input from the scene's frame. This module is text only (no bpy).
"""

from __future__ import annotations

from ..kinds import DTIME_SOCKET as DTIME_INPUT
from ..kinds import TIME_SOCKET as TIME_INPUT

__all__ = ["DTIME_INPUT", "TIME_INPUT", "frame_time", "uses_time"]


def uses_time(osl: str) -> bool:
    """Whether the generated shader reads RSL ``time`` or ``dtime`` (has their inputs)."""
    return f"float {TIME_INPUT} =" in osl or f"float {DTIME_INPUT} =" in osl


def frame_time(frame: int, fps: float) -> float:
    """RSL ``time`` of ``frame`` at ``fps`` frames per second (see the module docstring)."""
    return frame / fps
