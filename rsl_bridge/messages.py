"""The answers a translated shader gets from ``attribute()``, ``option()`` and
``rendererinfo()`` (RISpec 3.2 section 15.8, "Message passing and information"):
defined once, here, for both back ends (``osl/messages.py`` answers in Cycles,
``reference/messages.py`` from the scene the evaluator knows).

Each query is (function, name) -> :class:`Answer`: the RSL type the output argument
must have (an array type's length is the most elements it fills; a shorter array gets
the first ones) and what the value is. A query that is not in this table, or whose
output has another type, returns 0 and leaves the output unchanged, as RISpec says of
a name the renderer does not know; the OSL back end warns (W4002) when it writes one.
The name must be a constant string (a computed name is rejected: E4001, E5002).

This module imports nothing from the package: any stage may import it.
"""

from __future__ import annotations

from dataclasses import dataclass

#: The renderer the shaders run in, as ``rendererinfo("renderer")`` names it.
RENDERER = "rsl_bridge/Cycles"
#: rsl_bridge's version (``rendererinfo("version")``: major, minor, patch, 0).
VERSION = (0, 1, 0, 0)
VERSION_STRING = "0.1.0"


@dataclass(frozen=True)
class Answer:
    type: str  # "float", "string", or "float[N]"
    doc: str

    @property
    def base(self) -> str:
        return self.type.split("[", 1)[0]

    @property
    def length(self) -> int:
        """The array length of the answer (0 for a single value)."""
        return int(self.type.split("[", 1)[1].rstrip("]")) if "[" in self.type else 0


QUERIES: dict[tuple[str, str], Answer] = {
    ("attribute", "identifier:name"): Answer(
        "string", "the Blender object's name (Cycles' getattribute(\"geom:name\"); the "
        "reference: the built-in scene's object, named after the scene)"),
    ("attribute", "Sides"): Answer(
        "float", "2: Cycles shades both sides of every surface"),
    ("option", "Format"): Answer(
        "float[3]", "x resolution, y resolution, pixel aspect ratio: the render's size in "
        "pixels (Cycles' raster space: transform(\"NDC\", \"raster\")), aspect 1 (Cycles' "
        "OSL cannot read Blender's pixel aspect; the scenes rsl_bridge builds use 1)"),
    ("option", "FrameAspectRatio"): Answer(
        "float", "x resolution / y resolution"),
    ("option", "Clipping"): Answer(
        "float[2]", "the camera's near and far clipping distances (Cycles: from the "
        "screen projection, as depth() finds them)"),
    ("rendererinfo", "renderer"): Answer("string", f'"{RENDERER}"'),
    ("rendererinfo", "version"): Answer(
        "float[4]", f"rsl_bridge's version {VERSION_STRING} as (major, minor, patch, 0)"),
    ("rendererinfo", "versionstring"): Answer("string", f'"{VERSION_STRING}"'),
}

#: The functions answered from this table.
QUERY_FUNCTIONS = ("attribute", "option", "rendererinfo")


def answer(function: str, name: str, out_base: str, out_length: int) -> Answer | None:
    """The answer to ``function(name, out)`` for an output of type ``out_base`` (an
    array of ``out_length`` elements, 0 for a single value), or None: the call returns
    0 and leaves ``out`` alone."""
    a = QUERIES.get((function, name))
    if a is None or a.base != out_base:
        return None
    if (a.length == 0) != (out_length == 0):
        return None
    return a
