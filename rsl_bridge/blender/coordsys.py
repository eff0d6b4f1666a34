"""Named coordinate systems resolved in a Blender scene (bpy).

A translated shader that uses a named space ``NAME`` (rsl_bridge.ir.coordsys) has four
inputs, ``rsl_cs_NAME_x``, ``_y``, ``_z`` (the space's axes) and ``_o`` (its origin), in
world coordinates (rsl_bridge.osl.coordsys). :func:`apply_coordsys` sets them when
rendering:

- from the object named ``NAME`` in the scene, when there is one: its world matrix
  (``matrix_world``'s columns), so an Empty, a light or any object can be a
  coordinate system and animating it moves the space; a CAMERA object gives RenderMan's
  camera-space axes (z forward = the object's -Z, as Cycles' own "camera" space);
- else from the rig (the inputs' defaults, baked at translation from ``[coordsys.NAME]``);
- else :class:`CoordSysError` with error E0010's message naming the missing object
  (never a render with a degenerate space).

It returns name -> the 16 numbers of the space-to-world matrix (row-vector convention)
that the shader got, which the comparison harness hands to the reference evaluator.
"""

from __future__ import annotations

from typing import Any

import bpy

from ..diagnostics.codes import lookup

PREFIX = "rsl_cs_"
_AXES = ("x axis", "y axis", "z axis", "origin")


class CoordSysError(RuntimeError):
    """A named coordinate system the shader needs is nowhere in the scene or the rig."""


def required(node: bpy.types.Node) -> dict[str, list[Any]]:
    """The named spaces of a Script node: name -> its four input sockets (x, y, z, o).
    The name is read off the sockets' labels (``"<name> x axis"``, osl/coordsys.py)."""
    out: dict[str, list[Any]] = {}
    for socket in node.inputs:
        ident = socket.identifier
        if not ident.startswith(PREFIX) or ident[-2:] not in ("_x", "_y", "_z", "_o"):
            continue
        axis = _AXES["xyzo".index(ident[-1])]
        name = socket.name[:-len(axis) - 1] if socket.name.endswith(" " + axis) else ident
        out.setdefault(name, [None] * 4)["xyzo".index(ident[-1])] = socket
    return {k: v for k, v in out.items() if all(s is not None for s in v)}


def object_rows(obj: bpy.types.Object) -> list[tuple[float, float, float]]:
    """An object's space as rows x, y, z, origin in world coordinates (see the module
    docstring: a camera's z is its view direction)."""
    m = obj.matrix_world
    rows = [tuple(float(m[r][c]) for r in range(3)) for c in range(4)]
    if obj.type == "CAMERA":
        rows[2] = tuple(-v for v in rows[2])
    return rows  # type: ignore[return-value]


def _degenerate(rows: list[tuple[float, ...]]) -> bool:
    return all(abs(v) < 1e-20 for row in rows[:3] for v in row)


def apply_coordsys(node: bpy.types.Node, scene: bpy.types.Scene) -> dict[str, list[float]]:
    """Set the node's named-space inputs (module docstring); returns the matrices."""
    out: dict[str, list[float]] = {}
    for name, sockets in required(node).items():
        obj = scene.objects.get(name)
        if obj is not None:
            rows = object_rows(obj)
            for socket, row in zip(sockets, rows, strict=True):
                socket.default_value = row
        else:
            rows = [tuple(float(v) for v in s.default_value) for s in sockets]
            if _degenerate(rows):
                code = lookup("E0010")
                raise CoordSysError(f"error[E0010]: {code.template.format(space=name, scene=scene.name)}"
                                    f"\n  = help: {code.help.format(space=name)}")
        out[name] = [c for row in rows for c in (*row, 0.0)][:15] + [1.0]
    return out


def drive_coordsys(material: bpy.types.Material, node: bpy.types.Node,
                   scene: bpy.types.Scene) -> tuple[list[str], list[str]]:
    """In the add-on: drive each named space's inputs with the world matrix of the object
    of that name (RNA ``matrix_world[column][row]``, a simple-expression driver, so moving
    the object updates the picture). Returns (names driven, E0010 messages for names that
    neither an object nor the rig's defaults resolve)."""
    from .light_map import DriverSpec, Var
    from .lights import _add_driver, remove_drivers

    driven: list[str] = []
    missing: list[str] = []
    for name, sockets in required(node).items():
        remove_drivers(material.node_tree, node, [s.identifier for s in sockets])
        obj = scene.objects.get(name)
        if obj is None:
            if _degenerate([tuple(s.default_value) for s in sockets]):
                code = lookup("E0010")
                missing.append(code.template.format(space=name, scene=scene.name))
            continue
        sign = "-" if obj.type == "CAMERA" else ""
        for col, socket in enumerate(sockets):
            for row in range(3):
                var = Var("m", "PROP", f"matrix_world[{col}][{row}]", "OBJECT")
                flip = sign if col == 2 else ""
                _add_driver(socket, DriverSpec(row, f"{flip}m", (var,)), obj, None)
        driven.append(name)
    return driven, missing
