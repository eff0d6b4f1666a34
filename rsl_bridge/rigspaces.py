"""Named coordinate systems in a light rig: ``[coordsys.NAME]`` tables (no bpy).

A shader's named space (``transform("projector", P)``; rsl_bridge.ir.coordsys) resolves
to a Blender object of that name when rendering, or to the rig's entry::

    [coordsys.projector]
    matrix = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [2, -1, 3, 1]]  # or 16 numbers

    [coordsys.shadowcamera]     # a camera-like frame: z toward `to`, y up, x right
    from = [4, -4, 6]
    to = [0, 0, 0]
    up = [0, 0, 1]              # optional (default world z; world y when z is the view)

``matrix`` takes points from the named space to world in RenderMan's row-vector
convention (``p_world = (p, 1) M``: the rows are the space's x, y and z axes and its
origin, in world coordinates); it must be affine (last column 0, 0, 0, 1) and
invertible. ``from``/``to``/``up`` build the frame of a camera at ``from`` looking at
``to`` with RenderMan's camera-space axes (x right, y up, z forward): z = to - from
normalised, x = z x up normalised, y = x x z. :func:`read_coordsys` raises ValueError
with the message (rig.py turns it into a RigError with its line).
"""

from __future__ import annotations

import math
from typing import Any

Matrix = tuple[float, ...]  # 16 numbers, row-major, row-vector convention
_KEYS = ("matrix", "from", "to", "up")


def _finite(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _triple(value: Any, key: str) -> tuple[float, float, float]:
    if not (isinstance(value, list) and len(value) == 3 and all(map(_finite, value))):
        raise ValueError(f"'{key}' must be a point [x, y, z] of finite numbers")
    return (float(value[0]), float(value[1]), float(value[2]))


def _sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _unit(a, what: str):
    n = math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])
    if n < 1e-12:
        raise ValueError(what)
    return (a[0] / n, a[1] / n, a[2] / n)


def look_at(origin, target, up=(0.0, 0.0, 1.0)) -> Matrix:
    """The frame of a camera at ``origin`` looking at ``target`` (module docstring)."""
    z = _unit(_sub(target, origin), "'from' and 'to' are the same point")
    if abs(sum(a * b for a, b in zip(z, _unit(up, "'up' is zero"), strict=True))) > 1 - 1e-9:
        up = (0.0, 1.0, 0.0) if abs(z[1]) < 0.9 else (1.0, 0.0, 0.0)
    x = _unit(_cross(z, up), "'up' is parallel to the view")
    y = _cross(x, z)
    return (*x, 0.0, *y, 0.0, *z, 0.0, *origin, 1.0)


def _matrix(value: Any) -> Matrix:
    rows = value
    if isinstance(value, list) and len(value) == 4 and all(isinstance(r, list) for r in value):
        rows = [c for r in value for c in (r if len(r) == 4 else [None])]
    if not (isinstance(rows, list) and len(rows) == 16 and all(map(_finite, rows))):
        raise ValueError("'matrix' must be 16 finite numbers (or 4 rows of 4)")
    m = tuple(float(c) for c in rows)
    if (m[3], m[7], m[11], m[15]) != (0.0, 0.0, 0.0, 1.0):
        raise ValueError("'matrix' must be affine: its last column must be 0, 0, 0, 1")
    det = (m[0] * (m[5] * m[10] - m[6] * m[9]) - m[1] * (m[4] * m[10] - m[6] * m[8])
           + m[2] * (m[4] * m[9] - m[5] * m[8]))
    if abs(det) < 1e-12:
        raise ValueError("'matrix' is not invertible (its axes are degenerate)")
    return m


def read_entry(entry: Any) -> Matrix:
    """One ``[coordsys.NAME]`` table as a matrix (ValueError with the reason)."""
    if not isinstance(entry, dict):
        raise ValueError("must be a table with 'matrix' or 'from' and 'to'")
    unknown = [k for k in entry if k not in _KEYS]
    if unknown:
        raise ValueError(f"unknown key '{unknown[0]}' (known: {', '.join(_KEYS)})")
    if "matrix" in entry:
        if len(entry) > 1:
            raise ValueError("give either 'matrix' or 'from'/'to'/'up', not both")
        return _matrix(entry["matrix"])
    if "from" not in entry or "to" not in entry:
        raise ValueError("needs 'matrix', or 'from' and 'to'")
    up = _triple(entry["up"], "up") if "up" in entry else (0.0, 0.0, 1.0)
    return look_at(_triple(entry["from"], "from"), _triple(entry["to"], "to"), up)


def read_coordsys(table: Any, standard: frozenset[str]) -> dict[str, Matrix]:
    """The ``coordsys`` table of a rig: name -> matrix (ValueError naming the entry)."""
    if not isinstance(table, dict):
        raise ValueError("'coordsys' must be a table of tables ([coordsys.NAME])")
    out: dict[str, Matrix] = {}
    for name, entry in table.items():
        if name in standard:
            raise ValueError(f"coordsys.{name}: '{name}' is a standard space, not a name")
        try:
            out[name] = read_entry(entry)
        except ValueError as exc:
            raise ValueError(f"coordsys.{name}: {exc}") from None
    return out


def coordsys_toml(spaces: dict[str, Matrix], key, number) -> list[str]:
    """TOML lines for :func:`read_coordsys` (``key``/``number`` format names and floats)."""
    out: list[str] = []
    for name, m in spaces.items():
        rows = ", ".join("[" + ", ".join(number(c) for c in m[i:i + 4]) + "]"
                         for i in range(0, 16, 4))
        out += ["", f"[coordsys.{key(name)}]", f"matrix = [{rows}]"]
    return out
