"""A translated shader as a Script node in a material, created or updated in place (bpy).

Contract
--------
:func:`apply_osl` puts OSL text into a material:

- a NEW node gets its own internal text block ``<shader>.osl``, is placed beside the nodes
  already in the tree (never deleting them) and wired to the Material Output by kind;
- an EXISTING node (reload) keeps its text block (rewritten), and every socket whose
  parameter still exists keeps its links, its drivers and any value the user changed;
  a socket still at the default we set last time takes the new default; sockets of
  removed parameters go, new ones appear, in parameter order;
- a compile error (:class:`~rsl_bridge.blender.render.OSLCompileError`) leaves the
  material as it was: a new node and text are removed, a reloaded text gets its old
  content back (the node's sockets and bytecode are untouched by a failed compile).

The node's machine state (the defaults we set, the light-socket map) is a JSON custom
property ``rsl_bridge_state``; the user-facing settings live in ``node.rsl_bridge``
(properties.py) when the add-on is registered.
"""

from __future__ import annotations

import json
import math
import os
import re
import tempfile
from dataclasses import dataclass, field
from typing import Any

import bpy

from .render import (
    compile_script_node,
    link_to_output,
    material_output,
    new_script_node,
    setup_osl_path,
)

STATE_KEY = "rsl_bridge_state"


@dataclass
class NodeState:
    """What we remember on a node between reloads."""

    kind: str = "surface"
    defaults: dict[str, Any] = field(default_factory=dict)
    #: socket -> [rig light, parameter, RSL type, light object ("" for none), light shader]
    lights: dict[str, list[str]] = field(default_factory=dict)
    #: socket -> RSL type of the shader's own parameters, in RSL order
    params: dict[str, str] = field(default_factory=dict)
    #: socket -> the parameter's ``#pragma annotation`` hints (annotations.py)
    hints: dict[str, dict[str, str]] = field(default_factory=dict)
    #: texture files: [name as written, file found or "", parameter or "", call, image]
    #: (texture_files.py)
    textures: list[list[str]] = field(default_factory=list)
    #: the user's relinks: texture name as written -> file (Options.texture_map)
    texture_map: dict[str, str] = field(default_factory=dict)

    @classmethod
    def read(cls, node: bpy.types.Node) -> NodeState:
        try:
            raw = json.loads(node.get(STATE_KEY, "{}"))
        except (TypeError, ValueError):
            raw = {}
        return cls(raw.get("kind", "surface"), raw.get("defaults", {}), raw.get("lights", {}),
                   raw.get("params", {}), raw.get("hints", {}), raw.get("textures", []),
                   raw.get("texture_map", {}))

    def write(self, node: bpy.types.Node) -> None:
        node[STATE_KEY] = json.dumps({"kind": self.kind, "defaults": self.defaults,
                                      "lights": self.lights, "params": self.params,
                                      "hints": self.hints, "textures": self.textures,
                                      "texture_map": self.texture_map})


def is_rsl_node(node: bpy.types.Node) -> bool:
    return node.bl_idname == "ShaderNodeScript" and STATE_KEY in node


def rsl_nodes(material: bpy.types.Material | None) -> list[bpy.types.Node]:
    if material is None or material.node_tree is None:
        return []
    return [n for n in material.node_tree.nodes if is_rsl_node(n)]


# --- socket defaults ---------------------------------------------------------------------


def _plain(value: Any) -> Any:
    if isinstance(value, str | bool | int):
        return value
    if isinstance(value, float):
        return float(value)
    return [float(v) for v in value]


def query_defaults(node: bpy.types.Node) -> list[tuple[str, Any]]:
    """(identifier, socket default) of the compiled node's input parameters in OSL order,
    as Cycles would set them on a new socket (oslquery on the node's bytecode)."""
    setup_osl_path()
    import cycles.osl
    import oslquery

    fd, path = tempfile.mkstemp(suffix=".oso")
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(node.bytecode)
        query = oslquery.OSLQuery(path)
        out = []
        for param in query.parameters:
            if param.isoutput or param.varlenarray or param.isstruct or param.type.arraylen > 1:
                continue
            meta = {m.name: m.value for m in param.metadata}
            is_bool = meta.get("widget") in ("boolean", "checkBox")
            _type, default = cycles.osl.shader_param_type_default(param, is_bool)
            if default is not None:
                out.append((param.name, _plain(default)))
        return out
    finally:
        os.remove(path)


def same_value(a: Any, b: Any) -> bool:
    if isinstance(a, list | tuple) and isinstance(b, list | tuple):
        return len(a) == len(b) and all(same_value(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, float | int) and isinstance(b, float | int):
        return math.isclose(a, b, rel_tol=1e-6, abs_tol=1e-7)
    return a == b


def socket_value(socket: bpy.types.NodeSocket) -> Any:
    return _plain(socket.default_value) if hasattr(socket, "default_value") else None


# --- drivers follow their sockets ----------------------------------------------------------


def _driver_path(node: bpy.types.Node) -> str:
    return f'nodes["{bpy.utils.escape_identifier(node.name)}"].inputs['


def socket_drivers(tree: bpy.types.NodeTree, node: bpy.types.Node) -> list[tuple[Any, str, str]]:
    """(fcurve, socket identifier, rest of the path) of the drivers on ``node``'s inputs."""
    ad = tree.animation_data
    if ad is None:
        return []
    prefix = _driver_path(node)
    out = []
    for fc in ad.drivers:
        found = re.match(re.escape(prefix) + r"(\d+)\](.*)$", fc.data_path)
        if found and int(found.group(1)) < len(node.inputs):
            out.append((fc, node.inputs[int(found.group(1))].identifier, found.group(2)))
    return out


def remap_drivers(tree: bpy.types.NodeTree, node: bpy.types.Node,
                  recorded: list[tuple[Any, str, str]]) -> None:
    """Point recorded drivers at their sockets' new indices; drop those whose socket went."""
    index = {s.identifier: i for i, s in enumerate(node.inputs)}
    prefix = _driver_path(node)
    for fc, identifier, rest in recorded:
        if identifier in index:
            fc.data_path = f"{prefix}{index[identifier]}]{rest}"
        else:
            tree.animation_data.drivers.remove(fc)


def drop_dangling_drivers(tree: bpy.types.NodeTree) -> None:
    """Remove drivers on nodes that no longer exist (after replacing a tree's nodes)."""
    ad = tree.animation_data
    if ad is None:
        return
    for fc in list(ad.drivers):
        found = re.match(r'nodes\["((?:[^"\\]|\\.)*)"\]', fc.data_path)
        if found and found.group(1).replace('\\"', '"').replace("\\\\", "\\") not in tree.nodes:
            ad.drivers.remove(fc)


# --- applying ------------------------------------------------------------------------------


def _place(tree: bpy.types.NodeTree, node: bpy.types.Node) -> None:
    out = material_output(tree)
    others = [n for n in tree.nodes if n not in (node, out)]
    x = out.location.x - 300
    y = (min(n.location.y for n in others) - 350) if others else out.location.y
    node.location = (x, y)
    node.width = 220


def _order(node: bpy.types.Node, order: list[str]) -> None:
    """Sockets in parameter order (new ones are appended by Cycles)."""
    for target, identifier in enumerate(order):
        current = next((i for i, s in enumerate(node.inputs) if s.identifier == identifier), None)
        if current is not None and current != target:
            node.inputs.move(current, target)


def _update_values(node: bpy.types.Node, state: NodeState, old_ids: set[str],
                   defaults: list[tuple[str, Any]], forced: set[str]) -> None:
    """New defaults where the user kept ours (and on ``forced`` sockets: the lights)."""
    for identifier, default in defaults:
        socket = node.inputs.get(identifier)
        if socket is None or not hasattr(socket, "default_value"):
            continue
        previous = state.defaults.get(identifier)
        user_changed = identifier in old_ids and (
            previous is None or not same_value(socket_value(socket), previous)
        )
        if identifier in forced or not user_changed:
            socket.default_value = default
    state.defaults = {i: d for i, d in defaults}


def apply_osl(
    material: bpy.types.Material,
    osl_text: str,
    shader_kind: str,
    name: str,
    node: bpy.types.Node | None = None,
    light_map: dict[str, list[str]] | None = None,
) -> bpy.types.Node:
    """Create (``node`` None) or update the Script node running ``osl_text`` in
    ``material`` (see the module docstring); returns the node."""
    tree = material.node_tree
    light_map = light_map or {}
    if node is None:
        text = bpy.data.texts.new(f"{name}.osl")
        text.from_string(osl_text)
        node = new_script_node(tree, text, f"RSL {name}")
        node.label = f"RSL: {name}"
        _place(tree, node)
        try:
            compile_script_node(node)
        except Exception:
            tree.nodes.remove(node)
            bpy.data.texts.remove(text)
            raise
        state = NodeState(shader_kind)
        _update_values(node, state, set(), query_defaults(node), set())
    else:
        state = NodeState.read(node)
        if node.script is None:
            node.script = bpy.data.texts.new(f"{name}.osl")
        old_text = node.script.as_string()
        old_ids = {s.identifier for s in node.inputs}
        recorded = socket_drivers(tree, node)
        node.script.from_string(osl_text)
        try:
            compile_script_node(node)
        except Exception:
            node.script.from_string(old_text)
            raise
        defaults = query_defaults(node)
        _order(node, [i for i, _ in defaults])
        remap_drivers(tree, node, recorded)
        _update_values(node, state, old_ids, defaults, set(light_map))
        if shader_kind != state.kind:
            state.kind = shader_kind
    state.lights = light_map
    link_to_output(material, node, shader_kind)
    state.write(node)
    return node
