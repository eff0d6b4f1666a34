"""Registration of the add-on (bpy): properties, preferences, operators, then menus and
panels; unregistered in reverse order. ``register()`` also puts bpy's bundled OSL modules
on ``sys.path`` (render.setup_osl_path) so Script nodes get their sockets in bpy-module
mode. Calling ``register()`` twice is harmless (the second call does nothing).

Two copies of the add-on (say the installed extension and a source checkout's
``rsl_bridge.register()``) share the class and property names: the first copy registered
wins, a later one stays inactive (with a message on stderr), and each copy's
``unregister()`` removes only what it registered itself, so disabling either never raises."""

from __future__ import annotations

import sys

import bpy

from . import browser, handlers, operators, preferences, properties, ui
from .render import setup_osl_path

_registered = False


def other_copy() -> str | None:
    """The module of another copy of the add-on whose operators are registered, if any."""
    cls = getattr(bpy.types, "RSL_BRIDGE_OT_import_shader", None)
    module = getattr(cls, "__module__", None) if cls is not None else None
    return module if module and module != operators.__name__ else None


def register() -> None:
    global _registered
    if _registered:
        return
    other = other_copy()
    if other is not None:
        print(f"rsl_bridge: another copy of the add-on is registered ({other}); this copy "
              f"({__name__}) stays inactive. Disable one of them.", file=sys.stderr)
        return
    setup_osl_path()
    properties.register()
    browser.register()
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
        if cls.is_registered:
            bpy.utils.unregister_class(cls)
    browser.unregister()
    properties.unregister()
    _registered = False
