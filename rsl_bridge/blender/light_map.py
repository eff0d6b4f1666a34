"""How each RSL light parameter follows a Blender light: driver recipes, as data (no bpy).

Exact mode bakes the rig into the shader as parameters ``<light>_<param>`` (one Script-node
socket each); in Blender those sockets are DRIVEN by the light objects, so moving or
recolouring a light updates the picture without re-translating. Every driver here is a
*simple expression* (Blender evaluates those without Python, so they work with auto-run
scripts off). The conversions are rsl_bridge.rig's (docs/cycles.md "Light units"):

==================  =============================================================
intensity           POINT, SPOT: energy / (4 pi^2); AREA: energy / pi^2; SUN: energy /
                    pi; world: the Background node's Strength (1 without one)
lightcolor          the light's colour; world: the Background colour (else world.color)
from                the object's world location
to                  from + the object's -Z axis (world rotation, XYZ Euler)
coneangle           spot_size / 2 (SPOT)
conedeltaangle      spot_blend * spot_size / 2 (SPOT)
xaxis               the object's X axis (AREA)
anything else       not driven: the rig's value; a value in the light's RSL panel
                    (``rsl_light.params[name]``) is pushed into the socket by the
                    panel's update callback (lights.push_panel_value); an area
                    light's width and height are the values at import (re-import
                    after resizing it), its ``samples`` the panel's (16 by default)
==================  =============================================================

The world and RSL's ambient light (one rule, AMBIENT_RULE): in exact mode the world
colour (times its strength) IS the rig's ``ambientlight``, driven as above, and the world
lights nothing else (exact shaders only emit); in physical mode Cycles' world lights the
closures with global illumination, so the rig's ambient light gets intensity 0 and no
driver: the shader's emitted ``ambient()`` term is zero and the world is not counted twice.

Why not drive panel values too: with bpy 5.0.1 a driver cannot read custom properties
or add-on (bpy.props) properties; the evaluated copy of the object has none of them
(measured: ``obj.evaluated_get(depsgraph).get("x")`` is None, and a driver on
``["x"]`` is marked invalid). RNA properties (energy, colour, transforms) work.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..kinds import TIME_SOCKET as KIND_TIME_SOCKET

FOUR_PI_SQUARED_TEXT = repr(4.0 * math.pi * math.pi)
PI_TEXT = repr(math.pi)
PI_SQUARED_TEXT = repr(math.pi * math.pi)
#: Components of X of R = Rz Ry Rx (an area light's width axis).
X_AXIS = ("cos(rz)*cos(ry)", "sin(rz)*cos(ry)", "-sin(ry)")
#: Components of -Z of R = Rz Ry Rx (Blender's XYZ Euler), added to the location.
MINUS_Z_AXIS = (
    "-(cos(rz)*sin(ry)*cos(rx) + sin(rz)*sin(rx))",
    "-(sin(rz)*sin(ry)*cos(rx) - cos(rz)*sin(rx))",
    "-(cos(ry)*cos(rx))",
)
AXES = "XYZ"
AMBIENT_RULE = {
    "exact": "the world colour is RSL's ambient light (ambient() in the shader)",
    "physical": "the world lights the scene; RSL ambient() is 0 (not counted twice)",
}
#: Parameter types a panel entry can hold, with the property that holds the value.
VALUE_PROPERTY = {"float": "value_float", "color": "value_color", "point": "value_vector",
                  "vector": "value_vector", "normal": "value_vector",
                  "string": "value_string"}


@dataclass(frozen=True)
class Var:
    """One driver variable. ``kind``: PROP (a property of the ``target`` ID: ``path``),
    LOC or ROT (the object's world-space location / XYZ rotation along axis ``path``).
    ``target``: OBJECT, LIGHT (the object's light data), WORLD or SCENE."""

    name: str
    kind: str
    path: str
    target: str = "OBJECT"


@dataclass(frozen=True)
class DriverSpec:
    """A driver on component ``index`` (-1: the whole scalar) of a socket's value."""

    index: int
    expression: str
    variables: tuple[Var, ...]


@dataclass
class Binding:
    """Where one rig light comes from: a light object (``obj``, its Blender light type
    ``light_type``) or the world (``obj`` None; ``background``: the name of the Background
    node feeding the World Output, or None). ``panel``: the names and RSL types of the
    values in the object's RSL light panel."""

    name: str
    shader: str
    obj: str | None = None
    light_type: str = "POINT"
    background: str | None = None
    panel: dict[str, str] = field(default_factory=dict)
    #: Physical mode: the world lights the closures itself, so the world's ambient light
    #: has intensity 0 (not driven) and RSL ``ambient()`` adds nothing (see AMBIENT_RULE).
    ambient_off: bool = False

    @property
    def is_world(self) -> bool:
        return self.obj is None


#: The Script-node input that stands for RSL ``time`` when a translated shader has one:
#: driven with the frame's time in seconds (frame * fps_base / fps), so ``time`` follows
#: the frame in the viewport and in animation renders.
TIME_SOCKET = KIND_TIME_SOCKET  # the translator's RSL time input


def time_spec() -> DriverSpec:
    """The driver of :data:`TIME_SOCKET` (a simple expression; ``frame`` is built in)."""
    return DriverSpec(-1, "frame * b / f", (_prop("f", "render.fps", "SCENE"),
                                            _prop("b", "render.fps_base", "SCENE")))


def _prop(name: str, path: str, target: str) -> Var:
    return Var(name, "PROP", path, target)


def _location(i: int) -> Var:
    return Var("x", "LOC", AXES[i])


def _from_specs() -> list[DriverSpec]:
    return [DriverSpec(i, "x", (_location(i),)) for i in range(3)]


def _to_specs() -> list[DriverSpec]:
    rot = tuple(Var(f"r{a.lower()}", "ROT", a) for a in AXES)
    return [DriverSpec(i, f"x + {MINUS_Z_AXIS[i]}", (_location(i), *rot)) for i in range(3)]


def _world_specs(b: Binding, param: str) -> list[DriverSpec] | None:
    node = f'node_tree.nodes["{b.background}"].inputs' if b.background else None
    if param == "intensity":
        if node is None or b.ambient_off:
            return None
        return [DriverSpec(-1, "k", (_prop("k", f"{node}[1].default_value", "WORLD"),))]
    if param == "lightcolor":
        path = f"{node}[0].default_value" if node else "color"
        return [DriverSpec(i, "c", (_prop("c", f"{path}[{i}]", "WORLD"),)) for i in range(3)]
    return None


def _blender_specs(b: Binding, param: str) -> list[DriverSpec] | None:
    """Parameters a standard light takes from the Blender light itself."""
    if param == "from":
        return _from_specs()
    if param == "to" and b.light_type in ("SUN", "SPOT", "AREA"):
        return _to_specs()
    if param == "xaxis" and b.light_type == "AREA":
        rot = tuple(Var(f"r{a.lower()}", "ROT", a) for a in AXES)
        return [DriverSpec(i, X_AXIS[i], rot) for i in range(3)]
    if not b.shader.endswith(".sl"):
        if param == "intensity":
            scale = {"SUN": PI_TEXT, "AREA": PI_SQUARED_TEXT}.get(b.light_type,
                                                                 FOUR_PI_SQUARED_TEXT)
            return [DriverSpec(-1, f"e / {scale}", (_prop("e", "energy", "LIGHT"),))]
        if param == "lightcolor":
            return [DriverSpec(i, "c", (_prop("c", f"color[{i}]", "LIGHT"),)) for i in range(3)]
        if b.light_type == "SPOT" and param in ("coneangle", "conedeltaangle"):
            size = _prop("s", "spot_size", "LIGHT")
            if param == "coneangle":
                return [DriverSpec(-1, "s / 2", (size,))]
            return [DriverSpec(-1, "b * s / 2", (size, _prop("b", "spot_blend", "LIGHT")))]
    return None


def driver_specs(b: Binding, param: str, ty: str) -> list[DriverSpec] | None:
    """The drivers of light ``b``'s parameter ``param`` (RSL type ``ty``), or None when
    the socket is not driven (it keeps the rig's value, or follows the light's panel)."""
    if ty == "string":
        return None
    if b.is_world:
        return _world_specs(b, param)
    if param in b.panel and param not in ("from", "to"):
        return None  # the panel's value, pushed by its update callback
    return _blender_specs(b, param)


#: Parameters a standard light takes from the Blender light itself (not from the panel).
FROM_BLENDER = frozenset(("intensity", "lightcolor", "from", "to", "coneangle",
                          "conedeltaangle", "xaxis", "width", "height"))
#: The standard light that stands for each Blender light type.
STANDARD_FOR_TYPE = {"POINT": "pointlight", "SUN": "distantlight", "SPOT": "spotlight",
                     "AREA": "arealight"}


def light_shader_params(
    shader: str, search: list[str] | None = None
) -> tuple[list[tuple[str, str, object]], list[str]]:
    """The (name, RSL type, default) of the parameters a light's RSL panel can hold, and
    error messages. A standard light name gives those Blender cannot hold (a spot's
    beamdistribution, shadowspot's shadow settings); a .sl path gives every parameter of
    its first light shader (arrays and matrices left out)."""
    from ..rig import STANDARD_LIGHTS

    if shader in STANDARD_LIGHTS:
        spec = STANDARD_LIGHTS[shader]
        return [(k, p.kind, p.default) for k, p in spec.items() if k not in FROM_BLENDER], []
    if not shader.endswith(".sl"):
        names = ", ".join(STANDARD_LIGHTS)
        return [], [f"'{shader}' is neither an RSL light shader file (.sl) nor one of {names}"]
    return _file_params(shader, search or [])


def _file_params(shader: str, search: list[str]) -> tuple[list[tuple[str, str, object]],
                                                          list[str]]:
    from ..api import check_file
    from ..diagnostics.render import render_text
    from ..ir.lights import coerce, fold, zero_value
    from ..pipeline import lower_front
    from .settings import find_shader

    path = find_shader(shader, search)
    if path is None:
        return [], [f"cannot find the light shader {shader}"]
    fe = check_file(path)
    shaders = lower_front(fe) if fe.ok and fe.checked else []
    errors = [render_text(d, fe.smap).splitlines()[0] for d in fe.diagnostics if d.is_error]
    light = next((s for s in shaders if s.kind == "light"), None)
    if light is None:
        return [], errors or [f"{shader} has no light shader"]
    out: list[tuple[str, str, object]] = []
    for p in light.params:
        ty = p.var.ty
        if ty.is_array or ty.base not in VALUE_PROPERTY:
            continue
        value = fold(p.default) if p.default is not None else None
        value = zero_value(ty) if value is None else coerce(value, ty)
        out.append((p.var.name, ty.base, value))
    return out, errors
