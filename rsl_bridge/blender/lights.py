"""The light rig from a Blender scene, and the drivers that keep a Script node's light
sockets in step with the lights (bpy).

Contract
--------
:func:`rig_from_scene` reads every light object that renders (``hide_render`` off, in a
collection that is neither hidden from renders nor excluded from the view layer), in
name order, and the world:

- POINT -> ``pointlight``, SUN -> ``distantlight``, SPOT -> ``spotlight``, AREA ->
  ``arealight`` (a DISK or ELLIPSE as the rectangle of its area, W4009), sampled at the
  panel's ``samples`` points (rsl_bridge.rig's ``from_blender_*`` conversions);
- an object whose RSL light panel (``obj.rsl_light``) names a standard light (e.g.
  ``shadowspot``) or an RSL light shader file uses that, with the panel's parameter values
  (a standard light that does not fit the light's type, a ``shadowspot`` on a Point
  light, is warning W4005 and the type's own shader is used);
  the ``rsl_shader`` / ``rsl_category`` / ``rsl_shadows`` / ``rsl_extra`` custom properties
  that rsl_bridge.blender.scenes writes are read the same way when the panel is empty;
- the world colour (the Background node feeding the World Output, else ``world.color``)
  -> an ``ambientlight`` named ``world``; for a physical-mode shader its intensity is 0
  (Cycles' world lights the closures itself: light_map.AMBIENT_RULE).

Light names are the object names made OSL-safe and unique (``Point.001`` -> ``Point_001``),
so socket ``<name>_<param>`` is stable while the object keeps its name. It returns the
rig and a :class:`~rsl_bridge.blender.light_map.Binding` per light. :func:`drive_sockets`
puts the drivers of light_map.py on a Script node's light sockets (replacing the ones it
put there before), :func:`drive_time` ties the node's RSL ``time`` input to the frame;
:func:`push_panel_value` copies a value edited in a light's RSL panel
into the sockets that stand for it (drivers cannot read add-on properties: light_map.py).
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Iterable
from typing import Any

import bpy

from ..diagnostics import Reporter
from ..ir.lights import sanitize, socket_params
from ..pipeline import light_shaders
from ..rig import (
    STANDARD_LIGHTS,
    Light,
    ParamValue,
    Rig,
    from_blender_area,
    from_blender_point,
    from_blender_spot,
    from_blender_sun,
    from_blender_world,
)
from .light_map import TIME_SOCKET, VALUE_PROPERTY, Binding, DriverSpec, driver_specs, time_spec
from .settings import find_shader

WORLD_LIGHT = "world"
_COMPATIBLE = {"SPOT": ("spotlight", "shadowspot"), "POINT": ("pointlight",),
               "AREA": ("arealight", "pointlight"), "SUN": ("distantlight",)}


def _unique(name: str, taken: set[str]) -> str:
    base = sanitize(name)
    out, n = base, 2
    while out in taken:
        out, n = f"{base}_{n}", n + 1
    taken.add(out)
    return out


def _direction(obj: bpy.types.Object) -> tuple[float, float, float]:
    """The object's world -Z axis, as the drivers compute it (light_map.MINUS_Z_AXIS)."""
    rx, ry, rz = obj.matrix_world.to_euler("XYZ")
    sx, cx, sy, cy = math.sin(rx), math.cos(rx), math.sin(ry), math.cos(ry)
    sz, cz = math.sin(rz), math.cos(rz)
    return (-(cz * sy * cx + sz * sx), -(sz * sy * cx - cz * sx), -(cy * cx))


def _area_light(obj: bpy.types.Object, name: str, reporter: Reporter | None) -> Light:
    """An AREA light as an ``arealight``: a disk or an ellipse (not sampled as such) as
    the rectangle of the same area and aspect, W4009."""
    lamp = obj.data
    w = lamp.size
    h = lamp.size_y if lamp.shape in ("RECTANGLE", "ELLIPSE") else lamp.size
    if lamp.shape in ("DISK", "ELLIPSE"):
        side = math.sqrt(math.pi) / 2  # a disk of diameter d has the area of a square of d*side
        w, h = w * side, h * side
        if reporter is not None:
            reporter.report("W4009", light=obj.name, shape=lamp.shape.lower())
    x_axis = tuple(obj.matrix_world.to_3x3().normalized().col[0])
    samples = _extra(obj).get("samples")
    return from_blender_area(lamp.energy, lamp.color, tuple(obj.matrix_world.translation),
                             name, _direction(obj), x_axis, (w, h),
                             float(samples) if isinstance(samples, int | float) else 16.0)


def panel_values(obj: bpy.types.Object) -> dict[str, tuple[str, ParamValue]]:
    """The RSL light panel's parameters: name -> (RSL type, value)."""
    pg = getattr(obj, "rsl_light", None)
    out: dict[str, tuple[str, ParamValue]] = {}
    for p in getattr(pg, "params", ()):
        value = getattr(p, VALUE_PROPERTY.get(p.kind, "value_float"))
        out[p.name] = (p.kind, value if isinstance(value, str | float) else tuple(value))
    return out


def _extra(obj: bpy.types.Object) -> dict[str, ParamValue]:
    raw = obj.get("rsl_extra")
    try:
        extra = json.loads(raw) if isinstance(raw, str) else {}
    except ValueError:
        extra = {}
    return {k: tuple(v) if isinstance(v, list) else v for k, v in extra.items()}


def _shader_choice(obj: bpy.types.Object, search: list[str],
                   reporter: Reporter | None = None) -> str | None:
    """The panel's (or the custom property's) light shader, when it applies; a standard
    shader that does not fit the light's type is W4005 (the type's own shader is used)."""
    pg = getattr(obj, "rsl_light", None)
    chosen = (getattr(pg, "shader", "") or "").strip() or str(obj.get("rsl_shader", ""))
    if chosen.endswith(".sl"):
        base = bpy.path.abspath("//") if bpy.data.filepath else None
        found = find_shader(bpy.path.abspath(chosen), search, base)
        return str(found) if found else chosen
    fits = _COMPATIBLE.get(obj.data.type, ())
    if chosen in STANDARD_LIGHTS and chosen in fits:
        return chosen
    if chosen and reporter is not None:
        reporter.report("W4005", light=obj.name, shader=chosen, kind=obj.data.type,
                        used=fits[0] if fits else "pointlight",
                        fits=", ".join(k for k, v in _COMPATIBLE.items() if chosen in v)
                        or "none (not a standard light)")
    return None


def light_from_object(
    obj: bpy.types.Object, name: str, search: list[str], reporter: Reporter | None = None
) -> tuple[Light, Binding]:
    """The rig light for a light object (see the module docstring)."""
    lamp = obj.data
    loc = tuple(obj.matrix_world.translation)
    kind = lamp.type
    if kind == "SUN":
        light = from_blender_sun(lamp.energy, lamp.color, _direction(obj), name, loc)
    elif kind == "SPOT":
        light = from_blender_spot(lamp.energy, lamp.color, loc, _direction(obj),
                                  lamp.spot_size, lamp.spot_blend, name)
    elif kind == "AREA":
        light = _area_light(obj, name, reporter)
    else:
        light = from_blender_point(lamp.energy, lamp.color, loc, name)
    shader = _shader_choice(obj, search, reporter)
    panel = panel_values(obj)
    extra = _extra(obj)
    if shader is not None and shader.endswith(".sl"):
        params: dict[str, ParamValue] = {**extra, "from": loc}
        params["to"] = tuple(a + b for a, b in zip(loc, _direction(obj), strict=True))
        light = Light(name, shader, params)
    elif shader == "pointlight" and kind == "AREA":  # chosen in the panel: the old stand-in
        light = from_blender_point(lamp.energy, lamp.color, loc, name)
    elif shader is not None:
        light.shader = shader
        light.params.update({k: v for k, v in extra.items() if k in STANDARD_LIGHTS[shader]})
    elif kind == "SPOT":
        light.params.update({k: v for k, v in extra.items() if k == "beamdistribution"})
    for key, (_ty, value) in panel.items():
        if key not in ("from", "to"):
            light.params[key] = value
    pg = getattr(obj, "rsl_light", None)
    light.category = getattr(pg, "category", "") or str(obj.get("rsl_category", ""))
    light.shadows = bool(getattr(pg, "shadows", False) or obj.get("rsl_shadows", False))
    binding = Binding(name, light.shader, obj.name, kind,
                      panel={k: ty for k, (ty, _v) in panel.items()})
    return light, binding


def world_background(world: bpy.types.World) -> bpy.types.Node | None:
    """The Background node (inputs unlinked) feeding the world's output, if any."""
    tree = world.node_tree
    out = tree.get_output_node("CYCLES") if tree is not None else None
    if out is None or not out.inputs["Surface"].is_linked:
        return None
    node = out.inputs["Surface"].links[0].from_node
    if node.bl_idname != "ShaderNodeBackground":
        return None
    if node.inputs[0].is_linked or node.inputs[1].is_linked:
        return None
    return node


def light_from_world(world: bpy.types.World, name: str,
                     mode: str = "exact") -> tuple[Light, Binding]:
    """The world as RSL's ambient light (exact mode); in physical mode the same light with
    intensity 0, since Cycles' world lights the closures itself (light_map.AMBIENT_RULE)."""
    bg = world_background(world)
    if bg is not None:
        color = tuple(bg.inputs[0].default_value)[:3]
        light = from_blender_world(color, bg.inputs[1].default_value, name)
    else:
        light = from_blender_world(tuple(world.color), 1.0, name)
    off = mode == "physical"
    if off:
        light.params["intensity"] = 0.0
    return light, Binding(name, "ambientlight", None, "WORLD", bg.name if bg else None,
                          ambient_off=off)


def rig_from_scene(
    scene: bpy.types.Scene, search: list[str] | None = None, mode: str = "exact",
    reporter: Reporter | None = None
) -> tuple[Rig, dict[str, Binding]]:
    """The scene's lights as a rig, and where each light came from (by rig name), for a
    shader translated in ``mode`` (the world's ambient light depends on it); warnings
    (W4005: a light's RSL shader that does not fit its type) go to ``reporter``."""
    taken: set[str] = set()
    rig = Rig()
    bindings: dict[str, Binding] = {}
    for obj in rendered_lights(scene):
        light, binding = light_from_object(obj, _unique(obj.name, taken), search or [],
                                           reporter)
        rig.lights.append(light)
        bindings[light.name] = binding
    if scene.world is not None:
        light, binding = light_from_world(scene.world, _unique(WORLD_LIGHT, taken), mode)
        rig.lights.append(light)
        bindings[light.name] = binding
    return rig, bindings


def _render_collections(scene: bpy.types.Scene) -> set[str]:
    """Names of the collections whose objects render: not hidden from renders (camera
    icon), not excluded from the scene's first view layer, and every parent likewise."""
    view_layer = scene.view_layers[0] if scene.view_layers else None
    out: set[str] = set()

    def walk(coll: bpy.types.Collection, layer: Any) -> None:
        if coll.hide_render or (layer is not None and layer.exclude):
            return
        out.add(coll.name)
        children = {c.name: c for c in layer.children} if layer is not None else {}
        for child in coll.children:
            walk(child, children.get(child.name))

    walk(scene.collection, view_layer.layer_collection if view_layer else None)
    return out


def rendered_lights(scene: bpy.types.Scene) -> list[bpy.types.Object]:
    """The light objects that render (``hide_render`` off, in a collection that renders:
    _render_collections), in name order."""
    colls = _render_collections(scene)
    return sorted((o for o in scene.objects if o.type == "LIGHT" and not o.hide_render
                   and any(c.name in colls for c in o.users_collection)),
                  key=lambda o: o.name)


def exact_mode_warnings(scene: bpy.types.Scene) -> list[str]:
    """What exact mode does not render as Blender would: a DISK or ELLIPSE area light is
    sampled as the rectangle of its area (W4009's text)."""
    return [f"area light '{o.name}': exact mode samples its {o.data.shape.lower()} as the "
            "rectangle of the same area" for o in rendered_lights(scene)
            if o.data.type == "AREA" and o.data.shape in ("DISK", "ELLIPSE")]


# --- sockets and drivers ---------------------------------------------------------------------


def light_sockets(rig: Rig) -> dict[str, tuple[str, str, str]]:
    """Socket identifier -> (rig light name, parameter, RSL type) for every parameter of
    every rig light (the OSL writer's ``<light>_<param>`` names)."""
    from ..osl.names import safe

    out: dict[str, tuple[str, str, str]] = {}
    for use in light_shaders(rig, Reporter()):
        for p in socket_params(use.shader):
            out[use.prefix + safe(p.var.name)] = (use.light.name, p.var.name, p.var.ty.base)
    return out


def _socket_path(node: bpy.types.Node) -> str:
    return f'nodes["{bpy.utils.escape_identifier(node.name)}"].inputs['


def remove_drivers(tree: bpy.types.NodeTree, node: bpy.types.Node,
                   identifiers: Iterable[str]) -> None:
    """Remove the drivers on ``node``'s input sockets named by ``identifiers``."""
    ad = tree.animation_data
    if ad is None:
        return
    wanted = set(identifiers)
    prefix = _socket_path(node)
    index = {i: s.identifier for i, s in enumerate(node.inputs)}
    for fc in list(ad.drivers):
        found = re.match(re.escape(prefix) + r"(\d+)\]", fc.data_path)
        if found and index.get(int(found.group(1))) in wanted:
            ad.drivers.remove(fc)


def _target_id(spec_target: str, obj: Any, world: Any):
    if spec_target == "WORLD":
        return "WORLD", world
    if spec_target == "SCENE":
        return "SCENE", bpy.context.scene
    if spec_target == "LIGHT":
        return "LIGHT", obj.data if obj is not None else None
    return "OBJECT", obj


def _add_driver(socket: bpy.types.NodeSocket, spec: DriverSpec, obj: Any, world: Any) -> bool:
    for var in spec.variables:
        id_type, target = _target_id(var.target, obj, world)
        if target is None:
            return False
    fc = socket.driver_add("default_value", spec.index)
    driver = fc.driver
    driver.type = "SCRIPTED"
    for var in spec.variables:
        dv = driver.variables.new()
        dv.name = var.name
        t = dv.targets[0]
        if var.kind == "PROP":
            dv.type = "SINGLE_PROP"
            id_type, target = _target_id(var.target, obj, world)
            t.id_type = id_type
            t.id = target
            t.data_path = var.path
        else:
            dv.type = "TRANSFORMS"
            t.id = obj
            t.transform_type = f"{var.kind}_{var.path}"
            t.transform_space = "WORLD_SPACE"
            t.rotation_mode = "XYZ"
    driver.expression = spec.expression
    return True


def drive_sockets(
    material: bpy.types.Material,
    node: bpy.types.Node,
    sockets: dict[str, tuple[str, str, str]],
    bindings: dict[str, Binding],
    scene: bpy.types.Scene,
) -> int:
    """Drivers on ``node``'s light sockets (light_map.py recipes); returns how many
    sockets are driven. Drivers this function put there before are replaced."""
    tree = material.node_tree
    remove_drivers(tree, node, sockets)
    driven = 0
    for socket in node.inputs:
        entry = sockets.get(socket.identifier)
        if entry is None or entry[0] not in bindings:
            continue
        binding = bindings[entry[0]]
        specs = driver_specs(binding, entry[1], entry[2])
        if not specs:
            continue
        obj = bpy.data.objects.get(binding.obj) if binding.obj else None
        if not binding.is_world and obj is None:
            continue
        ok = [_add_driver(socket, spec, obj, scene.world) for spec in specs]
        driven += all(ok)
    return driven


def drive_time(material: bpy.types.Material, node: bpy.types.Node) -> bool:
    """Drive the node's RSL ``time`` input (light_map.TIME_SOCKET) with the frame's time in
    seconds, when the shader has that input; returns whether it does."""
    socket = node.inputs.get(TIME_SOCKET)
    if socket is None or not hasattr(socket, "default_value"):
        return False
    remove_drivers(material.node_tree, node, [TIME_SOCKET])
    return _add_driver(socket, time_spec(), None, None)


def _socket_value(socket: bpy.types.NodeSocket, value: Any) -> Any:
    if isinstance(value, str | float | int):
        return value
    value = tuple(float(v) for v in value)
    width = len(socket.default_value)
    return (value + (1.0,) * width)[:width]


def push_panel_value(obj: bpy.types.Object, name: str) -> int:
    """Copy panel parameter ``name`` of light ``obj`` into every RSL node's socket for it
    (node state: identifier -> [light, param, type, object]); returns how many."""
    from .shader_node import NodeState, rsl_nodes

    values = panel_values(obj)
    if name not in values or name in ("from", "to"):
        return 0
    value = values[name][1]
    done = 0
    for material in bpy.data.materials:
        for node in rsl_nodes(material):
            for identifier, entry in NodeState.read(node).lights.items():
                if len(entry) < 4 or entry[3] != obj.name or entry[1] != name:
                    continue
                socket = node.inputs.get(identifier)
                if socket is not None and hasattr(socket, "default_value"):
                    socket.default_value = _socket_value(socket, value)
                    done += 1
    return done


# --- a .blend's lights as the rig of a batch task, frame by frame ----------------------------


class SceneLightsError(RuntimeError):
    """The .blend's lights at a frame are not the lights the shader was translated with
    (a light that appears, disappears, or changes type or RSL shader during the shot)."""


def _layout(rig: Rig) -> list[tuple[str, str, str, bool]]:
    return [(li.name, li.shader, li.category, li.shadows) for li in rig.lights]


def apply_scene_lights(scene: bpy.types.Scene, node: bpy.types.Node, mode: str,
                       translated: Rig | None) -> Rig:
    """Set ``node``'s light sockets from ``scene``'s lights as they are now (call it after
    ``scene.frame_set``): the rig of :func:`rig_from_scene`, socket ``<light>_<param>`` =
    that light's value. ``translated`` is the rig the OSL was translated with (read from
    the same scene); a different set of lights raises :class:`SceneLightsError`. Returns
    the rig of this frame (what the shader was lit by)."""
    rig, _bindings = rig_from_scene(scene, [], mode)
    if translated is not None and _layout(rig) != _layout(translated):
        now = ", ".join(f"{n} ({s})" for n, s, _c, _h in _layout(rig)) or "none"
        then = ", ".join(f"{n} ({s})" for n, s, _c, _h in _layout(translated)) or "none"
        raise SceneLightsError(
            f"the lights of scene '{scene.name}' at frame {scene.frame_current} are {now}, "
            f"but the shader was translated with {then}: a light that appears, disappears "
            "or changes type during a shot cannot drive one translation (give the job a "
            "rig, or render those frames as a separate job)")
    lights = {li.name: li for li in rig.lights}
    for identifier, (light, param, _ty) in light_sockets(rig).items():
        socket = node.inputs.get(identifier)
        value = lights[light].params.get(param)
        if socket is not None and value is not None and hasattr(socket, "default_value"):
            socket.default_value = _socket_value(socket, value)
    return rig


def scene_rig_toml(blend: str, mode: str) -> str | None:
    """The rig of a .blend's lights at its current frame as TOML (opens the file), or None
    when the file has no light object that renders (the built-in rig is used then)."""
    bpy.ops.wm.open_mainfile(filepath=blend, load_ui=False)
    scene = bpy.context.scene
    if not rendered_lights(scene):
        return None
    rig, _bindings = rig_from_scene(scene, [], mode)
    return rig.to_toml()
