"""Generated OSL as a Cycles Script node, and exact renders of it (bpy only).

Contract
--------
- :func:`setup_osl_path` puts the folder bundled with bpy that holds ``oslquery`` and its
  OpenImageIO FIRST on ``sys.path`` (docs/cycles.md "Installing"): without it
  ``cycles.osl.update_script_node`` creates no sockets in bpy-module mode. Every entry
  point here calls it; it refuses to run when the PyPI OpenImageIO is already loaded.
- :func:`compile_script_node` compiles an INTERNAL script node with Cycles' own
  ``update_script_node`` (sockets: identifier = OSL parameter name, name = its ``label``
  metadata, i.e. the RSL name) and raises :class:`OSLCompileError` carrying oslc's
  messages (captured from the C-level stdout/stderr) when it fails.
- :func:`make_script_material` builds a new material: a text block with the OSL, a Script
  node, wired to the Material Output by shader kind (surface: ``Cout`` -> Surface;
  displacement: ``Dout`` -> Displacement, ``displacement_method = 'DISPLACEMENT'``, and a
  grey diffuse surface). On a compile error it removes what it made, then raises.
- :func:`link_uv_maps` feeds the writer's ``rsl_uv_in`` / ``rsl_st_in`` inputs (RSL u,v
  and s,t) from UV Map nodes, so a map that is not the active render one still reaches
  the shader (rsl_bridge.blender.scenes: the patch's ``st`` is the active render map).
- :func:`render_osl` builds a built-in scene (rsl_bridge.scenes, lit by the rig) or opens a
  .blend, puts the shader on the scene's mesh object, renders with the exact-comparison
  settings (rsl_bridge.blender.scenes.configure_exact_render) at ``samples`` and returns
  the passes as float32 arrays (row 0 = the top row) plus the render time in seconds.

Non-goals: GPU rendering, external (file) script nodes, keeping the scene that was there
before :func:`render_osl` (it replaces the current file).
"""

from __future__ import annotations

import contextlib
import os
import re
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import bpy

from .. import scenes as data
from ..kinds import DISPLACEMENT_SOCKET, MATERIAL_INPUT, OUTPUT_SOCKETS
from ..rig import Rig
from .coordsys import apply_coordsys

_PASS_NAMES = ("Position", "Normal", "UV", "Depth")


class OSLCompileError(RuntimeError):
    """Cycles' OSL compiler rejected the text; ``messages`` holds what oslc printed."""

    def __init__(self, messages: str, name: str = "shader") -> None:
        self.messages = messages.strip()
        self.name = name
        super().__init__(f"OSL compilation of {name!r} failed:\n{self.messages}")


def bundled_site_packages() -> str:
    """The folder of bpy's own Python modules (oslquery, OpenImageIO 3.0)."""
    return bpy.utils.resource_path("LOCAL") + "/python/lib/python3.11/site-packages"


def setup_osl_path() -> str:
    """Put :func:`bundled_site_packages` first on ``sys.path`` (idempotent); returns it.

    Raises RuntimeError when an OpenImageIO other than the bundled one is already imported
    (oslquery then fails to convert parameter types: docs/cycles.md)."""
    site = bundled_site_packages()
    if sys.path[:1] != [site]:
        with contextlib.suppress(ValueError):
            sys.path.remove(site)
        sys.path.insert(0, site)
    loaded = sys.modules.get("OpenImageIO")
    origin = getattr(loaded, "__file__", None) or ""
    if loaded is not None and origin and not os.path.realpath(origin).startswith(
        os.path.realpath(site)
    ):
        raise RuntimeError(
            f"a second OpenImageIO ({origin}) is loaded in this bpy process; Cycles' "
            "oslquery only works with the one bundled with bpy: do not import the PyPI "
            "OpenImageIO where bpy is imported"
        )
    return site


def _flush_c_stdio() -> None:
    """fflush(NULL): C stdio buffers (oslc prints through them) reach the descriptors."""
    with contextlib.suppress(Exception):
        import ctypes

        ctypes.CDLL(None).fflush(None)


@contextlib.contextmanager
def capture_output() -> Iterator[list[str]]:
    """Capture what C code writes to file descriptors 1 and 2 (oslc's errors); the text
    is appended to the yielded list when the block ends."""
    out: list[str] = []
    _flush_c_stdio()
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), 1)
        os.dup2(tmp.fileno(), 2)
        try:
            yield out
        finally:
            _flush_c_stdio()
            sys.stdout.flush()
            sys.stderr.flush()
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])
            tmp.seek(0)
            out.append(tmp.read().decode("utf-8", "replace"))


def _clean_messages(text: str) -> str:
    """oslc's lines without the temporary file's path (which means nothing to a user)."""
    return re.sub(r"/\S*?tmp\w*\.osl:", "<osl>:", text)


def compile_script_node(node: bpy.types.Node) -> list[tuple[str, str]]:
    """Compile INTERNAL script node ``node`` and (re)create its sockets with Cycles'
    ``update_script_node``; returns the (level, message) reports. Sockets whose identifier
    and type survive keep their value and links. Raises :class:`OSLCompileError`."""
    setup_osl_path()
    import cycles.osl

    reports: list[tuple[str, str]] = []

    def report(levels: set[str], message: str) -> None:
        reports.append((next(iter(levels), "INFO"), message))

    with capture_output() as printed:
        ok = cycles.osl.update_script_node(node, report)
    if not ok:
        name = node.script.name if node.script is not None else node.name
        text = _clean_messages("".join(printed)) or "\n".join(m for _, m in reports)
        raise OSLCompileError(text, name)
    return reports


def output_socket_name(shader_kind: str) -> str:
    """``Cout`` or ``Dout`` for a shader kind (surface, displacement, light)."""
    try:
        return OUTPUT_SOCKETS[shader_kind][0]
    except KeyError:
        raise ValueError(f"no Blender output for a {shader_kind!r} shader") from None


def shader_kind_of(osl_text: str) -> str:
    """The kind of a generated shader from its output parameter."""
    return "displacement" if re.search(rf"\boutput\s+vector\s+{DISPLACEMENT_SOCKET}\b", osl_text) else "surface"


def material_output(tree: bpy.types.NodeTree) -> bpy.types.Node:
    """The Material Output Cycles renders (created when there is none)."""
    out = tree.get_output_node("CYCLES")
    if out is None:
        out = tree.nodes.new("ShaderNodeOutputMaterial")
        out.is_active_output = True
    return out


def link_to_output(material: bpy.types.Material, node: bpy.types.Node, shader_kind: str) -> str:
    """Wire ``node``'s output to the Material Output by kind; returns the input's name.
    Displacement also sets ``displacement_method = 'DISPLACEMENT'`` (docs/cycles.md: 'BUMP' shows
    no effect from an OSL displacement output)."""
    tree = material.node_tree
    socket = output_socket_name(shader_kind)
    target = MATERIAL_INPUT[socket]
    out = material_output(tree)
    tree.links.new(node.outputs[socket], out.inputs[target])
    if target == "Displacement":
        material.displacement_method = "DISPLACEMENT"
    return target


def add_grey_surface(material: bpy.types.Material) -> None:
    """A grey Diffuse BSDF on an unlinked Surface (a displacement shader's material)."""
    tree = material.node_tree
    out = material_output(tree)
    if out.inputs["Surface"].is_linked:
        return
    bsdf = tree.nodes.new("ShaderNodeBsdfDiffuse")
    bsdf.inputs["Color"].default_value = (0.8, 0.8, 0.8, 1.0)
    bsdf.location = (out.location.x - 250, out.location.y + 200)
    tree.links.new(bsdf.outputs["BSDF"], out.inputs["Surface"])


#: Script-node inputs the writer declares for RSL u,v and s,t, and the UV map each wants.
UV_INPUTS = (("rsl_uv_in", data.UV_MAP), ("rsl_st_in", data.ST_MAP))


def link_uv_maps(material: bpy.types.Material, node: bpy.types.Node,
                 objects: list[bpy.types.Object]) -> list[str]:
    """Feed the writer's ``rsl_uv_in`` / ``rsl_st_in`` inputs from UV Map nodes (Cycles
    exports a UV map that is not the active render map only when a node asks for it):
    u, v from the map named ``UVMap`` (else the first map), s, t from ``st`` when a mesh
    has one. Inputs the user already linked are left alone. Returns the maps linked."""
    tree = material.node_tree
    names = [layer.name for obj in objects if obj.type == "MESH"
             for layer in obj.data.uv_layers]
    linked = []
    for row, (identifier, wanted) in enumerate(UV_INPUTS):
        socket = next((s for s in node.inputs if s.identifier == identifier), None)
        if socket is None or socket.is_linked:
            continue
        uv_name = wanted if wanted in names else (names[0] if names and row == 0 else None)
        if uv_name is None:
            continue
        uv = tree.nodes.new("ShaderNodeUVMap")
        uv.uv_map = uv_name
        uv.label = f"RSL {'u, v' if row == 0 else 's, t'}"
        uv.location = (node.location.x - 220, node.location.y - 120 * row)
        tree.links.new(uv.outputs["UV"], socket)
        linked.append(uv_name)
    return linked


def new_script_node(
    tree: bpy.types.NodeTree, text: bpy.types.Text, name: str = "RSL"
) -> bpy.types.Node:
    """An INTERNAL Script node running ``text`` (not compiled yet)."""
    node = tree.nodes.new("ShaderNodeScript")
    node.mode = "INTERNAL"
    node.script = text
    node.name = node.label = name
    return node


def make_script_material(
    name: str, osl_text: str, shader_kind: str | None = None
) -> tuple[bpy.types.Material, bpy.types.Node]:
    """A new material ``name`` whose Script node runs ``osl_text`` (an internal text
    block ``<name>.osl``), compiled, wired to the Material Output by ``shader_kind``
    (default: from the text). Raises :class:`OSLCompileError` and leaves nothing behind."""
    kind = shader_kind or shader_kind_of(osl_text)
    output_socket_name(kind)  # reject unknown kinds before creating anything
    material = bpy.data.materials.new(name)
    # emission() carries RSL's shading result, not light: never sample it as a lamp
    material.cycles.emission_sampling = "NONE"
    text = bpy.data.texts.new(f"{name}.osl")
    text.from_string(osl_text)
    tree = material.node_tree
    tree.nodes.clear()
    out = tree.nodes.new("ShaderNodeOutputMaterial")
    out.location = (300, 0)
    node = new_script_node(tree, text, name)
    try:
        compile_script_node(node)
    except Exception:
        bpy.data.materials.remove(material)
        bpy.data.texts.remove(text)
        raise
    link_to_output(material, node, kind)
    if kind == "displacement":
        add_grey_surface(material)
    return material, node


# --- rendering -------------------------------------------------------------------------------


def open_scene(
    scene: str | Path, rig: Rig | None = None, resolution: int = data.DEFAULT_RESOLUTION
) -> bpy.types.Scene:
    """A built-in scene by name (built with ``rig``), or a .blend file (its lights replaced
    by ``rig`` when one is given), set up for exact renders at ``resolution`` squared."""
    from . import scenes

    if str(scene) in data.SCENE_NAMES:
        return scenes.build_scene(str(scene), rig, resolution)
    path = Path(scene)
    if path.suffix != ".blend" or not path.is_file():
        raise FileNotFoundError(
            f"no scene {str(scene)!r}: expected one of {', '.join(data.SCENE_NAMES)} or a "
            ".blend file"
        )
    bpy.ops.wm.open_mainfile(filepath=str(path.resolve()), load_ui=False)
    current = bpy.context.scene
    if rig is not None:
        for obj in [o for o in current.objects if o.type == "LIGHT"]:
            bpy.data.objects.remove(obj)
        scenes.add_rig(current, rig)
    scenes.configure_exact_render(current, resolution, resolution)
    return current


def shaded_object(scene: bpy.types.Scene) -> bpy.types.Object:
    """The object a test shader goes on: the one named after the built-in scene the file
    was made from, else the first mesh (by name)."""
    from .scenes import SCENE_PROPERTY

    name = scene.get(SCENE_PROPERTY)
    obj = scene.objects.get(name) if isinstance(name, str) else None
    if obj is None:
        meshes = sorted((o for o in scene.objects if o.type == "MESH"), key=lambda o: o.name)
        if not meshes:
            raise ValueError(f"scene {scene.name!r} has no mesh object to shade")
        obj = meshes[0]
    return obj


def assign_material(obj: bpy.types.Object, material: bpy.types.Material) -> None:
    """``material`` in every slot of ``obj`` (one slot when it has none). A displacement
    method the old material had is kept (the displace scene's 'DISPLACEMENT')."""
    slots = obj.material_slots
    if not slots:
        obj.data.materials.append(material)
        return
    for slot in slots:
        old = slot.material
        if old is not None and old.displacement_method != "BUMP":
            material.displacement_method = old.displacement_method
        slot.material = material


def set_passes(scene: bpy.types.Scene, on: bool) -> None:
    layer = scene.view_layers[0]
    layer.use_pass_position = layer.use_pass_normal = on
    layer.use_pass_uv = layer.use_pass_z = on


def render_osl(
    osl_text: str,
    scene_name_or_blend: str | Path,
    rig: Rig | None = None,
    resolution: int = 64,
    samples: int = 1,
    out_path: str | Path | None = None,
    passes: bool = True,
    *,
    shader_kind: str | None = None,
    material_name: str = "RSL shader",
    prepare: Callable[[bpy.types.Scene, bpy.types.Object], None] | None = None,
    filter_width: float | None = None,
    volume: dict[str, Any] | None = None,
    interior: dict[str, Any] | None = None,
    max_bounces: int | None = None,
) -> dict[str, Any]:
    """Render ``osl_text`` on a scene (see the module docstring).

    Returns ``{"combined": (H, W, 4), "Position", "Normal", "UV", "Depth": (H, W, C)
    (when ``passes``), "seconds": the render's wall time, "compile_seconds",
    "setup_seconds", "path": the EXR}``. ``out_path`` defaults to a temporary file that
    is kept. ``prepare(scene, obj)`` runs just before rendering (tests move lights).
    ``filter_width``: the pixel filter's width in pixels (None: the exact 0.01).
    ``volume``: ``{"sigma", "background"}``, the atmosphere's Cycles volume
    (scenes.add_volume); ``interior``: the same kind of medium inside the shaded
    object, its material's Volume output (scenes.add_interior). ``max_bounces``: Cycles'
    bounce limit (0: direct light only; None keeps the scene's)."""
    from . import scenes

    start = time.perf_counter()
    setup_osl_path()
    scene = open_scene(scene_name_or_blend, rig, resolution)
    scene.cycles.samples = max(1, int(samples))
    if filter_width is not None:
        scene.cycles.filter_width = float(filter_width)
    if max_bounces is not None:
        scene.cycles.max_bounces = int(max_bounces)
    set_passes(scene, passes)
    obj = shaded_object(scene)
    if volume is not None:  # (after choosing the object: the box is a mesh too)
        scenes.add_volume(scene, float(volume["sigma"]), tuple(volume["background"]),
                          volume.get("osl"))
    compiled = time.perf_counter()
    material, node = make_script_material(material_name, osl_text, shader_kind)
    compile_seconds = time.perf_counter() - compiled
    if interior is not None:
        scenes.add_interior(scene, material, float(interior["sigma"]),
                            tuple(interior["background"]), interior.get("osl"))
    assign_material(obj, material)
    link_uv_maps(material, node, [obj])
    if prepare is not None:
        prepare(scene, obj)
    spaces = apply_coordsys(node, scene)  # named coordinate systems (blender/coordsys.py)
    if out_path is None:
        fd, name = tempfile.mkstemp(prefix="rsl_bridge_", suffix=".exr")
        os.close(fd)
        out_path = name
    setup_seconds = time.perf_counter() - start
    t0 = time.perf_counter()
    path = scenes.render(out_path, scene)
    seconds = time.perf_counter() - t0
    layers = scenes.read_passes(path)
    result: dict[str, Any] = {"combined": layers["Combined"]}
    if passes:
        result.update({k: layers[k] for k in _PASS_NAMES if k in layers})
    result.update(
        seconds=seconds, compile_seconds=compile_seconds, setup_seconds=setup_seconds,
        path=str(path), camera=camera_data(scene), coordsys=spaces,
    )
    return result


def camera_data(scene: bpy.types.Scene) -> dict[str, Any] | None:
    """The scene camera as ``scenes.Camera`` fields (for the reference on a .blend)."""
    cam = scene.camera
    if cam is None:
        return None
    m = cam.matrix_world
    return {"location": list(m.translation), "direction": list(-m.col[2].xyz),
            "up": list(m.col[1].xyz), "lens_mm": float(cam.data.lens),
            "sensor_mm": float(cam.data.sensor_width)}


def save_png(path: str | Path, rgba: Any) -> Path:
    """Write a linear (H, W, 3|4) float image as an 8-bit sRGB PNG with the OpenImageIO
    bundled with bpy (the 'Standard' view transform does the same encoding)."""
    from ..imageio import write_png

    setup_osl_path()
    import OpenImageIO

    return write_png(path, rgba, OpenImageIO)
