"""Registration of the add-on (bpy): properties, preferences, operators, then menus and
panels; unregistered in reverse order. ``register()`` also puts bpy's bundled OSL modules
on ``sys.path`` (render.setup_osl_path) so Script nodes get their sockets in bpy-module
mode. Calling ``register()`` twice is harmless (the second call does nothing)."""

from __future__ import annotations

import bpy

from . import handlers, operators, preferences, properties, ui
from .render import setup_osl_path

_registered = False


def register() -> None:
    global _registered
    if _registered:
        return
    setup_osl_path()
    properties.register()
    for cls in preferences.CLASSES + operators.CLASSES:
        bpy.utils.register_class(cls)
    ui.register()
    handlers.register()
    _registered = True


def unregister() -> None:
    global _registered
    if not _registered:
        return
    handlers.unregister()
    ui.unregister()
    for cls in reversed(preferences.CLASSES + operators.CLASSES):
        bpy.utils.unregister_class(cls)
    properties.unregister()
    _registered = False
