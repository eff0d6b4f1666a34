"""rsl_bridge inside Blender: the ONLY part of the package that imports bpy.

Importing this package imports nothing from Blender, so bpy-free processes can use
``rsl_bridge.blender.client`` (render in a child process).
:func:`register` / :func:`unregister` load the add-on (``addon.py``: operators, panels,
properties, menus, the FileHandler, preferences) on first use.

Modules (bpy unless marked): render.py (Script node + exact renders), render_worker.py
(the child-process renderer), serve.py (its persistent mode: many tasks per process),
client.py (its caller; no bpy), scenes.py (built-in scenes), lights.py (the light rig from
the scene, drivers),
light_map.py (driver recipes, the ambient rule, the time driver; no bpy), shader_node.py
(text block + Script node, reload), importer.py (the import flow), handlers.py (automatic
light sync, paths re-expressed on save), panel_data.py (what the sidebar shows of a
node's parameters), annotations.py (``#pragma annotation`` hints; no bpy), library.py
(the shader library: scan, thumbnails, cache; no bpy), browser.py (its panel's data and
worker thread), addon.py / operators.py / ui.py / properties.py / preferences.py (the
add-on), settings.py (plain settings, ``//`` paths; no bpy).
"""

from __future__ import annotations


def register() -> None:
    """Register the add-on's classes, menus and properties (needs bpy)."""
    from . import addon

    addon.register()


def unregister() -> None:
    """Unregister everything :func:`register` added, in reverse order."""
    from . import addon

    addon.unregister()
