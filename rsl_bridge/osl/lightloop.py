"""Light loops in the OSL writer (exact mode): ``illuminance`` unrolled over the rig.

A mixin of ``writer.Writer``. What it writes (docs/design.md, "Lighting modes"):
- ``illuminance(...) body`` becomes one block per rig light that can reach it
  (``ir.lights.reaching``: not ambient, category admitted), the body written once per
  light; a body with ``break``, ``continue`` or ``return`` keeps a ``for`` loop over the
  lights instead (its jumps need one), as does a loop that a sampled light reaches (its
  points need one). Each light's pass calls that light's function
  (``rsl_light_<shader>``, written by ``Writer.light_section``) with ``Ps`` = the loop's
  position and the light's parameters from ``lights``, turns ``L`` around (RSL: from the
  surface to the light), traces a shadow ray for lights with ``casts_shadows`` (prelude
  ``rsl_unshadowed``), tests the illuminance cone (``rsl_incone``) and runs the body.
  ``lightsource()`` reads the current light's parameter (``calls.lightsource``, with
  :attr:`loop`).
- A light that loops at the global ``P`` reach is run once at the start of the body
  (:meth:`cached_lights`); those loops take its result from ``lights`` instead of
  calling it again.
- ``illuminate``/``solar`` inside a light function set ``L`` and mark the point lit.
- A sampled light (``ir.lights``: ``arealight``) is visited once per stratified point:
  the loop then runs over (light, point) pairs (:meth:`open_sampled_loop`), the point
  count read at run time from the light's ``samples`` socket, the point's index passed
  as the light function's ``__sample``; shadows are traced per point (soft shadows).
- ``ambient()``: the rig's ambient lights are run once at the start of the body into
  ``g.rsl_ambient`` (:meth:`light_setup`).
- The generic baseline (``osl/generic.py``) loops over every slot and light type.
"""

from __future__ import annotations

from typing import Any

from ..ir import nodes as N
from ..ir.lights import SAMPLE_PARAM, LightShader, reaching, socket_params
from ..ir.walk import expressions, walk_stmts
from ..records import record
from .messages import query_field, surface_answer
from .names import comment, safe


def zero_of(ty: Any) -> str:
    """An OSL zero of a surface() query's type (no surface answers it)."""
    return '""' if ty.base == "string" else ("matrix(0)" if ty.base == "matrix" else "0")


CACHE_MARK = "// @rsl-light-cache"  # replaced by the cached lights' runs (never output)


@record
class Loop:
    """The illuminance loop being written: its index variable and the lights it visits."""

    index: str
    reach: list[LightShader]


class LightLoopMixin:
    generic: Any = None  # generic.GenericRig when writing the generic baseline

    def init_light_loops(self) -> None:
        self.loop: Loop | None = None
        self.loop_count = 0
        self._cached: list[LightShader] | None = None
        self.cache_used: list[LightShader] = []  # cached lights a written loop took

    # ----------------------------------------------------------------- body set-up
    def light_setup(self) -> None:
        """``RslLights lights`` from the light sockets, and ``g.rsl_ambient``."""
        if self.generic is not None:
            self.generic.write_setup(self)
        if not self.lights:
            if self.needs_lights_struct():
                self.line("RslLights lights;  // the rig has no light this shader can see")
            return
        self.line("RslLights lights;")
        for u in self.lights:
            for p in socket_params(u.shader):
                name = u.prefix + safe(p.var.name)
                self.line(f"lights.{name} = {name};")
        self.surface_message_setup()
        self.light_cache_setup()
        ambient = [u for u in self.lights if u.ambient]
        if "ambient" not in self.sh.builtins or not ambient:
            return
        self.line("{  // ambient(): the sum of the rig's ambient lights")
        with self.indented():
            self.line("vector L = 0;")
            self.line("color Cl = 0;")
            for u in ambient:
                self.line(f"{self.light_call(u, 'g.P')};")
                self.line("g.rsl_ambient += Cl;")
        self.line("}")

    def needs_lights_struct(self) -> bool:
        """Whether some written code takes ``RslLights`` although no rig light is left."""
        return self.generic is None and not self.lights and any(
            fn.uses_lights for fn in self.sh.functions)

    def surface_message_setup(self) -> None:
        """The surface's answers to its lights' surface() queries (osl/messages.py)."""
        seen: set[str] = set()
        for u in self.lights:
            for name, ty in self.queries(u.shader):
                value, has = query_field(name, ty)
                if value in seen:
                    continue
                seen.add(value)
                p = surface_answer(self.sh, name, ty)
                given = self.var_name(p.var) if p is not None else zero_of(ty)
                if p is not None and p.var.ty != ty:
                    given = f"{self.type_name(ty)}({given})"
                self.line(f"lights.{value} = {given};")
                self.line(f"lights.{has} = {int(p is not None)};")

    def cached_lights(self) -> list[LightShader]:
        """The rig lights run once, at the body's start with ``Ps = P``, their ``L``, ``Cl``
        and lit flag kept in ``lights`` for every illuminance loop at ``P`` (RSL runs a
        light once per shading point; the reference caches the same way): lights that
        some loop at ``P`` reaches, that are not sampled (an area light's points differ
        per pass) and do not call ``random()``, in a shader that never assigns ``P``."""
        if self._cached is None:
            self._cached = self._find_cached()
        return self._cached

    def _find_cached(self) -> list[LightShader]:
        if self.generic is not None or "P" in self.sh.globals_written:
            return []
        loops = [st for st in self.walked.of(N.Illuminance) if at_P(st)]  # (writer.Bodies)
        seen = {id(u) for loop in loops for u in reaching(loop, self.lights)}
        return [u for u in self.lights if id(u) in seen and not u.ambient
                and not u.sampled and not calls_random(u.shader)]

    def light_cache_setup(self) -> None:
        """A mark where the cached lights run: :meth:`expand_light_cache` replaces it once
        every loop is written (only the lights some written loop took are run)."""
        if self.cached_lights():
            self.line(CACHE_MARK)

    def used_cached_lights(self) -> list[LightShader]:
        """The cached lights that a written loop took, in rig order."""
        return [u for u in self.cached_lights() if any(c is u for c in self.cache_used)]

    def expand_light_cache(self, lines: list[str]) -> list[str]:
        """``lines`` (the body) with the mark replaced by the runs of the used lights."""
        if not self._cached:  # no cached light: light_cache_setup wrote no mark
            return lines
        setup = []
        if self.used_cached_lights():
            setup.append("// the rig's lights at P, run once: the illuminance loops at P take these")
        for u in self.used_cached_lights():
            call = self.light_call(u, "g.P", L=f"lights.{u.prefix}rsl_L",
                                   Cl=f"lights.{u.prefix}rsl_Cl")
            setup.append(f"lights.{u.prefix}rsl_lit = {call};")
        out = []
        for line in lines:
            if line.strip() != CACHE_MARK:
                out.append(line)
                continue
            indent = line[:len(line) - len(line.lstrip())]
            out += [indent + text for text in setup]
        return out

    def lit_line(self, u: LightShader, s: N.Illuminance, sample: str = "0") -> str:
        """Run light ``u`` at the loop's ``rsl_Ps`` (or take its cached result)."""
        if at_P(s) and any(c is u for c in self.cached_lights()):
            if not any(c is u for c in self.cache_used):
                self.cache_used.append(u)
            c = f"lights.{u.prefix}rsl_"
            return f"rsl_lit = {c}lit; L = {c}L; Cl = {c}Cl;"
        return f"rsl_lit = {self.light_call(u, 'rsl_Ps', sample)};"

    def light_call(self, u: LightShader, ps: str, sample: str = "0", L: str = "L",
                   Cl: str = "Cl") -> str:
        """The call of ``u``'s light function at ``ps`` setting ``L`` and ``Cl``;
        ``sample``: the point index of a sampled light."""
        asks = [f"lights.{f}" for name, ty in self.queries(u.shader)
                for f in query_field(name, ty)]
        params = [f"(float){sample}" if p.var.name == SAMPLE_PARAM
                  else f"lights.{u.prefix}{safe(p.var.name)}" for p in u.shader.params]
        args = [ps, *params, *asks, L, Cl]
        return f"{light_function_name(u.shader)}({', '.join(args)})"

    def light_preview(self) -> None:
        """A light shader on its own: the surface shows the light that arrives at each of
        its points (Cl with Ps = P); its parameters are the shader's sockets."""
        sh = self.sh
        asks = [x for _name, ty in self.queries(sh) for x in (zero_of(ty), "0")]
        args = ", ".join(["P", *[self.var_name(p.var) for p in sh.params], *asks, "L", "Cl"])
        if getattr(self, "lamp", False):  # osl/lamp.py: the lamp's own emission
            self.lamp_body(args.replace("P, ", "rsl_Ps, ", 1))
            return
        self.line("// a light shader on its own: show the light it casts on this surface")
        self.line("vector L = 0;")
        self.line("color Cl = 0;")
        self.line(f"{light_function_name(sh)}({args});")
        self.line("g.Ci = Cl;")
        self.line("g.Oi = color(1);")

    def lamp_body(self, args: str) -> None:
        """The light shader as a Blender lamp's emission (docs/cycles.md): in a lamp's
        node tree Cycles gives P = the lamp's position, I = the unit direction toward
        the point lit and path:ray_length its distance; the lamp divides by the
        distance squared itself, so Cl is multiplied by it."""
        self.line("// the RSL light as this lamp's emission: Cl at the point lit, times the")
        self.line("// squared distance that Cycles' point lamp divides by")
        self.line("float rsl_t = 0;")
        self.line('getattribute("path:ray_length", rsl_t);')
        self.line("point rsl_Ps = P + I * rsl_t;")
        self.line("vector L = 0;")
        self.line("color Cl = 0;")
        self.line(f"{light_function_name(self.sh)}({args});")
        self.line("g.Ci = Cl * (rsl_t * rsl_t);")
        self.line("g.Oi = color(1);")

    # ----------------------------------------------------------------- statements
    def s_Illuminance(self, s: N.Illuminance) -> None:
        if self.generic is not None:
            self.generic.write_loop(self, s)
            return
        reach = reaching(s, self.lights)
        if not reach:
            self.line("// illuminance: no light of the rig reaches this loop")
            return
        self.loop_count += 1
        li = f"rsl_li{self.loop_count}" if self.loop_count > 1 else "rsl_li"
        names = comment(', '.join(u.light.name for u in reach))
        if not has_jump(s.body) and not any(u.sampled for u in reach):
            self.line(f"// illuminance over {len(reach)} light(s), unrolled: {names}")
            for u in reach:
                self.unrolled_light(s, u)
            return
        self.line(f"// illuminance over {len(reach)} light(s): {names}")
        self.open_light_loop(li, len(reach), s, reach)
        for k, u in enumerate(reach):
            kw = "if" if k == 0 else "else if"
            line = self.lit_line(u, s, f"{li}_s" if u.sampled else "0")
            self.line(f"{kw} ({li} == {k}) {{ {line} }}")
        self.line("if (rsl_lit) {")
        self.at.indent += 1
        self.line("L = -L;  // RSL: inside illuminance, L points from the surface to the light")
        for k, u in enumerate(reach):
            if u.light.casts_shadows:
                self.line(f"if ({li} == {k}) {self.shadow_line(u)}")
        self.cone_and_body(s, Loop(li, reach))

    def unrolled_light(self, s: N.Illuminance, u: LightShader) -> None:
        """One light's pass of an illuminance loop the rig fixes: a block of its own
        (no loop index to test), the body written once per light."""
        self.line(f"{{  // light {comment(u.light.name)}")
        self.at.indent += 1
        self.light_locals(s)
        self.line(self.lit_line(u, s))
        self.line("if (rsl_lit) {")
        self.at.indent += 1
        self.line("L = -L;  // RSL: inside illuminance, L points from the surface to the light")
        if u.light.casts_shadows:
            self.line(self.shadow_line(u))
        self.cone_and_body(s, Loop("0", [u]))

    def shadow_line(self, u: LightShader) -> str:
        self.use("rsl_unshadowed")
        dist = "0" if u.solar else "length(L)"
        return f"Cl *= rsl_unshadowed(rsl_Ps, L, {dist});"

    def open_light_loop(self, li: str, count: int, s: N.Illuminance,
                        reach: list[LightShader] | None = None) -> None:
        if reach is not None and any(u.sampled for u in reach):
            self.open_sampled_loop(li, reach)
        else:
            self.line(f"for (int {li} = 0; {li} < {count}; {li}++) {{")
            self.at.indent += 1
        self.light_locals(s)

    def light_locals(self, s: N.Illuminance) -> None:
        self.line("vector L = 0;")
        self.line("color Cl = 0;")
        if "Ol" in self.sh.globals_read:
            self.line("color Ol = color(1);  // RSL Ol: the light's opacity")
        self.line("int rsl_lit = 0;")
        self.line(f"point rsl_Ps = {self.expr(s.position)};")

    def open_sampled_loop(self, li: str, reach: list[LightShader]) -> None:
        """A loop over (light, point) pairs: ``{li}_end<k>`` counts the iterations up to
        light k; inside, ``{li}`` is the light's index and ``{li}_s`` the point's."""
        ends = []
        for k, u in enumerate(reach):
            before = ends[-1] if ends else "0"
            ends.append(f"{li}_end{k}")
            self.line(f"int {ends[-1]} = {before} + {self.sample_count(u)};")
        self.line(f"for (int {li}_f = 0; {li}_f < {ends[-1]}; {li}_f++) {{")
        self.at.indent += 1
        pick, start = str(len(reach) - 1), ends[-2] if len(reach) > 1 else "0"
        for k in range(len(reach) - 2, -1, -1):
            pick = f"({li}_f < {ends[k]} ? {k} : {pick})"
            if k > 0:
                start = f"({li} == {k} ? {ends[k - 1]} : {start})"
        if len(reach) > 1:
            start = f"({li} == 0 ? 0 : {start})"
        self.line(f"int {li} = {pick};")
        self.line(f"int {li}_s = {li}_f - {start};")

    def sample_count(self, u: LightShader) -> str:
        """The number of points of light ``u`` (``ir.lights.sample_grid``, from its
        ``samples`` socket at run time); 1 for a light that is not sampled."""
        if not u.sampled or not any(p.var.name == "samples" for p in u.shader.params):
            return "1"
        k = f"max(lights.{u.prefix}samples, 1.0)"
        return f"(int)(ceil(sqrt({k})) * ceil({k} / ceil(sqrt({k}))))"

    def cone_and_body(self, s: N.Illuminance, loop: Loop | None) -> None:
        """The end of an unrolled light loop: the illuminance cone test, the body, and
        the closing of the ``if (rsl_lit)`` and ``for`` blocks that were opened."""
        if s.axis is not None:
            self.use("rsl_incone")
            angle = self.expr(s.angle) if s.angle is not None else "M_PI"
            self.line(f"if (rsl_incone(L, {self.expr(s.axis)}, {angle})) {{")
        else:
            self.line("{")
        saved, self.loop = self.loop, loop
        with self.indented():
            self.block(s.body)
        self.loop = saved
        for _ in range(2):
            self.line("}")
            self.at.indent -= 1
        self.line("}")
        self.propagate_return(s)

    def s_RunLight(self, s: N.RunLight) -> None:
        """A light handle's ``light(L, Cl)`` (``ir/nodes.py``): the light's function at
        ``P``, as an unrolled loop at ``P`` runs it, without the loop's cone or body."""
        if self.generic is not None:
            self.reject("a light handle's light()", "the generic baseline has light slots, "
                        "not the rig's lights; translate it for its rig")
            return
        L, Cl = self.expr(s.L), self.expr(s.Cl)
        u = next((v for v in self.lights if v.light.name == s.light), None)
        if u is None:  # pragma: no cover - lowering takes handles from the same rig
            self.reject(f"light '{s.light}''s light() without the light", "report it: "
                        "osl/assemble.py plan_lighting keeps every light a handle runs")
            return
        self.line(f"{{  // light {comment(u.light.name)}: its light() at P")
        with self.indented():
            self.line("vector rsl_hL = 0;")
            self.line("color rsl_hCl = 0;")
            self.line(f"point rsl_hPs = {self.glob('P')};")
            call = self.light_call(u, "rsl_hPs", L="rsl_hL", Cl="rsl_hCl")
            self.line(f"int rsl_hlit = {call};")
            if u.ambient:
                self.line("rsl_hL = 0;  // an ambient light: its Cl, no direction")
            else:
                self.line("if (rsl_hlit) {")
                with self.indented():
                    self.line("rsl_hL = -rsl_hL;  // from the surface to the light")
                    if u.light.casts_shadows:
                        self.use("rsl_unshadowed")
                        dist = "0" if u.solar else "length(rsl_hL)"
                        self.line(f"rsl_hCl *= rsl_unshadowed(rsl_hPs, rsl_hL, {dist});")
                self.line("} else {")
                with self.indented():
                    self.line("rsl_hL = 0;")
                    self.line("rsl_hCl = 0;")
                self.line("}")
            self.line(f"{L} = rsl_hL;")
            self.line(f"{Cl} = rsl_hCl;")
        self.line("}")

    def s_Illuminate(self, s: N.Illuminate) -> None:
        self.emitting = "illuminate"  # what shadow() traces toward (osl/texcalls.py)
        self.line(f"L = Ps - {self.expr(s.position, 6)};")
        cond = "1"
        if s.axis is not None:
            self.use("rsl_incone")
            angle = self.expr(s.angle) if s.angle is not None else "M_PI"
            cond = f"rsl_incone(L, {self.expr(s.axis)}, {angle})"
        self.line(f"if ({cond}) {{")
        with self.indented():
            self.block(s.body)
            self.emitting = None
            self.line("rsl_lit = 1;")
        self.line("}")

    def s_Solar(self, s: N.Solar) -> None:
        if s.axis is None:
            self.reject("solar() without an axis", "environment lights are not translated yet")
            return
        self.line(f"L = {self.expr(s.axis)};")
        self.line("{")
        with self.indented():
            self.emitting = "solar"
            self.block(s.body)
            self.emitting = None
            self.line("rsl_lit = 1;")
        self.line("}")


def light_function_name(sh: N.Shader) -> str:
    return "rsl_light_" + sh.name


def has_jump(body: N.Block) -> bool:
    """Whether ``body`` holds a ``break``, ``continue`` or ``return`` (at any depth): such
    an illuminance loop stays a loop (its jumps need one); the others are unrolled."""
    return any(isinstance(st, N.Break | N.Continue | N.Return) for st in walk_stmts(body))


def at_P(s: N.Illuminance) -> bool:
    """Whether an illuminance loop's position is the global ``P`` itself."""
    pos = s.position
    return isinstance(pos, N.Ref) and pos.var.kind == "global" and pos.var.name == "P"


def calls_random(sh: N.Shader) -> bool:
    """Whether a light shader (or a function it calls) calls ``random()``: running it
    once or once per loop then gives different numbers, so it is not cached."""
    if "random" not in sh.builtins:  # (every built-in its code calls: no walk needed)
        return False
    bodies = [sh.body, *(fn.body for fn in sh.functions)]
    return any(isinstance(e, N.Call) and e.name == "random"
               for body in bodies for e in expressions(body))
