"""Assembly: a whole OSL file from the sections ``writer.Writer`` writes.

Input: the IR shader, the rig's lights (``ir.lights.LightShader``), the mode, a Reporter.
Output (:func:`write_osl`): the OSL text, or None after E4xxx diagnostics. The steps:

1. plan the lighting (:func:`plan_lighting`): physical mode's closure plan, and the rig
   lights some code of the shader can see (model only what the scene requires);
2. the shader's parameters and each light's socket group (:func:`shader_parameters`),
   with the fix-ups the body must do first (spaces of defaults, computed defaults);
3. the body (written first, so only what it reaches is emitted), then the user
   functions it called (callers first: writing one marks its callees used) and one
   function per light shader;
4. the file, in this order: header comment, the prelude helpers used, ``struct
   RslGlobals`` (the RSL globals the code uses), ``struct RslLights``, helpers written
   for this shader, light functions, user functions, the shader and its body.

``generic=True`` writes the all-lights-as-arrays baseline (``osl/generic.py``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..diagnostics import Reporter
from ..ir import nodes as N
from ..ir.coordsys import named_spaces
from ..ir.lights import LightShader, coerce, fold, reaching, socket_params
from ..ir.walk import assigned_vars, captured_vars
from ..kinds import DEFAULT_MODE, DTIME_SOCKET, NORMAL_SOCKET, TIME_SOCKET, ShaderKind
from ..rig import physical_drops
from ..sema.builtins import global_var
from ..sema.types import STRING, Type
from . import coordsys, prelude
from .bodies import Bodies, body_statements
from .messages import query_field
from .names import comment, osl_space, safe
from .writer import SPACE_HELPER, WriteError, Writer, const_text, zero

if TYPE_CHECKING:
    from ..ir.affine import AffineFold
    from . import physical

VERSION = "0.1.0"
#: The shader kinds this back end writes (a light shader as a preview of its light).
TRANSLATED_KINDS = (ShaderKind.SURFACE, ShaderKind.DISPLACEMENT, ShaderKind.LIGHT)

GLOBAL_INIT = {
    "P": "g.P = P;",
    "N": "g.N = isconnected(rsl_N_in) ? rsl_N_in : (backfacing() ? -N : N);  // RSL keeps "
         "the surface's own orientation; a displacement shader's Nout may replace it (bump)",
    "Ng": "g.Ng = backfacing() ? -Ng : Ng;",
    "E": "g.E = transform(\"camera\", \"common\", point(0, 0, 0));",
    "I": "g.I = P - transform(\"camera\", \"common\", point(0, 0, 0));  // RSL: P - eye",
    "Cs": "g.Cs = color(1); getattribute(\"object:color\", g.Cs);",
    "Os": "g.Os = color(1);",
    "dPdu": "g.dPdu = dPdu;  // replaced below from the UV map when it is connected",
    "dPdv": "g.dPdv = dPdv;",
    "time": f"g.time = {TIME_SOCKET};  // RSL time: the frame's, set from outside",
    "dtime": f"g.dtime = {DTIME_SOCKET};",
    "dPdtime": "g.dPdtime = dPdtime;",
    "ncomps": "g.ncomps = 3;",
    "Ci": "g.Ci = color(0);",
    "Oi": "g.Oi = color(1);",
    "alpha": "g.alpha = 1;",
}
#: Physical mode: a hit of a secondary ray (a reflection, a bounce) measures RSL's I from
#: the ray's origin, not the camera. Cycles' I is the unit vector from P toward that
#: origin and path:ray_length its distance (docs/cycles.md); a camera ray keeps the exact
#: P - eye above, so camera hits are the same in both modes.
SECONDARY_RAY = (
    "if (!raytype(\"camera\")) {  // a secondary ray's hit: RSL measures I from its origin",
    "    float rsl_ray_t = 0;",
    "    getattribute(\"path:ray_length\", rsl_ray_t);",
)
UV_GLOBALS = ("s", "t", "u", "v", "du", "dv", "dPdu", "dPdv")
ST_READ = (  # s, t: left out where the shader reads neither (global_init)
    "    point rsl_st = rsl_uv;",
    "    if (isconnected(rsl_st_in)) rsl_st = rsl_st_in;",
    "    else getattribute(\"st\", rsl_st);",
)
UV_INIT = (
    "{",
    "    // RSL u,v: the UV map; s,t: an 'st' UV map when present, else u,v. Cycles exports",
    "    // a UV map to OSL only when a node asks for it: the add-on links UV Map nodes to",
    "    // rsl_uv_in / rsl_st_in; unconnected, the active UV map is read directly.",
    "    point rsl_uv = point(0);",
    "    if (isconnected(rsl_uv_in)) rsl_uv = rsl_uv_in;",
    "    else getattribute(\"geom:uv\", rsl_uv);",
    *ST_READ,
    "    {assign}",
    "}",
)
# points, as the UV Map node's output is: a vector input would make Cycles put a
# conversion node (one more shader layer to JIT and call) on the link
UV_PARAMS = (
    '    point rsl_uv_in = 0 [[ string label = "UV (u, v)", string help = "Connect a UV Map '
    'node: the surface parameters u, v" ]],',
    '    point rsl_st_in = 0 [[ string label = "st (s, t)", string help = "Connect the st UV '
    'map (RenderMan texture coordinates s, t); unconnected: u, v" ]],',
)
N_PARAM = ('    normal rsl_N_in = 0 [[ string label = "N (bump)", string help = "Connect a '
           f'translated displacement shader\'s {NORMAL_SOCKET}: its N, as bump" ]],')
UV_ASSIGN = {
    "u": "g.u = rsl_uv[0];", "v": "g.v = rsl_uv[1];", "s": "g.s = rsl_st[0];",
    "t": "g.t = rsl_st[1];", "du": "g.du = filterwidth(rsl_uv[0]);",
    "dv": "g.dv = filterwidth(rsl_uv[1]);",
    # RSL dPdu, dPdv: P's derivatives along the UV map, solved from the screen
    # derivatives of P and of the (connected) UV map; Cycles' own otherwise
    "dPdu": "if (isconnected(rsl_uv_in)) g.dPdu = rsl_dPduv(P, rsl_uv, 0);",
    "dPdv": "if (isconnected(rsl_uv_in)) g.dPdv = rsl_dPduv(P, rsl_uv, 1);",
}
Fixup = tuple[N.Var, "str | N.Expr"]
_IN_SPACE = (N.SpaceTo, N.ColorFrom)  # a default given in a space (made once, not per call)


def write_osl(sh: N.Shader, lights: list[LightShader], mode: str, reporter: Reporter,
              source_name: str, generic: bool = False,
              overrides: dict[str, object] | None = None,
              spaces: dict[str, tuple[float, ...]] | None = None, lamp: bool = False,
              medium: bool = False, folded: AffineFold | None = None,
              named: list[str] | None = None) -> str | None:
    """The OSL text of one shader, or None after reporting why it cannot be written.

    ``generic`` writes the baseline that models nothing (all prelude helpers, every light
    type, the rig as arrays looped over at run time): only the benchmarks use it.
    ``spaces``: the rig's named coordinate systems (osl/coordsys.py); the others get zero
    defaults (the renderer sets them from the scene; api.py warns, W3015).
    ``lamp``: a light shader as a Blender lamp's emission (osl/lamp.py); ``medium``: a
    volume's extinction as a Cycles volume shader (osl/medium.py); ``folded``: an
    atmosphere folded into the closure for camera rays (ir/affine.py); ``named``: the
    caller's ``ir.coordsys.named_spaces(sh)``, when it has it already."""
    if sh.kind not in TRANSLATED_KINDS:
        hint = {ShaderKind.IMAGER: "an imager runs on a rendered image: rsl-bridge imager "
                "SHADER.sl IN.exr -o OUT.exr", ShaderKind.VOLUME: "a volume shader applies "
                "to a surface as its atmosphere: rsl2osl SURFACE.sl --atmosphere VOLUME.sl"
                }.get(sh.kind, "a transformation shader (RISpec's reserved type for "
                      "non-linear transformations) has no Cycles counterpart; surface, "
                      "displacement, light, volume (as an atmosphere) and imager shaders "
                      "translate")
        article = "an" if sh.kind[0] in "aeiou" else "a"
        reporter.report("E4001", sh.span, construct=f"{article} {sh.kind} shader",
                        mode="this version's", hint=hint)
        return None
    walked = body_statements(sh)
    plan, reach = plan_lighting(sh, lights, mode, reporter, source_name, walked)
    w = Writer(sh, [] if generic else reach, mode, reporter, source_name, plan, walked)
    w.spaces = dict(spaces or {})
    w.named_spaces = list(named) if named is not None else named_spaces(sh)
    w.lamp = lamp and sh.kind == ShaderKind.LIGHT
    w.medium = medium
    w.fold = folded
    if generic:
        from ..pipeline import standard_lights
        from .generic import make_generic

        w.generic = make_generic(lights, standard_lights())
    try:
        return _assemble(w, dict(overrides or {}))
    except WriteError as exc:
        reporter.report("E4001", construct=str(exc), mode=mode, hint="rewrite that part")
        return None
    finally:
        for construct, hint in dict(w.unsupported).items():
            d = reporter.report("E4001", construct=construct, mode=mode, hint=hint)
            file, line = w.unsupported_at.get(construct, ("", -1))
            if line > 0:  # the RSL statement being written (a file:line, no column)
                d.where = (file or source_name, line, 1)


def plan_lighting(sh: N.Shader, lights: list[LightShader], mode: str, rep: Reporter,
                  source_name: str, walked: Bodies | None = None
                  ) -> tuple[physical.Plan | None, list[LightShader]]:
    """Physical mode's closure plan (W4001 for each lighting call it keeps exact), and
    the rig lights the shader's code can see: ambient lights when it calls ambient(),
    others when an illuminance loop that remains admits them. ``walked``: the shader's
    ``writer.body_statements``, when the caller has it."""
    plan = None
    if walked is None:
        walked = body_statements(sh)
    run = {st.light for st in walked.of(N.RunLight)}  # light handles
    if mode == "physical" and sh.kind == ShaderKind.SURFACE:
        from . import physical  # physical mode only
        from .lamp import lamp_drops

        plan = physical.plan(sh)
        if plan.statements:  # closures that Cycles' own lamps light
            for u in lights:  # an RSL light file's lamp runs its code (osl/lamp.py)
                drops = physical_drops(u.light) if u.light.is_standard else lamp_drops(u)
                for dropped in drops:
                    rep.report("W4003", light=u.light.name, dropped=dropped)
        for construct, file, line in dict.fromkeys(plan.fallbacks):
            diag = rep.report("W4001", construct=construct, hint="it is computed over the "
                              "light rig as in exact mode and added as emission; only "
                              "assignments that always run (not in a branch or loop, "
                              "not after a return) and use lighting linearly map")
            diag.where = (file or source_name, line, 1)
        if run:
            rep.report("W4001", construct="a light handle's light()", hint="the light "
                       "runs at P as in exact mode; what the surface computes from it is "
                       "added as emission")
        loops = (bool(plan.fallbacks) or bool(run)
                 or walked.has(N.Illuminance, 0)
                 or any(fn.uses_lights and not fn.stdlib for fn in sh.functions))
        lights = [u for u in lights if u.ambient or loops]
    loops_of = walked.of(N.Illuminance)
    seen = {id(u) for loop in loops_of for u in reaching(loop, lights)}
    reach = [u for u in lights if (u.ambient and "ambient" in sh.builtins) or id(u) in seen
             or u.light.name in run]
    return plan, reach


def _assemble(w: Writer, overrides: dict[str, object]) -> str:
    sh = w.sh
    fixups: list[Fixup] = []
    params = shader_parameters(w, overrides, fixups)
    w.local_params = copied_params(sh, fixups, w.captured)
    body = w.body_section(prologue(w, fixups), sh.kind)
    lit = lit_shaders(w)
    lights = [w.light_section(sh) for sh in lit]  # light_sections: first, as writing them
    # marks the functions they call used
    functions = function_sections(w)
    body = w.expand_light_cache(body)  # now that every loop is written
    # functions a light shader calls go before the light functions, the others after
    # (they may hold illuminance loops, which call the light functions)
    of_lights = {id(fn) for sh in lit for fn in sh.functions}
    before = [sec for fn_id, sec in functions if fn_id in of_lights]
    after = [sec for fn_id, sec in functions if fn_id not in of_lights]
    used = used_globals(w)
    if used & {"dPdu", "dPdv"}:
        w.use("rsl_dPduv")
    if w.generic is not None:
        w.helpers |= prelude.available()
    out = header(w)
    out += prelude_part(w)
    out += globals_struct(w, used)
    out += w.generic.struct_lines(w) if w.generic is not None else lights_struct(w)
    for text in w.own_helpers.values():
        out += [text.rstrip(), ""]
    for section in before + lights + after:
        out += [*section, ""]
    out += shader_declaration(w, params, used)
    out.append("{")
    out += indented_global_init(used, sh.kind, w.mode)
    out += ["    " + line for line in coordsys.init_lines(w.named_spaces)]
    out += body
    out.append("}")
    return "\n".join(out) + "\n"


def header(w: Writer) -> list[str]:
    sh, lights = w.sh, w.lights
    names = comment(", ".join(f"{u.light.name} ({u.light.shader})" for u in lights))
    return [f"// Generated by rsl_bridge {VERSION} from {comment(w.source_name)}: {sh.kind} "
            f"\"{sh.name}\", {w.mode} mode.",
            f"// Lights: {len(lights)}" + (f": {names}" if lights else ""),
            *coordsys_header(w),
            "// Do not edit: re-translate the RSL source instead.", ""]


def coordsys_header(w: Writer) -> list[str]:
    """A line naming the named coordinate systems the shader needs, and their source."""
    if not w.named_spaces:
        return []
    parts = [f"{n} ({'the rig' if n in w.spaces else 'a Blender object'})"
             for n in w.named_spaces]
    return [f"// Coordinate systems: {comment(', '.join(parts))}"]


def prelude_part(w: Writer) -> list[str]:
    if not w.helpers:
        return []
    return ["// ---- RSL prelude: the built-ins this shader uses ----",
            prelude.emit(sorted(w.helpers)).rstrip(), ""]


def used_globals(w: Writer) -> set[str]:
    """The RSL globals the code reads or writes (with those its built-ins read), and what
    the outputs read: ``Ci``/``Oi`` of surfaces and light previews, ``P``/``N`` of a
    displacement shader (``Dout``, ``Nout``)."""
    sh = w.sh
    used = (set(sh.globals) | sh.globals_read | sh.globals_written) - {"L", "Cl", "Ol"}
    if sh.kind in (ShaderKind.SURFACE, ShaderKind.LIGHT):
        used |= {"Ci", "Oi"}
    if sh.kind == ShaderKind.DISPLACEMENT:
        used |= {"N"}
    return used | {"P"}


_COLOR, _POINT = Type("color"), Type("point")


def globals_struct(w: Writer, used: set[str]) -> list[str]:
    out = ["// ---- RSL globals (docs/design.md: RSL meaning, not Cycles') ----",
           "struct RslGlobals {"]
    kind, globs = w.sh.kind, w.sh.globals
    for name in sorted(used):
        var = globs.get(name)
        if var is not None:
            ty = var.ty
        else:
            gv = global_var(kind, name)
            ty = gv.type if gv is not None else (_COLOR if name in ("Ci", "Oi") else _POINT)
        out.append(f"    {w.decl(ty, name)};")
    out += coordsys.struct_fields(w.named_spaces)
    return [*out, "    color rsl_ambient;", "    float rsl_seq;", "};", ""]


def lights_struct(w: Writer) -> list[str]:
    if not w.lights:
        if w.needs_lights_struct():  # OSL has no empty struct: one unused field
            return ["struct RslLights { int rsl_none; };", ""]
        return []
    out = ["// ---- the light rig: each light's parameters ----", "struct RslLights {"]
    for u in w.lights:
        for p in socket_params(u.shader):
            out.append(f"    {w.decl(p.var.ty, u.prefix + safe(p.var.name))};")
    for name, ty in surface_messages(w):  # surface() in a light (osl/messages.py)
        value, has = query_field(name, ty)
        out += [f"    {w.decl(ty, value)};", f"    int {has};"]
    for u in w.used_cached_lights():  # a light's result at P (osl/lightloop.py)
        out += [f"    vector {u.prefix}rsl_L;", f"    color {u.prefix}rsl_Cl;",
                f"    int {u.prefix}rsl_lit;"]
    return [*out, "};", ""]


def surface_messages(w: Writer) -> list[tuple[str, Type]]:
    """Every (name, type) the rig's light shaders ask surface() for."""
    seen: dict[str, tuple[str, Type]] = {}
    for u in w.lights:
        for name, ty in w.queries(u.shader):
            seen.setdefault(query_field(name, ty)[0], (name, ty))
    return list(seen.values())


def function_sections(w: Writer) -> list[tuple[int, list[str]]]:
    """The user functions the body and the light functions reached (and their callees),
    callees first."""
    functions = list(w.sh.functions)
    for u in w.lights:
        functions += [fn for fn in u.shader.functions if fn not in functions]
    written: dict[int, list[str]] = {}
    for fn in reversed(functions):  # callers first: writing one marks its callees used
        if id(fn) in w.used_fns:
            written[id(fn)] = w.function_section(fn)
    return [(id(fn), written[id(fn)]) for fn in functions if id(fn) in written]


def light_sections(w: Writer) -> list[list[str]]:
    """One function per light shader: the previewed light itself, the rig's, or every
    standard light type for the generic baseline."""
    return [w.light_section(sh) for sh in lit_shaders(w)]


def lit_shaders(w: Writer) -> list[N.Shader]:
    """The light shaders written as functions, each once."""
    if w.generic is not None:
        return list(w.generic.kinds.values())
    shaders = [w.sh] if w.sh.kind == ShaderKind.LIGHT else []
    unique: dict[str, N.Shader] = {}
    for sh in [*shaders, *(u.shader for u in w.lights)]:
        unique.setdefault(sh.name, sh)
    return list(unique.values())


def copied_params(sh: N.Shader, fixups: list[Fixup],
                  memo: dict[int, list[tuple[N.Var, bool]]] | None = None) -> set[int]:
    """Parameters the body or a method assigns, or that need a fix-up: a local copy."""
    if not sh.params:  # (what is assigned matters only for a parameter)
        return {id(v) for v, _ in fixups}
    assigned = assigned_vars(sh.body)
    for fn in sh.functions:  # a method writing a class parameter writes the local copy
        assigned |= {id(v) for v, written in captured_vars(fn, memo=memo) if written}
    return {id(p.var) for p in sh.params if id(p.var) in assigned} | {id(v) for v, _ in fixups}


def prologue(w: Writer, fixups: list[Fixup]) -> list[str]:
    """The body's first lines: local copies of parameters, then their fix-ups."""
    lines = [f"{w.decl(p.var.ty, w.var_name(p.var))} = {safe(p.var.name)};"
             for p in w.sh.params if id(p.var) in w.local_params]
    for var, conv in fixups:
        name = w.var_name(var)
        if isinstance(conv, str):
            lines.append(f"{name} = {conv.format(name)};")
        else:
            lines.append(f"if (!isconnected({safe(var.name)})) {name} = {w.expr(conv)};")
    return lines


def shader_parameters(w: Writer, overrides: dict[str, object],
                      fixups: list[Fixup]) -> list[str]:
    """The shader's parameters, then each rig light's socket group."""
    out = [parameter_line(w, p, overrides, fixups) for p in w.sh.params]
    out += coordsys.param_lines(w.named_spaces, w.spaces)
    if w.generic is not None:
        return out + w.generic.param_lines(w)
    for u in w.lights:
        for p in socket_params(u.shader):
            label = const_text(f"{u.light.name} {p.var.name}", STRING)
            page = const_text(f"Light {u.light.name} ({u.light.shader})", STRING)
            meta = f"[[ string label = {label}, string page = {page} ]]"
            out.append(f"    {w.decl(p.var.ty, u.prefix + safe(p.var.name))} = "
                       f"{const_text(u.values[p.var.name], p.var.ty)} {meta},")
    return out


def parameter_line(w: Writer, p: N.Param, overrides: dict[str, object],
                   fixups: list[Fixup]) -> str:
    """One parameter with its default: a constant, a constant given in another space
    (converted by a fix-up), or computed in the body unless the socket is connected."""
    var = p.var
    default = p.default
    space = None
    if isinstance(default, _IN_SPACE) and isinstance(default.space, N.Const):
        inner = fold(default.value)
        if inner is not None:
            space = default.space.value
            default = N.Const(var.ty, False, inner)
            if isinstance(p.default, N.ColorFrom):
                w.use("rsl_ctransform")
                fixups.append((var, f'rsl_ctransform("{space}", "rgb", {{}})'))
            elif w.lamp:  # as the rig's lights in a surface: the folded point, in current
                space = None  # space (a lamp's own "shader" space is the lamp's)
            else:
                w.use(SPACE_HELPER[var.ty.base])
                fixups.append((var, f'{SPACE_HELPER[var.ty.base]}({osl_space(f"{chr(34)}{space}{chr(34)}")}, "common", {{}})'))
    value = fold(default) if default is not None else None
    if var.name in overrides:
        value, default = coerce(overrides[var.name], var.ty), N.Const(var.ty, False, 0.0)
    empty = zero(var.ty) if not var.ty.is_array else "{" + zero(var.ty) + "}"
    help_text = f"RSL parameter {var.name}"
    if default is None:
        text = empty
    elif value is not None:
        text = const_text(value, var.ty)
    else:  # reads globals or other parameters: the socket's own value is then unused
        text, space = empty, None
        fixups.append((var, default))
        help_text += "; its RSL default is computed unless the socket is connected"
    if space:
        help_text += f", given in '{space}' space"
    meta = f'[[ string label = "{var.name}", string help = "{help_text}" ]]'
    return f"    {'output ' if var.output else ''}{w.decl(var.ty, safe(var.name))} = {text} {meta},"


def shader_declaration(w: Writer, params: list[str], used: set[str]) -> list[str]:
    out = [f"shader {safe(w.sh.name)}(", *params]
    if any(n in used for n in UV_GLOBALS):
        out.extend(UV_PARAMS)
    if "N" in used and w.sh.kind == ShaderKind.SURFACE:
        out.append(N_PARAM)
    if "time" in used:  # 0.5: what Cycles' time is in a still render
        out.append(f'    float {TIME_SOCKET} = 0.5 [[ string label = "time (RSL)", string help = '
                   '"RSL time in seconds: the add-on drives it from the frame (frame / fps); '
                   'batch renders set it per frame" ]],')
    if "dtime" in used:
        out.append(f'    float {DTIME_SOCKET} = 0 [[ string label = "dtime (RSL)", string help = '
                   '"RSL dtime: the shutter length in seconds" ]],')
    out.append(output_param(w.sh))
    return out


def output_param(sh: N.Shader) -> str:
    if sh.kind == ShaderKind.DISPLACEMENT:
        return ('    output vector Dout = 0 [[ string help = "RSL P changes as a '
                'displacement (world-space offset): Material Output Displacement" ]],\n'
                '    output normal Nout = 0 [[ string help = "RSL N after the shader: link to '
                'a translated surface\'s N input for bump without moving the mesh" ]])')
    return '    output closure color Cout = 0 [[ string help = "RSL Ci and Oi as a closure" ]])'


#: (the globals used, shader kind, mode) -> indented_global_init's lines (global_init
#: is a function of these three alone)
_INITS: dict[tuple[frozenset[str], str, str], tuple[str, ...]] = {}


def indented_global_init(names: set[str], kind: str, mode: str = DEFAULT_MODE
                         ) -> tuple[str, ...]:
    """:func:`global_init`'s lines indented into the shader's body, made once per
    (names, kind, mode) in a process."""
    key = (frozenset(names), kind, mode)
    got = _INITS.get(key)
    if got is None:
        if len(_INITS) > 1024:  # (bounded in a long-lived process)
            _INITS.clear()
        got = _INITS[key] = tuple("    " + line if line else ""
                                  for line in global_init(names, kind, mode))
    return got


def global_init(names: set[str], kind: str, mode: str = DEFAULT_MODE) -> list[str]:
    out = ["RslGlobals g;"]
    for name in sorted(names):
        if name in GLOBAL_INIT:
            line = GLOBAL_INIT[name]
            if kind != ShaderKind.SURFACE:  # only a surface takes a bump normal
                line = line.replace("isconnected(rsl_N_in) ? rsl_N_in : ", "")
            out.append(line)
    eye = names & {"E", "I"}
    if eye and mode != DEFAULT_MODE and kind == ShaderKind.SURFACE:
        out += [*SECONDARY_RAY,
                *(["    g.E = P + I * rsl_ray_t;"] if "E" in eye else []),
                *(["    g.I = -I * rsl_ray_t;"] if "I" in eye else []), "}"]
    uv = [n for n in UV_GLOBALS if n in names]
    if uv:
        assign = " ".join(UV_ASSIGN[n] for n in uv)
        # no st read where s, t are unused: a getattribute per shading point that fails
        # on most meshes, which OSL's optimiser cannot drop
        st = "s" in uv or "t" in uv
        out.extend(line.replace("{assign}", assign) for line in UV_INIT
                   if st or line not in ST_READ)
    out.append("g.rsl_ambient = color(0);")
    out.append("g.rsl_seq = 0;")
    return out
