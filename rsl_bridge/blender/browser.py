"""The shader library browser inside Blender (bpy): a folder of .sl files as a searchable
list with thumbnails, status for the ones that fail, import on click.

Contract
--------
- ``Scene.rsl_library`` (:class:`RSLLibrary`): the folder, the search text, the entries
  (:class:`RSLLibraryItem`: file, shader, kind, ok, first diagnostic, thumbnail) and the
  progress of the thumbnail renders.
- :func:`start_scan` translates every file at once (library.scan: fast) and fills the
  entries; the thumbnails (library.build_thumbnails: a child bpy process per uncached
  file, cached by content) render in a worker thread that touches no Blender data; a
  timer on the main thread copies its results into the entries, loads them as previews
  and redraws. Without an event loop (bpy module, ``blender -b``) the thumbnails render
  before :func:`start_scan` returns.
- :func:`cache_dir` is the extension's user folder (``thumbnails``) when installed as an
  extension, else library.default_cache_dir().
- The entries shown are filtered with library.search; the list's Import button runs
  ``rsl_bridge.import_shader`` on the entry's file.
"""

from __future__ import annotations

import threading
from pathlib import Path
from typing import Any

import bpy
import bpy.utils.previews
from bpy.props import (
    BoolProperty,
    CollectionProperty,
    FloatProperty,
    IntProperty,
    StringProperty,
)

from . import library

_previews: Any = None
_lock = threading.Lock()
_results: list[library.LibraryEntry] = []
_progress: list[tuple[int, int]] = []
_worker: threading.Thread | None = None


class RSLLibraryItem(bpy.types.PropertyGroup):
    path: StringProperty(name="File", subtype="FILE_PATH")
    shader: StringProperty(name="Shader")
    kind: StringProperty(name="Kind")
    ok: BoolProperty(name="Translates")
    message: StringProperty(name="Diagnostic")
    thumbnail: StringProperty(name="Thumbnail", subtype="FILE_PATH")


class RSLLibrary(bpy.types.PropertyGroup):
    folder: StringProperty(name="Library Folder", subtype="DIR_PATH",
                           options={"PATH_SUPPORTS_BLEND_RELATIVE"},
                           description="A folder of RenderMan shaders (.sl), subfolders "
                           "included")
    search: StringProperty(name="Search", description="Show the entries whose file, shader "
                           "or kind contain every word", options={"TEXTEDIT_UPDATE"})
    items: CollectionProperty(type=RSLLibraryItem)
    active: IntProperty(default=0)
    progress: FloatProperty(name="Thumbnails", min=0.0, max=1.0, subtype="FACTOR")
    status: StringProperty(name="Status")


def cache_dir() -> Path:
    package = __package__.rpartition(".")[0].rpartition(".")[0]  # bl_ext.<repo>.rsl_bridge
    if package.startswith("bl_ext."):
        try:
            return Path(bpy.utils.extension_path_user(package, path="thumbnails", create=True))
        except (ValueError, RuntimeError):
            pass
    return library.default_cache_dir()


def previews() -> Any:
    global _previews
    if _previews is None:
        _previews = bpy.utils.previews.new()
    return _previews


def icon_for(item: RSLLibraryItem) -> int:
    """The preview icon of an entry's thumbnail (0 when it has none)."""
    if not item.thumbnail or not Path(item.thumbnail).is_file():
        return 0
    coll = previews()
    key = Path(item.thumbnail).name
    if key not in coll:
        coll.load(key, item.thumbnail, "IMAGE")
    return coll[key].icon_id


def _fill(lib: RSLLibrary, entries: list[library.LibraryEntry]) -> None:
    by_path = {item.path: item for item in lib.items}
    for e in entries:
        item = by_path.get(e.path)
        if item is None:
            item = lib.items.add()
            item.path = e.path
        item.name, item.shader, item.kind = e.name, e.shader or "", e.kind or ""
        item.ok, item.message, item.thumbnail = e.ok, e.message, e.thumbnail or ""


def _apply_results(lib: RSLLibrary) -> bool:
    """Copy the worker's results into the entries; True when it has finished."""
    with _lock:
        done = list(_results)
        progress = _progress[-1] if _progress else (0, 1)
    _fill(lib, done)
    lib.progress = progress[0] / max(progress[1], 1)
    failed = sum(not item.ok for item in lib.items)
    finished = _worker is None or not _worker.is_alive()
    state = "thumbnails ready" if finished else f"rendering thumbnails {progress[0]}/{progress[1]}"
    lib.status = f"{len(lib.items)} shader(s), {failed} failing; {state}"
    return finished


def _timer(scene_name: str) -> float | None:
    scene = bpy.data.scenes.get(scene_name)
    if scene is None:
        return None
    finished = _apply_results(scene.rsl_library)
    for window in getattr(bpy.context.window_manager, "windows", ()):
        for area in window.screen.areas:
            area.tag_redraw()
    return None if finished else 0.5


def _render_all(items: list, cache: Path, blender: str | None) -> None:
    """The worker thread: renders, touching no Blender data."""
    def progress(done: int, total: int, entry: library.LibraryEntry) -> None:
        with _lock:
            _results.append(entry)
            _progress.append((done, total))

    library.build_thumbnails(items, cache, library.THUMB_SIZE, progress, blender)


def start_scan(scene: bpy.types.Scene) -> str | None:
    """Scan ``scene.rsl_library.folder`` (see the module docstring); an error message or
    None."""
    global _worker
    lib = scene.rsl_library
    folder = Path(bpy.path.abspath(lib.folder)) if lib.folder else None
    if folder is None or not folder.is_dir():
        return f"the library folder '{lib.folder}' is not a folder"
    if _worker is not None and _worker.is_alive():
        return "thumbnails are still rendering; try again when they are done"
    items = library.scan(folder)
    lib.items.clear()
    _fill(lib, [e for e, _tr in items])
    with _lock:
        _results.clear()
        _progress.clear()
    # inside Blender's UI sys.executable has no bpy: the worker then runs in Blender itself
    blender = bpy.app.binary_path or None
    _worker = threading.Thread(target=_render_all, args=(items, cache_dir(), blender),
                               daemon=True)
    _worker.start()
    if bpy.app.background:  # no event loop: nothing would ever run the timer
        _worker.join()
        _apply_results(lib)
    else:
        name = scene.name
        bpy.app.timers.register(lambda: _timer(name), first_interval=0.5)
    return None


def visible(lib: RSLLibrary) -> list[int]:
    """Indices of the entries that match the search text."""
    entries = [library.LibraryEntry(i.path, i.name, i.shader, i.kind) for i in lib.items]
    shown = {id(e) for e in library.search(entries, lib.search)}
    return [k for k, e in enumerate(entries) if id(e) in shown]


CLASSES = (RSLLibraryItem, RSLLibrary)


def register() -> None:
    for cls in CLASSES:
        bpy.utils.register_class(cls)
    bpy.types.Scene.rsl_library = bpy.props.PointerProperty(type=RSLLibrary)


def unregister() -> None:
    global _previews
    if hasattr(bpy.types.Scene, "rsl_library"):
        del bpy.types.Scene.rsl_library
    for cls in reversed(CLASSES):
        if cls.is_registered:
            bpy.utils.unregister_class(cls)
    if _previews is not None:
        bpy.utils.previews.remove(_previews)
        _previews = None
