"""RSL light shaders as Blender lamps in physical mode (docs/cycles.md, "Light shaders in
physical mode"): the lamp's node tree runs the RSL light, so Cycles' closures, its
shadows and its global illumination see the light the shader casts.

Contract
- Cycles evaluates an OSL Script node in a lamp's node tree at each point it lights,
  with ``P`` = the lamp's position, ``I`` (= ``N``) the unit direction from the lamp
  toward the point and ``getattribute("path:ray_length")`` its distance (measured:
  tests/test_lamps.py); a point lamp of power W and emission closure ``C * emission()``
  gives a diffuse closure of albedo 1 the light ``W C / (4 pi^2 d^2)``.
- So :func:`lamp_for` gives a lamp: a POINT lamp of power :data:`LAMP_POWER` (4 pi^2)
  at the RSL light's position, whose Script node (:func:`write_lamp_osl`) evaluates the
  RSL light function at ``Ps = P + I t`` (the exact point lit) and emits
  ``Cl * t^2``: the cone, its smooth edge, barn doors, cookies (texture lookups),
  any distance falloff are the RSL code's own, exactly. ``shadow()`` in the light is 0
  there: the lamp's own shadow ray occludes (hard shadows, as the exact mode's rays);
  the lamp casts shadows only when the light calls ``shadow()`` or the rig says
  ``shadows`` (:func:`lamp_shadows`).
- Parameters are sockets holding the rig's values (else the folded defaults), in
  current space as a surface's rig lights take them: a point default given in
  ``"shader"`` space is not transformed by the lamp's own object space.
- The position: ``illuminate(pos, ...)`` where ``pos`` is a constant or a parameter
  (with the rig's value or its default); every ``illuminate`` of the light must agree.
- Not expressible (:func:`lamp_drops`, warning W4003 naming the light and what is
  dropped): ``solar()`` lights (a sun lamp's shader sees no point), a position computed
  in the shader, an ``illuminate`` without a position, a light that casts light from
  more than one position, and ambient-only lights (no ``illuminate``).

Imports no bpy; the add-on and the render worker (blender/scenes.py) build the lamp.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..diagnostics import Reporter
from ..ir import nodes as N
from ..ir.lights import LightShader, fold
from ..ir.walk import calls_in, walk_stmts
from ..kinds import DEFAULT_MODE

LAMP_POWER = 4.0 * math.pi ** 2  # watts: a point lamp of this power is RSL intensity 1


@dataclass
class Lamp:
    """What a Blender lamp needs to stand in for an RSL light; ``osl`` None when it
    cannot (``drops`` says why)."""

    name: str
    position: tuple[float, float, float] | None
    osl: str | None
    drops: list[str] = field(default_factory=list)
    shadows: bool = False  # the lamp casts shadows (see lamp_shadows)


def lamp_position(u: LightShader) -> tuple[tuple[float, float, float] | None, list[str]]:
    """The light's position (see the module docstring), and what is dropped if none."""
    lit = [s for s in walk_stmts(u.shader.body) if isinstance(s, N.Illuminate | N.Solar)]
    if any(isinstance(s, N.Solar) for s in lit):
        return None, ["its solar() light (a Blender sun lamp's shader sees no point to light)"]
    if not lit:
        return None, ["its light (no illuminate(): ambient light, which Cycles' world gives)"]
    found: set[tuple[float, float, float]] = set()
    for s in lit:
        pos = _value(s.position, u)
        if pos is None:
            return None, ["its light (the illuminate() position is computed in the shader; "
                          "a lamp stands at a fixed point)"]
        found.add(pos)
    if len(found) > 1:
        return None, ["its light (illuminate() from more than one position)"]
    return found.pop(), []


def _value(e: N.Expr | None, u: LightShader) -> tuple[float, float, float] | None:
    while isinstance(e, N.Convert):
        e = e.value
    if isinstance(e, N.Ref) and e.var.kind == "param":
        v = u.values.get(e.var.name)
    else:
        v = fold(e) if e is not None else None  # a constant point
    if isinstance(v, tuple | list) and len(v) == 3:
        return tuple(float(x) for x in v)  # type: ignore[return-value]
    return None


def lamp_shadows(u: LightShader) -> bool:
    """Whether the lamp casts shadows: when the rig's light does (``shadows``) or its code
    calls ``shadow()`` (whatever guards the call: a ``shadowname`` of "" still shadows)."""
    bodies = [u.shader.body, *(fn.body for fn in u.shader.functions)]
    return u.light.casts_shadows or any(c.name == "shadow" for b in bodies for c in calls_in(b))


def lamp_drops(u: LightShader) -> list[str]:
    """What physical mode drops of an RSL light shader file's light (W4003)."""
    return lamp_position(u)[1]


def write_lamp_osl(u: LightShader, reporter: Reporter) -> str | None:
    """The lamp's Script-node OSL: the light function evaluated at the point lit; its
    parameters are sockets with the rig's values."""
    from .assemble import write_osl

    name = (u.shader.source.rsplit("/", 1)[-1] or u.shader.name)
    return write_osl(u.shader, [], DEFAULT_MODE, reporter, name, overrides=dict(u.values),
                     lamp=True)


def lamp_for(u: LightShader, reporter: Reporter) -> Lamp:
    """The lamp standing in for rig light ``u`` (an RSL light shader file)."""
    position, drops = lamp_position(u)
    if position is None:
        return Lamp(u.light.name, None, None, drops)
    return Lamp(u.light.name, position, write_lamp_osl(u, reporter), drops, lamp_shadows(u))
