"""Application handlers of the add-on (bpy): what happens without a button press.

- ``save_pre``: the RSL nodes' source and include paths are re-expressed for the .blend
  being written: ``//``-relative when they lie below its folder, absolute otherwise
  (settings.blend_relative), so a project folder moved as a whole still reloads.

Every handler is ``@persistent`` (it survives loading another file), does nothing while
the add-on is not registered, and :func:`unregister` removes exactly what
:func:`register` added.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import bpy
from bpy.app.handlers import persistent

from .settings import blend_relative, split_paths
from .shader_node import rsl_nodes


def remap_paths(new_blend: str) -> int:
    """Rewrite every RSL node's stored paths for a .blend saved at ``new_blend``; returns
    how many nodes changed. Relative paths are read against the current (old) .blend."""
    base = str(Path(new_blend).resolve().parent) if new_blend else None
    changed = 0
    for material in bpy.data.materials:
        for node in rsl_nodes(material):
            st = getattr(node, "rsl_bridge", None)
            if st is None:
                continue
            path = blend_relative(bpy.path.abspath(st.filepath), base) if st.filepath else ""
            dirs = ";".join(blend_relative(bpy.path.abspath(p), base)
                            for p in split_paths(st.include_dirs))
            if (path, dirs) != (st.filepath, st.include_dirs):
                st.filepath, st.include_dirs = path, dirs
                changed += 1
    return changed


@persistent
def on_save_pre(filepath: Any = None, *_args: Any) -> None:
    """Blender passes the path being written (bpy 5.0: ``(filepath, None)``)."""
    if isinstance(filepath, str) and filepath:
        remap_paths(filepath)


HANDLERS: tuple[tuple[str, Any], ...] = (("save_pre", on_save_pre),)


def register() -> None:
    for name, fn in HANDLERS:
        handlers = getattr(bpy.app.handlers, name)
        if fn not in handlers:
            handlers.append(fn)


def unregister() -> None:
    for name, fn in reversed(HANDLERS):
        handlers = getattr(bpy.app.handlers, name)
        if fn in handlers:
            handlers.remove(fn)
