"""OSL-safe names: RSL names are kept unless they clash with an OSL keyword, an OSL global,
a stdosl.h function or a name the generated code itself uses (``g``, ``lights``, ``rsl_*``).
A clashing name gets a trailing underscore (``mix`` -> ``mix_``); the Blender socket label
keeps the RSL name (OSL Language Specification 1.13, section 5 keywords, section 6 globals).
"""

from __future__ import annotations

from ..kinds import RESERVED_SOCKETS

OSL_KEYWORDS = frozenset("""
and break closure color continue do else emit float for if illuminance illuminate int
matrix normal not or output point public return string struct vector void while
bool case catch char class const delete default double enum extern false friend goto
inline long new operator private protected short signed sizeof static switch template
this throw true try typedef uniform union unsigned varying virtual volatile shader
surface displacement light volume
""".split())

OSL_GLOBALS = frozenset("P I N Ng dPdu dPdv Ps u v time dtime dPdtime Ci".split())

# stdosl.h and OSL built-in functions and closures (a variable of such a name would hide
# the function inside the shader)
OSL_FUNCTIONS = frozenset("""
abs acos all any area asin atan atan2 backfacing blackbody calculatenormal ceil cellnoise
clamp concat cos cosh cross degrees determinant diffuse displace distance dot emission
endswith environment erf erfc error exit exp exp2 expm1 fabs faceforward filterwidth floor
fmod format fprintf fresnel getattribute getchar getmatrix gettextureinfo hash hashnoise
holdout inverse inversesqrt isconnected isconstant isfinite isinf isnan length log log10
log2 logb luminance max microfacet min mix mod noise normalize oren_nayar phong pnoise
pointcloud_get pointcloud_search pointcloud_write pow printf psnoise radians raytype
reflect reflection refract refraction regex_match regex_search rotate round setmessage
getmessage sign sin sincos sinh smoothstep snoise spline splineinverse sqrt startswith
step stoi strlen strtof substr surfacearea tan tanh texture texture3d trace translucent
transform transformc transformu transparent transpose trunc ward warning wavelength_color
background bump debug dict_find dict_next dict_value Dx Dy Dz filterwidth
M_PI M_PI_2 M_PI_4 M_2_PI M_2PI M_4PI M_2_SQRTPI M_E M_LN2 M_LN10 M_LOG2E M_LOG10E
M_SQRT2 M_SQRT1_2
""".split())

RESERVED = frozenset(("g", "lights")) | RESERVED_SOCKETS
_CLASHING = OSL_KEYWORDS | OSL_GLOBALS | OSL_FUNCTIONS | RESERVED  # (one set to test)


def safe(name: str) -> str:
    """The OSL spelling of an RSL variable or function name."""
    if name in _CLASHING or name.startswith("rsl_"):
        return name + "_"
    return name


def comment(text: str) -> str:
    """User-controlled text (a file name, a light name) made safe for an OSL ``//``
    comment: control characters (newlines above all, which would end the comment and
    let the rest become code) are replaced by ``?``."""
    if text.isprintable():  # the usual case: nothing to replace
        return text
    return "".join(ch if ch.isprintable() else "?" for ch in text)


# RSL's aliases of OSL spaces, as the prelude's rsl_space() maps them at run time
_OSL_SPACE = {'"current"': '"common"', '"shader"': '"object"', '"eye"': '"camera"'}


def osl_space(text: str) -> str:
    """A space argument's OSL text with a literal RSL alias resolved now: rsl_space() of
    an alias leaves at an early return, which OSL's runtime optimizer does not fold past,
    so every raster/NDC branch of the rsl_transform_* helpers was compiled per render;
    of another literal it folds to a constant."""
    return _OSL_SPACE.get(text, text)
