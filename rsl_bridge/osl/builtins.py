"""The OSL back end's built-in registry: how each RSL built-in is done in Cycles' OSL.

One entry per name of the builtin table (``sema/builtins.py``), no more and no less:
:func:`check` runs when this module is imported and raises :class:`RegistryError` when a
table name is missing here or an entry names something the table does not have
(``tests/test_registries.py`` checks it too, with the prelude helpers each entry names).
This is the only place that says how a built-in becomes OSL; docs/design.md, "Adding a
built-in", lists the other places a new built-in touches.

An entry (:class:`Impl`) is one of
- ``native(osl)``: the OSL function of that name takes the same arguments in the same
  order and means the same under this project's mapping of globals and spaces;
  ``cast=True`` names the result type (OSL picks ``noise``'s return type from the
  context, and an argument of another call is no context: ``(float)noise(P)``);
  ``nest=True`` nests a variadic call into two-argument calls (``min(a, b, c)``);
- ``helper(name)``: the prelude helper ``name`` (``osl_templates/``), same arguments;
- ``emit(fn, helpers=...)``: code written by ``fn(writer, call) -> (text, precedence)``
  (``osl/calls.py``); ``helpers`` are the prelude helpers it may use;
- ``lowered(closure)``: lowering replaced the call by its RSL definition
  (``ir/stdlib.sl``); the writer never sees it. ``closure`` is the Cycles closure that
  physical mode maps the definition's calls to (``osl/physical.py``);
- ``unsupported(reason)``: E4001 with ``reason`` as the hint.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Literal

from ..records import record
from ..sema import builtins as B
from . import arrays as ARR
from . import calls as C
from . import messages as MSG
from . import texcalls as T
from . import tracecalls as TR

How = Literal["native", "helper", "emit", "lowered", "unsupported"]
Emitter = Callable[[Any, Any], tuple[str, int]]


class RegistryError(RuntimeError):
    """The registry and the builtin table disagree."""


@record(frozen=True)
class Impl:
    how: How
    osl: str = ""
    emit: Emitter | None = None
    statement: Callable[[Any, Any], bool] | None = None
    helpers: tuple[str, ...] = ()
    cast: bool = False
    nest: bool = False
    closure: str = ""
    reason: str = ""


def native(osl: str, *, cast: bool = False, nest: bool = False) -> Impl:
    return Impl("native", osl=osl, cast=cast, nest=nest)


def helper(name: str) -> Impl:
    return Impl("helper", osl=name, helpers=(name,))


def emit(fn: Emitter, *helpers: str, statement: Callable[[Any, Any], bool] | None = None
         ) -> Impl:
    return Impl("emit", emit=fn, helpers=helpers, statement=statement)


def lowered(closure: str = "") -> Impl:
    return Impl("lowered", closure=closure)


def unsupported(reason: str) -> Impl:
    return Impl("unsupported", reason=reason)


_QUERY = "not available in Cycles' OSL"

OSL: dict[str, Impl] = {
    # 15.1 mathematics
    "radians": native("radians"), "degrees": native("degrees"),
    "sin": native("sin"), "asin": native("asin"), "cos": native("cos"),
    "acos": native("acos"), "tan": native("tan"), "atan": emit(C.atan),
    "pow": native("pow"), "exp": native("exp"), "sqrt": native("sqrt"),
    "inversesqrt": native("inversesqrt"), "log": native("log"), "mod": native("mod"),
    "abs": native("abs"), "sign": native("sign"),
    "min": native("min", nest=True), "max": native("max", nest=True),
    "clamp": native("clamp"), "mix": native("mix"), "floor": native("floor"),
    "ceil": native("ceil"), "round": native("round"), "step": native("step"),
    "smoothstep": native("smoothstep"),
    "filterstep": emit(C.filterstep, "rsl_filterstep", "rsl_filterstep_width"),
    "spline": emit(C.spline, "rsl_spline"),
    "Du": emit(C.du, "rsl_Du"), "Dv": emit(C.dv, "rsl_Dv"), "Deriv": helper("rsl_Deriv"),
    "random": emit(C.random, "rsl_random_float", "rsl_random_color", "rsl_random_point"),
    "noise": native("noise", cast=True), "cellnoise": native("cellnoise", cast=True),
    "pnoise": native("pnoise", cast=True),
    # 15.2 geometry
    "xcomp": emit(C.xcomp, "rsl_comp"), "ycomp": emit(C.ycomp, "rsl_comp"),
    "zcomp": emit(C.zcomp, "rsl_comp"),
    "setxcomp": helper("rsl_setxcomp"), "setycomp": helper("rsl_setycomp"),
    "setzcomp": helper("rsl_setzcomp"),
    "length": native("length"), "normalize": native("normalize"),
    "distance": native("distance"), "ptlined": native("distance"),
    "rotate": emit(C.rotate, "rsl_rotate_matrix"), "area": helper("rsl_area"),
    "faceforward": emit(C.faceforward, "rsl_faceforward"),
    "reflect": native("reflect"), "refract": native("refract"), "fresnel": native("fresnel"),
    "transform": emit(C.transform, *C.SPACE_HELPERS),
    "vtransform": emit(C.transform, *C.SPACE_HELPERS),
    "ntransform": emit(C.transform, *C.SPACE_HELPERS),
    "depth": helper("rsl_depth"),
    "calculatenormal": emit(C.calculatenormal, "rsl_calculatenormal"),
    # 15.3 colours, 15.4 matrices
    "comp": helper("rsl_comp"), "setcomp": helper("rsl_setcomp"),
    "ctransform": helper("rsl_ctransform"), "determinant": native("determinant"),
    "translate": helper("rsl_translate"), "mtransform": emit(C.mtransform, "rsl_space_matrix"), "scale": helper("rsl_scale"),
    # 15.5 strings
    "printf": emit(C.printf), "format": emit(C.format_), "concat": native("concat"),
    "match": emit(C.match),
    # 15.6 shading and lighting
    "ambient": emit(C.ambient),
    "diffuse": lowered("diffuse"), "specular": lowered("specular"), "phong": lowered("phong"),
    "specularbrdf": helper("rsl_specularbrdf"),
    "trace": emit(TR.trace, "rsl_hit_color"),
    # 15.7 textures
    "texture": emit(T.texture, "rsl_texture_check", "rsl_texture_check_channel"),
    "environment": emit(T.environment, "rsl_texture_check", "rsl_texture_check_channel"),
    "shadow": emit(T.shadow, "rsl_shadow"),
    "bump": unsupported("bump() is obsolete (RISpec 3.1); use calculatenormal()"),
    "textureinfo": emit(T.textureinfo, *T.TEXTUREINFO_HELPERS.values()),
    "bake3d": unsupported("point clouds do not exist in Cycles"),
    "texture3d": unsupported("point clouds and brick maps do not exist in Cycles"),
    "visibility": helper("rsl_visibility"),
    # ray tracing (osl/tracecalls.py), and what is known but not translated
    "transmission": emit(TR.transmission, "rsl_transmission"),
    "indirectdiffuse": emit(TR.indirectdiffuse, "rsl_indirectdiffuse"),
    "rayinfo": emit(TR.rayinfo, "rsl_rayinfo_set", *(h for _, h in TR.RAYINFO.values())),
    "raydepth": helper("rsl_rayinfo_depth"), "raylevel": helper("rsl_rayinfo_depth"),
    "photonmap": unsupported("photon maps do not exist in Cycles (physical mode's path "
                             "tracing computes the light they cache)"),
    "caustic": unsupported("photon maps do not exist in Cycles (physical mode's path "
                           "tracing renders caustics)"),
    "irradiancecache": unsupported("irradiance caches do not exist in Cycles"),
    "bake": unsupported("writing bake files from a shader is not available in Cycles' OSL"),
    "subsurface": unsupported("point-cloud subsurface scattering does not exist in Cycles "
                              "(its closure is bssrdf, not mapped yet)"),
    "areashadow": unsupported("area-light shadows are not a shader call in Cycles (its "
                              "lights cast them in physical mode)"),
    "fulltrace": unsupported("BMRT's fulltrace() is not translated; trace() is"),
    "rayhittest": unsupported("BMRT's rayhittest() is not translated; gather() reads hits"),
    "isshadowray": unsupported("BMRT's isshadowray() is not translated; rayinfo(\"type\", "
                               "s) is"),
    "raylabel": unsupported("ray labels do not exist in Cycles"),
    "colormap": unsupported("Pixie's colormap() is not translated; use texture()"),
    "clearlighting": unsupported("Pixie's lighting cache does not exist in Cycles (nothing "
                                 "to clear)"),
    # 15.8 message passing and information
    # a surface's and a volume's are answered before the back end (ir/passing.py); what
    # is left is a light shader's, which no other shader answers
    "atmosphere": emit(MSG.peer_message), "displacement": emit(MSG.peer_message),
    "surface": emit(MSG.surface_query), "incident": emit(MSG.peer_message),
    "opposite": emit(MSG.peer_message),
    "lightsource": emit(C.lightsource, statement=C.lightsource_statement),
    "attribute": emit(MSG.query, *MSG.HELPERS),
    "option": emit(MSG.query, *MSG.HELPERS),
    "rendererinfo": emit(MSG.query, *MSG.HELPERS),
    "shadername": emit(C.shadername),
    # RSL 2.0
    "arraylength": emit(ARR.arraylength),
    "occlusion": emit(T.occlusion, "rsl_occlusion"),
    "resize": emit(ARR.resize), "reserve": emit(ARR.reserve),
    "push": emit(ARR.push), "pop": emit(ARR.pop),
    # lowering replaces these by the handles' values (ir/coshaders.py): never written
    "getshader": emit(MSG.coshader_handle), "getshaders": emit(MSG.coshader_handle),
    "getlights": emit(MSG.coshader_handle), "getvar": emit(MSG.coshader_handle),
    "hasvar": emit(MSG.coshader_handle), "hasmethod": emit(MSG.coshader_handle),
    "isoutput": unsupported(_QUERY), "isshadingcontext": unsupported(_QUERY),
}


def check(registry: dict[str, Impl], names: list[str], side: str) -> None:
    """Raise RegistryError unless ``registry`` has exactly the table's ``names``."""
    missing = sorted(set(names) - set(registry))
    extra = sorted(set(registry) - set(names))
    if missing or extra:
        raise RegistryError(f"the {side} registry and sema/builtins.py disagree: missing "
                            f"{missing or 'none'}, not in the table {extra or 'none'}")
    for name in names:
        if B.is_lowered(name) != (registry[name].how == "lowered"):
            raise RegistryError(f"{side}: '{name}' is lowered in one and not the other")


def helpers_named() -> set[str]:
    """Every prelude helper some entry names (the registry test checks they exist)."""
    return {h for impl in OSL.values() for h in impl.helpers}


check(OSL, B.all_names(), "OSL")
