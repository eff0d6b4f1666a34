"""OSL code for RSL's ray-tracing built-ins: ``trace`` (RISpec 3.2 section 15.6),
PRMan's ``transmission``, ``indirectdiffuse`` and ``rayinfo``, and the ``gather``
statement's rays (emitters of ``osl/builtins.py``, signature ``fn(w, e) -> (text, prec)``
as in ``osl/calls.py``; the statement itself is ``lightloop.py``'s ``s_Gather``).

Mapping (exact mode; docs/design.md, "Ray tracing")
- Cycles' OSL ``trace()`` tests a ray and ``getmessage("trace", ...)`` reads the hit's
  geometry and its object's attributes; the shader of the surface hit is NOT run (there
  is no way to run it from OSL in Cycles). So the colour a ray sees is the hit object's
  colour (its RSL ``Cs``, OSL ``"object:color"``), 0 when the ray escapes.
- ``trace(P, R)``: one ray from P along R (the prelude's ``rsl_hit_color``).
- ``transmission(Psrc, Pdst)``: color 1 when nothing lies between, else 0 (occluders
  are opaque: their opacity is their shader's, which does not run).
- ``indirectdiffuse(P, N, samples)``: the mean of the colours seen by the k x k
  cosine-weighted hemisphere rays of ``occlusion()`` (k = ceil(sqrt(samples))).
- ``rayinfo(name, v)``: ``"depth"`` (OSL's ``path:ray_depth``) and ``"type"`` (from
  ``raytype()``); other names have no answer: W4002, 0, and v unchanged.
- Physical mode: ``trace(P, reflect(I, Nn))`` (no options) is a ``reflection(Nn)``
  closure (``physical.py``); another ``trace()`` and ``indirectdiffuse()`` keep their
  exact-mode answer there, with W4006 (``occlusion()``, ``transmission()`` and
  ``gather`` keep theirs silently: they measure geometry, not light).
- Options: ``"maxdist"`` bounds the rays; ``DROPPED`` options (sampling controls that
  Cycles' fixed grid replaces, bias, labels) are ignored with W4007; any other name is
  E4001.
"""

from __future__ import annotations

from contextvars import ContextVar
from typing import Any

from ..ir import nodes as N
from ..ir.walk import assigned_vars, walk_expr

Out = tuple[str, int]

#: options RenderMan renderers take that have no counterpart here (ignored, W4007)
DROPPED = ("samples", "samplecone", "bias", "label", "subset", "hitmode", "hitsides",
           "coneangle", "maxvariation", "environmentmap", "environmentspace", "adaptive",
           "distribution", "minsamples", "falloff", "falloffmode", "weight", "raytype",
           "hitsides", "shadertype")

#: rayinfo() names answered: name -> (RSL type, prelude helper)
RAYINFO = {"depth": ("float", "rsl_rayinfo_depth"), "type": ("string", "rsl_rayinfo_type")}


#: physical mode: locals of the shader body declared once as ``reflect(I, Nn)`` (and never
#: assigned again, Nn's variables neither): id(var) -> that call (set by physical.plan)
REFLECTIONS: ContextVar[dict[int, N.Call] | None] = ContextVar("REFLECTIONS", default=None)


def reflection_locals(body: N.Block) -> dict[int, N.Call]:
    """:data:`REFLECTIONS` of a shader body."""
    written = assigned_vars(body)
    out: dict[int, N.Call] = {}
    for st in body.stmts:
        if not isinstance(st, N.Declare) or st.init is None or id(st.var) in written:
            continue
        r = _unconverted(st.init)
        if (isinstance(r, N.Call) and r.name == "reflect" and len(r.args) == 2
                and all(id(x.var) not in written for x in walk_expr(r.args[1])
                        if isinstance(x, N.Ref))):
            out[id(st.var)] = r
    return out


def _unconverted(e: N.Expr) -> N.Expr:
    while isinstance(e, N.Convert):
        e = e.value
    return e


def mirror_normal(e: N.Expr) -> N.Expr | None:
    """The normal of a mirror ``trace(P, reflect(I, Nn))`` without options, the direction
    written out or a local of :data:`REFLECTIONS` (physical mode's sharp reflection
    closure), else None."""
    if not (isinstance(e, N.Call) and e.name == "trace" and len(e.args) == 2):
        return None
    r = _unconverted(e.args[1])
    if isinstance(r, N.Ref):
        r = (REFLECTIONS.get() or {}).get(id(r.var), r)
    if isinstance(r, N.Call) and r.name == "reflect" and len(r.args) == 2:
        return r.args[1]
    return None


def warn_at(w: Any, code: str, **args: Any) -> None:
    """Report warning ``code`` at the RSL statement being written."""
    d = w.rep.report(code, **args)
    file, line = w.at.last_line
    if line > 0:
        d.where = (file or w.source_name, line, 1)


def options(w: Any, name: str, rest: list[N.Expr], allowed: tuple[str, ...] = ("maxdist",)
            ) -> dict[str, str]:
    """The OSL text of the supported trailing ``"name", value`` pairs; W4007 for dropped
    ones, E4001 for unknown or non-constant names."""
    out: dict[str, str] = {}
    for i in range(0, len(rest) - 1, 2):
        key = rest[i]
        if not isinstance(key, N.Const):
            w.reject(f"{name}() with an option name that is not a constant",
                     "write the option name as a string literal")
        elif key.value in allowed:
            out[key.value] = f"(float)({w.expr(rest[i + 1])})"
        elif key.value in DROPPED:
            warn_at(w, "W4007", function=name, option=key.value)
        else:
            w.reject(f"{name}() option '{key.value}'",
                     f"the options are {', '.join(allowed) or 'none'} (ignored: "
                     f"{', '.join(DROPPED)})")
    return out


def trace(w: Any, e: N.Call) -> Out:
    planned = getattr(w, "plan", None)
    fallback = planned is not None and w.at.last_line in {(f, n) for _, f, n in
                                                          planned.fallbacks}
    if w.mode == "physical" and mirror_normal(e) is None and not fallback:  # W4001 said so
        warn_at(w, "W4006", construct="trace()", reason="no Cycles closure matches it "
                "here (a mirror is trace(P, reflect(I, N)) in a top-level assignment); it "
                "returns the hit object's colour")
    opts = options(w, "trace", e.args[2:])
    w.use("rsl_hit_color")
    p, r = w.expr(e.args[0]), w.expr(e.args[1])
    return f"rsl_hit_color({p}, {r}, {opts.get('maxdist', '0')})", 9


def transmission(w: Any, e: N.Call) -> Out:
    options(w, "transmission", e.args[2:], allowed=())
    w.use("rsl_transmission")
    return f"rsl_transmission({w.expr(e.args[0])}, {w.expr(e.args[1])})", 9


def indirectdiffuse(w: Any, e: N.Call) -> Out:
    if w.mode == "physical":
        warn_at(w, "W4006", construct="indirectdiffuse()", reason="the traced estimate "
                "is added to the picture, and Cycles' own diffuse closures gather the "
                "indirect light by path tracing as well")
    opts = options(w, "indirectdiffuse", e.args[3:])
    w.use("rsl_indirectdiffuse")
    args = ", ".join(w.expr(a) for a in e.args[:3])
    return f"rsl_indirectdiffuse({args}, {opts.get('maxdist', '0')})", 9


def rayinfo(w: Any, e: N.Call) -> Out:
    name, out = e.args
    if not isinstance(name, N.Const):
        w.reject("rayinfo() with a name computed at run time",
                 "give the name as a string literal")
        return "0", 9
    got = RAYINFO.get(name.value)
    if got is None or str(out.ty) != got[0]:
        warn_at(w, "W4002", function="rayinfo", name=name.value, type=str(out.ty))
        return "0", 9
    w.use(got[1])
    w.use("rsl_rayinfo_set")
    return f"rsl_rayinfo_set({w.expr(out)}, {got[1]}())", 9



GATHER_HELPERS = ("rsl_cone_dir", "rsl_gather_trace")  # the gather statement's

#: gather() outputs: name -> the OSL statement that sets the variable (``{v}``) for the
#: ray just traced from ``{p}`` along ``{d}`` (ir/gather.py states their meaning)
GATHER_OUTPUTS = {
    "surface:Ci": '{v} = color(1); getmessage("trace", "object:color", {v});',
    "surface:Cs": '{v} = color(1); getmessage("trace", "object:color", {v});',
    "ray:length": 'getmessage("trace", "hitdist", {v});',
    "ray:origin": "{v} = {p};",
    "ray:direction": "{v} = {d};",
    "primitive:P": 'getmessage("trace", "P", {v});',
    "primitive:N": 'getmessage("trace", "N", {v});',
    "primitive:Ng": 'getmessage("trace", "Ng", {v});',
}


def gather_statement(w: Any, s: N.Gather) -> None:
    """``gather`` as one OSL loop over the k x k cone grid (``rsl_cone_dir``), so that
    RSL's break and continue act on it; a hit sets the outputs and runs the body."""
    for h in GATHER_HELPERS:
        w.use(h)
    count = getattr(w, "gathers_written", 0)
    w.gathers_written = count + 1
    tag = f"rsl_g{count}"
    maxdist = w.expr(s.maxdist) if s.maxdist is not None else "0"
    w.line("{")
    with w.indented():
        w.line(f"point {tag}_p = {w.expr(s.position)};")
        w.line(f"vector {tag}_axis = {w.expr(s.direction)};")
        w.line(f"float {tag}_angle = {w.expr(s.angle)}, {tag}_max = {maxdist};")
        w.line(f"int {tag}_k = max(1, (int)ceil(sqrt({w.expr(s.samples)})));")
        w.line(f"for (int {tag}_i = 0; {tag}_i < {tag}_k * {tag}_k; {tag}_i++) {{")
        with w.indented():
            w.line(f"vector {tag}_d = rsl_cone_dir({tag}_axis, {tag}_angle, {tag}_k, "
                   f"{tag}_i / {tag}_k, {tag}_i % {tag}_k);")
            w.line(f"if (rsl_gather_trace({tag}_p, {tag}_d, {tag}_max)) {{")
            with w.indented():
                for name, target in s.outputs:
                    w.line(GATHER_OUTPUTS[name].format(v=w.expr(target), p=f"{tag}_p",
                                                       d=f"{tag}_d"))
                w.block(s.body)
            if s.other is not None and s.other.stmts:
                w.line("} else {")
                with w.indented():
                    w.block(s.other)
            w.line("}")
        w.line("}")
    w.line("}")
