"""What the sidebar panel shows of an RSL node's parameters, as plain data (bpy reads only).

Contract
--------
:func:`node_groups` reads a Script node made by the add-on and returns its inputs in
groups, in socket order within each group:

1. ``Parameters``: the shader's own RSL parameters (their RSL types from the node's state,
   importer._store_param_types), each with the RSL default (the value the add-on set
   from the compiled shader, ``NodeState.defaults``), its current value, and whether it
   was changed, is linked, or is driven; a parameter whose ``#pragma annotation``
   (annotations.py) names a ``page`` goes to the group ``Parameters: <page>`` instead,
   and its ``label``, ``min``/``max`` and ``hint`` are carried along;
2. one group per rig light, titled ``Light <name> (<shader>)``, holding that light's
   sockets, with the Blender object that drives them (``light``);
3. ``Inputs``: the connections the add-on wires itself (UV maps, bump ``N``, ``time``).

:func:`reset_parameters` puts sockets back to their RSL defaults (skipping linked and
driven ones, whose value comes from elsewhere). The panel (ui.py) only draws these.
Ranges come only from annotations: plain comments are not read.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import bpy

from .annotations import value_range
from .shader_node import NodeState, same_value, socket_drivers, socket_value

PARAMETERS = "Parameters"
INPUTS = "Inputs"
_SOCKET_KINDS = {"NodeSocketFloat": "float", "NodeSocketInt": "int",
                 "NodeSocketColor": "color", "NodeSocketVector": "vector",
                 "NodeSocketString": "string", "NodeSocketBool": "bool"}


@dataclass
class ParamRow:
    identifier: str
    label: str
    kind: str
    value: Any
    default: Any
    changed: bool = False
    linked: bool = False
    driven: bool = False
    minimum: float | None = None
    maximum: float | None = None
    hint: str = ""


@dataclass
class ParamGroup:
    title: str
    rows: list[ParamRow] = field(default_factory=list)
    light: str | None = None  # the Blender light object of a light group


def _kind(socket: bpy.types.NodeSocket, state: NodeState) -> str:
    if socket.identifier in state.params:
        return state.params[socket.identifier]
    if socket.identifier in state.lights:
        return state.lights[socket.identifier][2]
    base = socket.bl_idname
    return next((k for prefix, k in _SOCKET_KINDS.items() if base.startswith(prefix)), "?")


def _row(socket: bpy.types.NodeSocket, state: NodeState, driven: set[str]) -> ParamRow:
    value = socket_value(socket)
    default = state.defaults.get(socket.identifier)
    changed = default is not None and value is not None and not same_value(value, default)
    hints = state.hints.get(socket.identifier, {})
    low, high = value_range(hints)
    return ParamRow(socket.identifier, hints.get("label") or socket.name,
                    _kind(socket, state), value, default, changed, socket.is_linked,
                    socket.identifier in driven, low, high,
                    hints.get("hint") or hints.get("help") or "")


def _light_title(entry: list[str]) -> str:
    shader = entry[4] if len(entry) > 4 and entry[4] else ""
    if shader.endswith(".sl"):
        shader = shader.replace("\\", "/").rsplit("/", 1)[-1]
    return f"Light {entry[0]}" + (f" ({shader})" if shader else "")


def node_groups(material: bpy.types.Material, node: bpy.types.Node) -> list[ParamGroup]:
    """The node's inputs grouped for the panel (see the module docstring)."""
    state = NodeState.read(node)
    driven = {identifier for _fc, identifier, _rest in socket_drivers(material.node_tree, node)}
    params = ParamGroup(PARAMETERS)
    inputs = ParamGroup(INPUTS)
    pages: dict[str, ParamGroup] = {}
    by_light: dict[str, ParamGroup] = {}
    for socket in node.inputs:
        if not hasattr(socket, "default_value"):
            continue
        row = _row(socket, state, driven)
        entry = state.lights.get(socket.identifier)
        if entry is not None:
            group = by_light.setdefault(entry[0], ParamGroup(
                _light_title(entry), light=(entry[3] if len(entry) > 3 and entry[3] else None)))
            group.rows.append(row)
        elif socket.identifier in state.params or (not state.params
                                                   and not socket.identifier.startswith("rsl_")):
            page = state.hints.get(socket.identifier, {}).get("page")
            target = params if not page else pages.setdefault(
                page, ParamGroup(f"{PARAMETERS}: {page}"))
            target.rows.append(row)
        else:
            inputs.rows.append(row)
    groups = [params, *pages.values(), *by_light.values(), inputs]
    return [g for g in groups if g.rows]


def reset_parameters(material: bpy.types.Material, node: bpy.types.Node,
                     identifiers: list[str] | None = None) -> int:
    """Sockets back to their RSL defaults: ``identifiers`` (None: every changed socket of
    the Parameters groups); linked and driven sockets are left alone. Returns how many."""
    groups = node_groups(material, node)
    if identifiers is None:
        rows = [r for g in groups if g.title.startswith(PARAMETERS) for r in g.rows
                if r.changed]
    else:
        wanted = set(identifiers)
        rows = [r for g in groups for r in g.rows if r.identifier in wanted]
    done = 0
    for row in rows:
        if row.default is None or row.linked or row.driven:
            continue
        socket = next(s for s in node.inputs if s.identifier == row.identifier)
        socket.default_value = row.default
        done += 1
    return done
