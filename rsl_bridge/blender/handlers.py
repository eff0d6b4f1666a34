"""Application handlers of the add-on (bpy): what happens without a button press.

- ``save_pre``: the RSL nodes' source and include paths are re-expressed for the .blend
  being written: ``//``-relative when they lie below its folder, absolute otherwise
  (settings.blend_relative), so a project folder moved as a whole still reloads.
- ``depsgraph_update_post``: lights that stay in sync. When an update touches a light, a
  collection or the scene, the scene's *rig signature* (:func:`rig_signature`: each
  rendered light's name, type and RSL settings, and the world) is compared with the one
  last seen; when it changed (a light added, deleted, hidden from renders, or given
  another type or RSL light shader) every RSL node is re-translated for the new rig
  (importer.sync_lights), as Sync Lights does. Moving, recolouring or dimming a light
  changes no signature: drivers carry those. The sync runs from a timer on the main
  thread, at most once per :data:`THROTTLE_S`, postponed while a render job runs (never
  in a render thread); without an event loop (bpy module, ``blender -b``: timers never
  fire) it runs at once from the handler, again not during a render. The scene property
  ``rsl_auto_sync`` turns it off; the Sync Lights operator stays for scripts.
- ``load_post``, ``undo_post``, ``redo_post``: the signatures are recorded again without a
  sync (a loaded file, and an undo step, bring their nodes and lights back together);
  after a load, the RSL nodes that read a packed texture whose file is gone are
  re-translated with the packed bytes written out (texture_files.restore_packed).

Every handler is ``@persistent`` (it survives loading another file), does nothing while
the add-on is not registered, and :func:`unregister` removes exactly what
:func:`register` added.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import bpy
from bpy.app.handlers import persistent

from .settings import blend_relative, split_paths
from .shader_node import rsl_nodes

#: Seconds between a light change and the automatic sync (changes in between coalesce).
THROTTLE_S = 0.3
#: The last rig signature seen per scene (by name), and the scenes waiting for a sync.
_seen: dict[str, tuple] = {}
_pending: set[str] = set()
_busy = False
#: What the last automatic sync did (for the panel and for scripts): (scene, message).
last_sync: list[tuple[str, str]] = []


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


def rig_signature(scene: bpy.types.Scene) -> tuple:
    """What decides the shape of the scene's rig (which lights, of which shader), not the
    values that drivers carry."""
    from .lights import rendered_lights, world_background

    lights = []
    for obj in rendered_lights(scene):
        pg = getattr(obj, "rsl_light", None)
        lights.append((obj.name, obj.data.type, getattr(pg, "shader", ""),
                       getattr(pg, "category", ""), bool(getattr(pg, "shadows", False)),
                       tuple(p.name for p in getattr(pg, "params", ())),
                       str(obj.get("rsl_shader", ""))))
    world = scene.world
    bg = world_background(world) if world is not None else None
    return (tuple(lights), world.name if world else None, bg.name if bg else None)


def _touches_lights(depsgraph: Any) -> bool:
    for update in depsgraph.updates:
        ident = update.id
        if isinstance(ident, bpy.types.Light | bpy.types.Collection | bpy.types.Scene
                      | bpy.types.World):
            return True
        if isinstance(ident, bpy.types.Object) and ident.type == "LIGHT":
            return True
    return False


def _rendering() -> bool:
    return bool(bpy.app.is_job_running("RENDER"))


def sync_scene(scene_name: str) -> int:
    """Re-translate every RSL node for the named scene's lights now; returns how many."""
    global _busy
    from .importer import Log, sync_lights
    from .preferences import search_paths

    scene = bpy.data.scenes.get(scene_name)
    if scene is None or not any(rsl_nodes(m) for m in bpy.data.materials):
        return 0
    _busy = True
    try:
        log = Log()
        context = bpy.context
        if context.scene != scene:
            with context.temp_override(scene=scene):
                done = sync_lights(context, search_paths(context), log)
        else:
            done = sync_lights(context, search_paths(context), log)
    finally:
        _busy = False
    last_sync.append((scene_name, log.items[-1][1] if log.items else ""))
    for level, message in log.items:
        if level != "INFO":
            print(f"rsl_bridge: automatic light sync: {message}", file=sys.stderr)
    return done


def _flush() -> float | None:
    """The timer: sync the pending scenes, or try again after a running render."""
    if _rendering():
        return 0.5
    while _pending:
        sync_scene(_pending.pop())
    return None


def _schedule(scene_name: str) -> None:
    _pending.add(scene_name)
    if bpy.app.background:  # no event loop: timers would never fire
        if not _rendering():
            _flush()
    elif not bpy.app.timers.is_registered(_flush):
        bpy.app.timers.register(_flush, first_interval=THROTTLE_S)


@persistent
def on_depsgraph_update(scene: Any, depsgraph: Any = None) -> None:
    if _busy or depsgraph is None or not getattr(scene, "rsl_auto_sync", False):
        return
    if not _touches_lights(depsgraph):
        return
    signature = rig_signature(scene)
    previous = _seen.get(scene.name)
    _seen[scene.name] = signature
    if previous is not None and previous != signature:
        _schedule(scene.name)


def remember_scenes() -> None:
    """Record every scene's signature without syncing (after loading a file)."""
    _seen.clear()
    _pending.clear()
    for scene in bpy.data.scenes:
        _seen[scene.name] = rig_signature(scene)


def restore_textures() -> int:
    """Re-translate the RSL nodes whose packed textures' files are gone (texture_files)."""
    from .importer import Log
    from .preferences import search_paths
    from .texture_files import restore_packed

    log = Log()
    done = restore_packed(bpy.context, search_paths(bpy.context), log)
    for level, message in log.items:
        if level != "INFO":
            print(f"rsl_bridge: packed textures: {message}", file=sys.stderr)
    return done


@persistent
def on_undo_redo(*_args: Any) -> None:
    remember_scenes()


@persistent
def on_load_post(*_args: Any) -> None:
    remember_scenes()
    restore_textures()


HANDLERS: tuple[tuple[str, Any], ...] = (("save_pre", on_save_pre),
                                         ("depsgraph_update_post", on_depsgraph_update),
                                         ("load_post", on_load_post),
                                         ("undo_post", on_undo_redo),
                                         ("redo_post", on_undo_redo))


def register() -> None:
    for name, fn in HANDLERS:
        handlers = getattr(bpy.app.handlers, name)
        if fn not in handlers:
            handlers.append(fn)
    if isinstance(bpy.data, bpy.types.BlendData):  # not while Blender is still starting
        remember_scenes()


def unregister() -> None:
    for name, fn in reversed(HANDLERS):
        handlers = getattr(bpy.app.handlers, name)
        if fn in handlers:
            handlers.remove(fn)
    if bpy.app.timers.is_registered(_flush):
        bpy.app.timers.unregister(_flush)
    _pending.clear()
