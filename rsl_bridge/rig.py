"""The light rig: the scene's lights as plain data (no bpy), TOML in and out.

Contract
--------
A :class:`Rig` is an ordered list of :class:`Light` instances. Each light is one RSL light
shader with parameter values: a standard light of the RenderMan Interface Specification 3.2,
appendix A (``pointlight``, ``distantlight``, ``spotlight``, ``ambientlight``), PRMan's
``shadowspot``, the rectangular ``arealight`` (Blender's area light, sampled at ``samples``
stratified points in exact mode: docs/design.md, "Area lights"), or the path of an RSL light shader file (a name ending in ``.sl``). The same
rig feeds the OSL writer (exact mode unrolls ``illuminance`` over it) and the reference
evaluator. Points (``from``, ``to``) are in WORLD space (Blender's world: right-handed,
z up); RSL's ``"shader"`` space of a standard light is the world here.

``Light.params`` holds only the values that were given; :meth:`Light.resolved_params` fills
in the RSL defaults of a standard light (:data:`STANDARD_LIGHTS`, values copied from the
shader sources of RISpec 3.2 appendix A and PRMan's ``shadowspot.sl``). A colour given as
one number means that grey (RSL ``color c = 1``). Lights with ``shadows = true`` are
shadowed by traced rays; a ``shadowspot`` also is when its ``shadowname`` is not empty
(there are no shadow maps here: :attr:`Light.casts_shadows`).

TOML form (``Rig.to_toml`` writes it, ``Rig.from_toml`` reads it)::

    [coshaders]               # optional: co-shaders present (handle = class file)
    pattern = "stripes.sl"    # relative to the rig file

    [[light]]
    name = "key"              # optional: "<shader>_<n>" when left out; unique
    shader = "pointlight"     # or "spotlight", ..., or "lights/mylight.sl"
    category = ""             # optional: RSL __category (illuminance category filter)
    shadows = false           # optional
    [light.params]
    intensity = 40.0
    lightcolor = [1.0, 0.9, 0.8]   # or a single number
    from = [-3.0, -4.0, 5.0]

A rig may also name coordinate systems for shaders that use named spaces
(``transform("projector", P)``): ``[coordsys.projector]`` tables with a ``matrix`` or
``from``/``to``/``up``, read into :attr:`Rig.coordsys` (rsl_bridge.rigspaces).

Every problem with the text raises :class:`RigError` with the message and, where it is
known, the 1-based line of the TOML text it is about: unknown light type, unknown or
wrongly typed parameter, a number that is not finite (``nan``, ``inf``), unknown key,
duplicate name (two names are duplicates when their OSL spellings, :func:`osl_name`, are
the same: ``a b`` and ``a_b``), malformed or too deeply nested TOML.
A rig file that cannot be read raises OSError, as does one that is not a regular file or
is over the input size limit (:func:`rsl_bridge.source.read_input_bytes`).

Blender unit conversions (measured, see docs/cycles.md "Light units")
-------------------------------------------------------------------------
- Point light of power P watts (radius 0): ``pointlight`` intensity = P / (4 pi^2).
- Sun of strength S (angle 0): ``distantlight`` intensity = S / pi; ``to - from`` is the
  direction the light travels (the light object's -Z axis).
- Spot of power P: ``spotlight`` intensity = P / (4 pi^2) (Blender's spot is a point light
  masked by a cone), coneangle = spot_size / 2, conedeltaangle = spot_blend * spot_size / 2,
  beamdistribution = 0. Approximate: Blender blends the cone edge with a smoothstep in
  cosine space over (1 - cos(spot_size/2)) * spot_blend, RSL in angle space over
  conedeltaangle, and Blender has no cos^beamdistribution falloff inside the cone (hence 0).
- Area light (SQUARE, RECTANGLE) of power P: ``arealight`` with intensity = P / pi^2,
  width = size, height = size_y (size for a square), ``from`` its centre, ``to`` along
  its -Z axis (where it emits), ``xaxis`` its X axis. Measured: an area light of power P
  lights Cycles' diffuse closure 4 times as much as a point light of power P would from
  its centre (times the cosine of its own lobe), hence P / pi^2 = 4 P / (4 pi^2).
  A DISK or ELLIPSE is sampled as the rectangle of the same area (W4009).
- World colour C with strength k: ``ambientlight`` intensity = k, lightcolor = C (a uniform
  world of radiance C lights a white diffuse surface to exactly C, as RSL's ``ambient()``
  adds ``Cl``).
The inverse (rig -> Blender light settings) is :func:`blender_light_settings`.

Non-goals: parsing RSL light shader files (the front end does that), colour spaces other
than rgb, light transforms beyond the ``from``/``to`` points.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any, Literal

from .records import field, node, record, replace
from .rigspaces import coordsys_toml, read_coordsys
from .source import read_input_bytes

Vec3 = tuple[float, float, float]
ParamValue = float | Vec3 | str
ParamKind = Literal["float", "color", "point", "string"]


class RigError(Exception):
    """A rig that cannot be read: ``message`` and the 1-based TOML ``line`` (or None)."""

    def __init__(self, message: str, line: int | None = None, source: str = "<rig>") -> None:
        self.message = message
        self.line = line
        self.source = source
        where = f"{source}:{line}" if line is not None else source
        super().__init__(f"{where}: {message}")


@record(frozen=True)
class ParamSpec:
    """One parameter of a standard light: its RSL type and default value."""

    kind: ParamKind
    default: ParamValue


def _spot_params() -> dict[str, ParamSpec]:
    return {
        "intensity": ParamSpec("float", 1.0),
        "lightcolor": ParamSpec("color", (1.0, 1.0, 1.0)),
        "from": ParamSpec("point", (0.0, 0.0, 0.0)),
        "to": ParamSpec("point", (0.0, 0.0, 1.0)),
        "coneangle": ParamSpec("float", math.radians(30.0)),
        "conedeltaangle": ParamSpec("float", math.radians(5.0)),
        "beamdistribution": ParamSpec("float", 2.0),
    }


#: The standard light shaders and their parameters with RSL defaults (RISpec 3.2 appendix A;
#: ``shadowspot`` as in PRMan's shaders/shadowspot.sl; ``arealight`` is this project's,
#: ir/stdlights.sl). Table order is declaration order.
STANDARD_LIGHTS: dict[str, dict[str, ParamSpec]] = {
    "ambientlight": {
        "intensity": ParamSpec("float", 1.0),
        "lightcolor": ParamSpec("color", (1.0, 1.0, 1.0)),
    },
    "distantlight": {
        "intensity": ParamSpec("float", 1.0),
        "lightcolor": ParamSpec("color", (1.0, 1.0, 1.0)),
        "from": ParamSpec("point", (0.0, 0.0, 0.0)),
        "to": ParamSpec("point", (0.0, 0.0, 1.0)),
    },
    "pointlight": {
        "intensity": ParamSpec("float", 1.0),
        "lightcolor": ParamSpec("color", (1.0, 1.0, 1.0)),
        "from": ParamSpec("point", (0.0, 0.0, 0.0)),
    },
    "spotlight": _spot_params(),
    "shadowspot": {
        **_spot_params(),
        "shadowname": ParamSpec("string", ""),
        "samples": ParamSpec("float", 16.0),
        "width": ParamSpec("float", 1.0),
    },
    "arealight": {
        "intensity": ParamSpec("float", 1.0),
        "lightcolor": ParamSpec("color", (1.0, 1.0, 1.0)),
        "from": ParamSpec("point", (0.0, 0.0, 0.0)),
        "to": ParamSpec("point", (0.0, 0.0, -1.0)),
        "xaxis": ParamSpec("point", (1.0, 0.0, 0.0)),
        "width": ParamSpec("float", 1.0),
        "height": ParamSpec("float", 1.0),
        "samples": ParamSpec("float", 16.0),
    },
}


def is_shader_file(shader: str) -> bool:
    """True when ``shader`` names an RSL light shader file rather than a standard light."""
    return shader.endswith(".sl")


@node
class Light:
    """One light-shader instance of a rig (see the module docstring)."""

    name: str
    shader: str
    params: dict[str, ParamValue] = field(default_factory=dict)
    category: str = ""
    shadows: bool = False

    @property
    def is_standard(self) -> bool:
        return self.shader in STANDARD_LIGHTS

    def resolved_params(self) -> dict[str, ParamValue]:
        """All parameters: the RSL defaults of a standard light overridden by ``params``."""
        if not self.is_standard:
            return dict(self.params)
        spec = STANDARD_LIGHTS[self.shader]
        return {key: self.params.get(key, ps.default) for key, ps in spec.items()}

    def in_category(self, want: str) -> bool:
        """RSL category matching (RISpec 3.2 section 15.6): "name" admits a light whose
        ``category`` (comma-separated) lists name, "-name" the others, "" every light."""
        cats = {c.strip() for c in (self.category or "").split(",") if c.strip()}
        want = want.strip()
        if not want:
            return True
        if want.startswith("-"):
            return want[1:] not in cats
        return want in cats

    @property
    def casts_shadows(self) -> bool:
        """Traced shadows: ``shadows``, or a shadowspot with a non-empty ``shadowname``."""
        return self.shadows or (
            self.shader == "shadowspot" and self.resolved_params()["shadowname"] != ""
        )


@node
class Rig:
    """An ordered list of lights; the order is the order of the unrolled illuminance loop."""

    lights: list[Light] = field(default_factory=list)
    #: Named coordinate systems (``[coordsys.NAME]``, rsl_bridge.rigspaces): name -> the
    #: 16 numbers of the space-to-world matrix (row-vector convention).
    coordsys: dict[str, tuple[float, ...]] = field(default_factory=dict)
    # the co-shaders the scene names: handle -> class .sl file (sema/coshaders.py)
    coshaders: dict[str, str] = field(default_factory=dict)

    @classmethod
    def from_toml(cls, path: str | Path) -> Rig:
        """Read a rig file. Relative ``.sl`` shader paths are made relative to its folder.

        A file that cannot be read raises OSError (an I/O error, not a rig error); one that
        is not UTF-8 raises RigError."""
        path = Path(path)
        try:
            text = read_input_bytes(path).decode("utf-8")
        except UnicodeDecodeError as exc:
            raise RigError(f"the rig file is not UTF-8 text: {exc}", None, str(path)) from exc
        rig = cls.from_toml_text(text, str(path))
        for light in rig.lights:
            if is_shader_file(light.shader) and not Path(light.shader).is_absolute():
                light.shader = str(path.parent / light.shader)
        rig.coshaders = {k: v if Path(v).is_absolute() else str(path.parent / v)
                         for k, v in rig.coshaders.items()}
        return rig

    @classmethod
    def from_toml_text(cls, text: str, name: str = "<rig>") -> Rig:
        """Parse rig TOML ``text``; ``name`` is the source name used in error messages."""
        return _Reader(text, name).read()

    def to_toml(self) -> str:
        """The rig as TOML text that :meth:`from_toml_text` reads back to an equal rig."""
        out = ["# rsl_bridge light rig: points in world space"]
        for light in self.lights:
            out += ["", "[[light]]", f"name = {_toml_value(light.name)}"]
            out.append(f"shader = {_toml_value(light.shader)}")
            if light.category:
                out.append(f"category = {_toml_value(light.category)}")
            if light.shadows:
                out.append("shadows = true")
            if light.params:
                out.append("[light.params]")
                out += [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in light.params.items()]
        out += coordsys_toml(self.coordsys, _toml_key, _toml_float)
        if self.coshaders:
            out += ["", "[coshaders]"]
            out += [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in self.coshaders.items()]
        return "\n".join(out) + "\n"

    def write_toml(self, path: str | Path) -> Path:
        """Write the rig to ``path`` for :meth:`from_toml`, which reads relative ``.sl``
        paths against the file's folder: relative shader and co-shader paths (relative
        to this process's working folder) are written absolute."""
        def absolute(p: str) -> str:
            return p if Path(p).is_absolute() else str(Path(p).resolve())

        lights = [replace(light, shader=absolute(light.shader))
                  if is_shader_file(light.shader) else light for light in self.lights]
        rig = replace(self, lights=lights,
                      coshaders={k: absolute(v) for k, v in self.coshaders.items()})
        path = Path(path)
        path.write_text(rig.to_toml(), encoding="utf-8")
        return path

    def by_name(self, name: str) -> Light:
        for light in self.lights:
            if light.name == name:
                return light
        raise KeyError(name)


# --- TOML writing -------------------------------------------------------------------------


def _toml_key(key: str) -> str:
    import json  # (lazily: translation without a rig file does not need it)

    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else json.dumps(key)


def _toml_float(x: float) -> str:
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return repr(float(x))


def _toml_value(value: ParamValue) -> str:
    if isinstance(value, str):
        import json

        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, tuple):
        return "[" + ", ".join(_toml_float(c) for c in value) + "]"
    return _toml_float(value)


# --- TOML reading -------------------------------------------------------------------------

_LIGHT_KEYS = ("name", "shader", "category", "shadows", "params")
_KIND_WORDS = {
    "float": "a float (a finite number)",
    "color": "a color ([r, g, b] or one number)",
    "point": "a point ([x, y, z])",
    "string": "a string",
}


class _Reader:
    """Turns TOML text into a Rig, finding line numbers for semantic errors by scanning."""

    def __init__(self, text: str, source: str) -> None:
        self.text = text
        self.source = source
        self.lines = text.splitlines()
        self.headers = [
            i for i, line in enumerate(self.lines) if re.match(r"\s*\[\[\s*light\s*\]\]", line)
        ]

    def error(self, message: str, index: int | None = None, key: str | None = None) -> RigError:
        return RigError(message, self.line_of(index, key), self.source)

    def line_of(self, index: int | None, key: str | None) -> int | None:
        """1-based line of ``key`` inside the index-th ``[[light]]`` block (best effort)."""
        if index is None or index >= len(self.headers):
            return None
        start = self.headers[index]
        end = self.headers[index + 1] if index + 1 < len(self.headers) else len(self.lines)
        if key is not None:
            pattern = re.compile(
                rf"""\s*(?:{re.escape(key)}|"{re.escape(key)}"|'{re.escape(key)}')\s*="""
            )
            for i in range(start, end):
                if pattern.match(self.lines[i]):
                    return i + 1
        return start + 1

    def read(self) -> Rig:
        import tomllib  # only a rig file needs it (and it costs start-up time)

        try:
            data = tomllib.loads(self.text)
        except RecursionError as exc:  # tomllib recurses once per nested array or table
            raise RigError("malformed TOML: arrays or tables nested too deeply", None,
                           self.source) from exc
        except tomllib.TOMLDecodeError as exc:
            found = re.search(r"\(at line (\d+), column \d+\)", str(exc))
            message = re.sub(r"\s*\(at line \d+, column \d+\)", "", str(exc))
            raise RigError(
                f"malformed TOML: {message}", int(found.group(1)) if found else None, self.source
            ) from exc
        for key in data:
            if key not in ("light", "coordsys", "coshaders"):
                raise RigError(
                    f"unknown top-level key '{key}': a rig holds only [[light]], "
                    "[coordsys.NAME] and [coshaders] tables",
                    self._top_line(key),
                    self.source,
                )
        entries = data.get("light", [])
        if not isinstance(entries, list) or not all(isinstance(e, dict) for e in entries):
            raise RigError("'light' must be an array of tables ([[light]])", None, self.source)
        lights = [self.light(i, entry) for i, entry in enumerate(entries)]
        self.check_names(lights)
        from .sema.lenient import STANDARD_SPACES

        try:
            spaces = read_coordsys(data.get("coordsys", {}), STANDARD_SPACES)
        except ValueError as exc:
            name = str(exc).split(":", 1)[0].removeprefix("coordsys.")
            raise RigError(str(exc), self._top_line(f"coordsys.{name}")
                           or self._top_line("coordsys"), self.source) from None

        coshaders = data.get("coshaders", {})
        if not isinstance(coshaders, dict) or not all(
                isinstance(v, str) and v for v in coshaders.values()):
            raise RigError("[coshaders] maps handle names to .sl files: name = \"file.sl\"",
                           self._top_line("coshaders"), self.source)
        return Rig(lights, coordsys=spaces, coshaders=dict(coshaders))

    def check_names(self, lights: list[Light]) -> None:
        """Names are unique, and so are their OSL spellings (``osl_name``)."""
        seen: dict[str, str] = {}
        for i, light in enumerate(lights):
            if not light.name:
                raise self.error("a light name cannot be empty", i, "name")
            key = osl_name(light.name)
            if key in seen:
                other = seen[key]
                if other == light.name:
                    raise self.error(f"duplicate light name '{light.name}'", i, "name")
                raise self.error(f"light names {_show(other)} and {_show(light.name)} both "
                                 f"become '{key}' in OSL: rename one", i, "name")
            seen[key] = light.name

    def _top_line(self, key: str) -> int | None:
        pattern = re.compile(rf"\s*\[*\s*{re.escape(key)}\b")
        for i, line in enumerate(self.lines):
            if pattern.match(line):
                return i + 1
        return None

    def light(self, index: int, entry: dict[str, Any]) -> Light:
        for key in entry:
            if key not in _LIGHT_KEYS:
                raise self.error(
                    f"unknown key '{key}' in a light (expected one of {', '.join(_LIGHT_KEYS)};"
                    " shader parameters go in [light.params])",
                    index,
                    key,
                )
        shader = entry.get("shader")
        if not isinstance(shader, str) or not shader:
            raise self.error("a light needs a 'shader' string", index, "shader")
        if shader not in STANDARD_LIGHTS and not is_shader_file(shader):
            raise self.error(
                f"unknown light type '{shader}': expected one of "
                f"{', '.join(STANDARD_LIGHTS)}, or the path of an RSL light shader (.sl)",
                index,
                "shader",
            )
        name = entry.get("name", f"{Path(shader).stem}_{index + 1}")
        category = entry.get("category", "")
        shadows = entry.get("shadows", False)
        for key, value, want in (("name", name, str), ("category", category, str)):
            if not isinstance(value, want):
                raise self.error(f"light '{key}' must be a string", index, key)
        if not isinstance(shadows, bool):
            raise self.error("light 'shadows' must be true or false", index, "shadows")
        raw = entry.get("params", {})
        if not isinstance(raw, dict):
            raise self.error("light 'params' must be a table", index, "params")
        params = {k: self.param(index, name, shader, k, v) for k, v in raw.items()}
        return Light(name, shader, params, category, shadows)

    def param(self, index: int, name: str, shader: str, key: str, value: Any) -> ParamValue:
        spec = STANDARD_LIGHTS.get(shader)
        if spec is None:
            converted = _convert_free(value)
            if converted is None:
                raise self.error(
                    f"light '{name}': parameter '{key}' must be a finite number, a string or"
                    f" a list of 3 finite numbers, got {_show(value)}",
                    index,
                    key,
                )
            return converted
        if key not in spec:
            raise self.error(
                f"light '{name}': {shader} has no parameter '{key}' (it has {', '.join(spec)})",
                index,
                key,
            )
        converted = convert_param(spec[key].kind, value)
        if converted is None:
            raise self.error(
                f"light '{name}': parameter '{key}' of {shader} is "
                f"{_KIND_WORDS[spec[key].kind]}, got {_show(value)}",
                index,
                key,
            )
        return converted


def _is_number(value: Any) -> bool:
    """A finite number: TOML's nan and inf are no light's parameter values."""
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def osl_name(name: str) -> str:
    """The ASCII identifier a light's name becomes in OSL (socket and field prefixes).

    ASCII letters, digits and ``_`` stay; other ASCII characters become ``_``; a non-ASCII
    character becomes ``u`` and its code point in hex (``Área`` -> ``u00c1rea``); a name
    that does not start with a letter or ``_`` gets ``l_`` in front. Two lights of one rig
    must not share an OSL name (the reader reports it)."""
    out = "".join(ch if (ch.isascii() and (ch.isalnum() or ch == "_")) else
                  "_" if ch.isascii() else f"u{ord(ch):04x}" for ch in name)
    return out if out and not out[0].isdigit() else "l_" + out


def _triple(value: Any) -> Vec3 | None:
    if isinstance(value, list | tuple) and len(value) == 3 and all(map(_is_number, value)):
        return (float(value[0]), float(value[1]), float(value[2]))
    return None


def convert_param(kind: ParamKind, value: Any) -> ParamValue | None:
    """``value`` as a parameter of RSL type ``kind``, or None when it does not fit."""
    if kind == "float":
        return float(value) if _is_number(value) else None
    if kind == "string":
        return value if isinstance(value, str) else None
    if kind == "color" and _is_number(value):
        return (float(value),) * 3  # type: ignore[return-value]
    return _triple(value)


def _convert_free(value: Any) -> ParamValue | None:
    if _is_number(value):
        return float(value)
    if isinstance(value, str):
        return value
    return _triple(value)


def _show(value: Any) -> str:
    import json

    try:
        text = json.dumps(value) if isinstance(value, str | list | bool | dict) else repr(value)
    except (RecursionError, ValueError):  # a deeply nested array
        text = "a deeply nested array"
    return text if len(text) <= 40 else text[:37] + "..."


# --- default rig ----------------------------------------------------------------------------

#: Key light of :func:`default_rig`: above the camera side of every built-in scene
#: (their objects are ~unit size at the origin, cameras ~5 units away).
DEFAULT_KEY_FROM: Vec3 = (-3.0, -4.0, 5.0)
#: Intensity of the key pointlight (see :func:`default_rig` for the exposure it gives).
DEFAULT_KEY_INTENSITY = 50.0
#: Intensity of the ambient fill light of :func:`default_rig`.
DEFAULT_AMBIENT_INTENSITY = 0.05


def default_rig() -> Rig:
    """The rig used when none is given: one white pointlight "key" of intensity 50 at
    (-3, -4, 5) (a Blender point light of 50 * 4 pi^2 = 1974 W) and an ambientlight "fill"
    of intensity 0.05.

    Chosen so that the seed's ``plastic`` (Ka=1, Kd=0.5, Ks=0.5, roughness=0.1) is well
    exposed on the built-in scenes (unit-size objects at the origin, seen from about 5
    units). Ambient + diffuse, measured with rsl_bridge.scenes.shade_points at 64x64: the
    sphere's lit side peaks at 0.73 (mean 0.36), the plane 0.40 at its centre and 0.58 at
    its corner nearest the light; the specular highlight takes the sphere to about 1.3.
    """
    return Rig(
        [
            Light(
                "key",
                "pointlight",
                {
                    "intensity": DEFAULT_KEY_INTENSITY,
                    "lightcolor": (1.0, 1.0, 1.0),
                    "from": DEFAULT_KEY_FROM,
                },
            ),
            Light("fill", "ambientlight", {"intensity": DEFAULT_AMBIENT_INTENSITY}),
        ]
    )


# --- Blender conversions (pure functions; rsl_bridge/blender applies them) -----------------

FOUR_PI_SQUARED = 4.0 * math.pi * math.pi


def _vec(v: Any) -> Vec3:
    return (float(v[0]), float(v[1]), float(v[2]))


def _add(a: Vec3, b: Vec3) -> Vec3:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def _sub(a: Vec3, b: Vec3) -> Vec3:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def from_blender_point(power: float, color: Any, location: Any, name: str = "Point") -> Light:
    """Blender Point light (radius 0) -> pointlight, intensity = power / (4 pi^2)."""
    params: dict[str, ParamValue] = {
        "intensity": float(power) / FOUR_PI_SQUARED,
        "lightcolor": _vec(color),
        "from": _vec(location),
    }
    return Light(name, "pointlight", params)


def from_blender_sun(
    strength: float, color: Any, direction: Any, name: str = "Sun", location: Any = (0, 0, 0)
) -> Light:
    """Blender Sun (angle 0) -> distantlight, intensity = strength / pi.

    ``direction`` is the way the light travels (the object's -Z axis); from = location,
    to = location + direction.
    """
    origin = _vec(location)
    params: dict[str, ParamValue] = {
        "intensity": float(strength) / math.pi,
        "lightcolor": _vec(color),
        "from": origin,
        "to": _add(origin, _vec(direction)),
    }
    return Light(name, "distantlight", params)


def from_blender_spot(
    power: float,
    color: Any,
    location: Any,
    direction: Any,
    spot_size: float,
    spot_blend: float,
    name: str = "Spot",
) -> Light:
    """Blender Spot -> spotlight (see the module docstring for the approximation).

    intensity = power / (4 pi^2), coneangle = spot_size / 2,
    conedeltaangle = spot_blend * spot_size / 2, beamdistribution = 0.
    """
    origin = _vec(location)
    params: dict[str, ParamValue] = {
        "intensity": float(power) / FOUR_PI_SQUARED,
        "lightcolor": _vec(color),
        "from": origin,
        "to": _add(origin, _vec(direction)),
        "coneangle": float(spot_size) / 2.0,
        "conedeltaangle": float(spot_blend) * float(spot_size) / 2.0,
        "beamdistribution": 0.0,
    }
    return Light(name, "spotlight", params)


def from_blender_area(power: float, color: Any, location: Any, name: str = "Area",
                      direction: Any = (0.0, 0.0, -1.0), xaxis: Any = (1.0, 0.0, 0.0),
                      size: tuple[float, float] = (1.0, 1.0), samples: float = 16.0
                      ) -> Light:
    """Blender Area light (a rectangle; a disk as the rectangle of its area) ->
    arealight, intensity = power / pi^2 (measured: docs/cycles.md "Light units").
    ``direction``: where it emits (the object's -Z axis); ``xaxis``: its X axis."""
    origin = _vec(location)
    params: dict[str, ParamValue] = {
        "intensity": float(power) / math.pi ** 2,
        "lightcolor": _vec(color),
        "from": origin,
        "to": _add(origin, _vec(direction)),
        "xaxis": _vec(xaxis),
        "width": float(size[0]),
        "height": float(size[1]),
        "samples": float(samples),
    }
    return Light(name, "arealight", params)


def from_blender_world(color: Any, strength: float = 1.0, name: str = "world") -> Light:
    """Uniform world colour -> ambientlight, intensity = strength, lightcolor = colour."""
    params: dict[str, ParamValue] = {"intensity": float(strength), "lightcolor": _vec(color)}
    return Light(name, "ambientlight", params)


@record(frozen=True)
class BlenderLightSettings:
    """What a Blender light (or the world, kind 'WORLD') needs to stand in for an RSL light.

    ``energy`` is the light's power in watts (POINT, SPOT), the sun's strength (SUN) or the
    world strength (WORLD). ``direction`` (SUN, SPOT) is where the light shines (the object's
    -Z axis); ``location`` is ``from``. ``extra`` holds the RSL parameters a Blender light
    cannot hold (a spot's beamdistribution, shadowspot's shadow settings).
    """

    kind: Literal["POINT", "SUN", "SPOT", "AREA", "WORLD"]
    energy: float
    color: Vec3
    location: Vec3 = (0.0, 0.0, 0.0)
    direction: Vec3 = (0.0, 0.0, -1.0)
    spot_size: float = 0.0
    spot_blend: float = 0.0
    extra: dict[str, ParamValue] = field(default_factory=dict)
    size: tuple[float, float] = (0.0, 0.0)  # AREA: a rectangle's width and height
    xaxis: Vec3 = (1.0, 0.0, 0.0)  # AREA: the light object's X axis (along the width)


_SPOT_IN_BLENDER = ("intensity", "lightcolor", "from", "to", "coneangle", "conedeltaangle")


def physical_drops(light: Light) -> list[str]:
    """What of a standard ``light`` the Blender lamp that stands in for it in physical
    mode cannot reproduce (``blender_light_settings``): a spot's ``beamdistribution``
    (Cycles' spot has no cos^N falloff inside the cone), a shadowspot's shadow map. (An
    RSL light shader file's lamp runs the RSL code: osl/lamp.py says what it drops.)"""
    if not light.is_standard:
        return []
    p = light.resolved_params()
    out: list[str] = []
    beam = p.get("beamdistribution")
    if isinstance(beam, float | int) and beam != 0:
        out.append(f"beamdistribution {beam:g} (the cos^{beam:g} falloff inside the cone; "
                   "Cycles' spot has none)")
    if p.get("shadowname"):
        out.append(f"shadowname '{p['shadowname']}' (shadow maps; Cycles traces shadows)")
    return out


def blender_light_settings(light: Light) -> BlenderLightSettings | None:
    """The Blender light for a standard RSL light (the inverse of the ``from_blender_*``
    conversions); None for a light shader file, which has no Blender equivalent."""
    if not light.is_standard:
        return None
    p = light.resolved_params()
    color = _vec(p["lightcolor"])  # type: ignore[arg-type]
    intensity = float(p["intensity"])  # type: ignore[arg-type]
    if light.shader == "ambientlight":
        return BlenderLightSettings("WORLD", intensity, color)
    origin = _vec(p["from"])  # type: ignore[arg-type]
    if light.shader == "pointlight":
        return BlenderLightSettings("POINT", intensity * FOUR_PI_SQUARED, color, origin)
    direction = _sub(_vec(p["to"]), origin)  # type: ignore[arg-type]
    if light.shader == "distantlight":
        return BlenderLightSettings("SUN", intensity * math.pi, color, origin, direction)
    if light.shader == "arealight":
        return BlenderLightSettings(
            "AREA", intensity * math.pi ** 2, color, origin, direction,
            size=(float(p["width"]), float(p["height"])),  # type: ignore[arg-type]
            xaxis=_vec(p["xaxis"]), extra={"samples": p["samples"]})
    cone = float(p["coneangle"])  # type: ignore[arg-type]
    delta = float(p["conedeltaangle"])  # type: ignore[arg-type]
    extra = {key: p[key] for key in p if key not in _SPOT_IN_BLENDER}
    return BlenderLightSettings(
        "SPOT",
        intensity * FOUR_PI_SQUARED,
        color,
        origin,
        direction,
        spot_size=2.0 * cone,
        spot_blend=min(max(delta / cone, 0.0), 1.0) if cone > 0 else 0.0,
        extra=extra,
    )
