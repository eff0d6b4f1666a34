"""Shader kinds, lighting modes and the Script-node output sockets: defined once, here.

Every stage imports these names instead of spelling the strings itself (docs/design.md,
"Adding a shader type" and "Adding a mode" list what else changes with them).

- :class:`ShaderKind`: the RSL shader types (RISpec 3.2 chapter 9, plus the RSL 2.0
  ``class``). ``KIND_PRIORITY`` is the order in which a file's shaders are chosen when
  the caller names none (surfaces first: the material's main shader).
- :class:`Mode`: the lighting modes of the OSL back end (docs/design.md "Lighting modes").
- Output sockets: what the generated OSL shader outputs, per kind, and which Material
  Output input each one feeds in Blender. These names are reserved: an RSL parameter of
  the same name is renamed in the OSL (``osl/names.py``).

This module imports nothing from the package: any stage may import it.
"""

from __future__ import annotations

from enum import StrEnum


class ShaderKind(StrEnum):
    SURFACE = "surface"
    DISPLACEMENT = "displacement"
    LIGHT = "light"
    VOLUME = "volume"
    IMAGER = "imager"
    TRANSFORMATION = "transformation"


#: The kinds RSL source can declare with a keyword (``surface name(...) {...}``).
DECLARED_KINDS: tuple[str, ...] = tuple(k.value for k in ShaderKind)
#: A class shader (RSL 2.0) runs as the first of these kinds it has a method for.
CLASS_METHOD_KINDS: tuple[str, ...] = ("surface", "displacement", "light", "volume", "imager")
#: Which shader of a file is translated when the caller names none.
KIND_PRIORITY: tuple[str, ...] = ("surface", "displacement", "volume", "light", "imager",
                                  "transformation")


class Mode(StrEnum):
    EXACT = "exact"
    PHYSICAL = "physical"


MODES: tuple[str, ...] = tuple(m.value for m in Mode)
DEFAULT_MODE = Mode.EXACT.value

#: The closure output of a surface (and of a light previewed on its own).
CLOSURE_SOCKET = "Cout"
#: A displacement shader's world-space offset (to the Material Output's Displacement).
DISPLACEMENT_SOCKET = "Dout"
#: A displacement shader's N after it ran (to a translated surface's N input: bump).
NORMAL_SOCKET = "Nout"
OUTPUT_SOCKETS: dict[str, tuple[str, ...]] = {
    "surface": (CLOSURE_SOCKET,),
    "light": (CLOSURE_SOCKET,),
    "displacement": (DISPLACEMENT_SOCKET, NORMAL_SOCKET),
}
#: RSL ``time`` and ``dtime`` (Cycles' own are the ray's time in the shutter, 0.5 in a
#: still): inputs the add-on drives from the frame and batch renders set per frame.
TIME_SOCKET = "rsl_time_in"
DTIME_SOCKET = "rsl_dtime_in"
#: The Material Output input each output socket is linked to.
MATERIAL_INPUT: dict[str, str] = {CLOSURE_SOCKET: "Surface",
                                  DISPLACEMENT_SOCKET: "Displacement"}
#: Every socket name the generated shaders define themselves.
RESERVED_SOCKETS: frozenset[str] = frozenset(s for v in OUTPUT_SOCKETS.values() for s in v)


def main_socket(kind: str) -> str:
    """The output socket that carries a shader of ``kind`` to the Material Output."""
    return OUTPUT_SOCKETS.get(kind, (CLOSURE_SOCKET,))[0]
