"""The answers a translated shader gets from ``attribute()``, ``option()``,
``rendererinfo()`` and ``textureinfo()`` (RISpec 3.2 section 15.8, "Message passing and
information"):
defined once, here, for both back ends (``osl/messages.py`` answers in Cycles,
``reference/messages.py`` from the scene the evaluator knows).

Each query is (function, name) -> :class:`Answer`: the RSL type the output argument
must have (an array type's length is the most elements it fills; a shorter array gets
the first ones) and what the value is. A query that is not in this table, or whose
output has another type, returns 0 and leaves the output unchanged, as RISpec says of
a name the renderer does not know; the OSL back end warns (W4002) when it writes one.
The name must be a constant string (a computed name is rejected: E4001, E5002).

``textureinfo(texturename, paramname, v)`` is answered from :data:`TEXTUREINFO` about
the file (``osl/texcalls.py``, ``reference/textures.py``): v must have the answer's type
exactly; another query, another type, or a file that cannot be read returns 0 and
leaves v (the OSL back end warns of the first two: W4021). ``paramname`` must be a
constant (E4001, E5002); the texture's name may be computed, except for "type"
(rsl_bridge/texinfo.py says why).

This module imports nothing from the package: any stage may import it.
"""

from __future__ import annotations

from .records import record

#: The renderer the shaders run in, as ``rendererinfo("renderer")`` names it.
RENDERER = "rsl_bridge/Cycles"
#: rsl_bridge's version (``rendererinfo("version")``: major, minor, patch, 0).
VERSION = (0, 1, 0, 0)
VERSION_STRING = "0.1.0"


@record(frozen=True)
class Answer:
    type: str  # "float", "string", "matrix" or "float[N]"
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

#: textureinfo() queries (RISpec 3.2 section 15.8): paramname -> answer. Cycles' OSL
#: answers the numeric ones itself (measured, docs/cycles.md, "Textures").
TEXTUREINFO: dict[str, Answer] = {
    "resolution": Answer(
        "float[2]", "width and height in texels of the file's first (largest) level "
        "(Cycles: gettextureinfo(\"resolution\"); the reference: OpenImageIO's ImageSpec)"),
    "channels": Answer(
        "float", "the file's channel count (gettextureinfo(\"channels\"); ImageSpec)"),
    "type": Answer(
        "string", "\"texture\", \"shadow\" or \"environment\" from the textureformat the "
        "file's header names (\"Plain Texture\", \"Shadow\", \"LatLong Environment\", ...; "
        "an image naming none is a texture), read when translating (rsl_bridge/texinfo.py) "
        "for the texture names the translation holds as absolute paths: Cycles' OSL cannot "
        "hand a string answer of gettextureinfo() to the shader, so any other name (one "
        "computed at run time, one typed into a socket later) returns 0 on both sides "
        "(W4022 when the name is not a constant)"),
    "viewingmatrix": Answer(
        "matrix", "world (= current, in both back ends) to the camera space of the camera "
        "the map was made from: the file's worldtocamera matrix, which maketx and "
        "RenderMan's MakeShadow write (gettextureinfo(\"worldtocamera\"); ImageSpec); 0 "
        "for a file without it"),
    "projectionmatrix": Answer(
        "matrix", "world to that camera's screen space: the file's worldtoscreen matrix "
        "(gettextureinfo(\"worldtoscreen\"); ImageSpec); 0 for a file without it"),
}

#: The OpenImageIO / OSL gettextureinfo() name of each numeric textureinfo() query.
TEXTUREINFO_OIIO = {"resolution": "resolution", "channels": "channels",
                    "viewingmatrix": "worldtocamera", "projectionmatrix": "worldtoscreen"}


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


def texture_answer(name: str, out_type: str) -> Answer | None:
    """The answer to ``textureinfo(file, name, v)`` for v of RSL type ``out_type`` (as
    ``str(Type)`` spells it: "float[2]", "matrix", ...), or None: 0, v left alone."""
    a = TEXTUREINFO.get(name)
    return a if a is not None and a.type == out_type else None
