"""Co-shaders (RSL 2.0, PRMan 13.5+): the co-shaders a material or a rig names, and the
checking of ``getshader()``, ``getshaders()``, ``h->method(args)`` and ``h->member``.

Contract
- A :class:`CoShader` is a class (``class name(params) { members; methods }``) from its
  own ``.sl`` file, checked on its own (``pipeline.load_coshaders``), known by the handle
  the material or rig gives it (``--coshader NAME=FILE.sl``, ``Options.coshaders``, a
  rig's ``[coshaders]`` table). Its ``index`` (1-based, in the order named) is its
  handle's value at run time; ``null`` is 0. Handles are resolved at translation time:
  only the co-shaders present are known, and only those the shader fetches are compiled
  in (``CoshaderChecks.fetched``).
- ``getshader(NAME)``: NAME must be a constant string (E3030: co-shaders are resolved at
  translation time); one that is not present gives null with W4011, as a renderer gives
  null for a handle no ``Shader`` call declared.
- ``h->m(args)``: typed against every co-shader present that has a public method ``m``
  taking those arguments (the overload is chosen per co-shader, as for user functions);
  their return types must agree (E3032). ``h->x``: a member variable or parameter ``x``
  of the co-shaders present, likewise. Where no co-shader present has ``m`` or ``x``, the
  access can only run through a null handle or a co-shader without it: it gives 0 of the
  type the context expects, with W4012. ``Arrow.target`` holds ``[(CoShader, symbol)]``.
- Lowering (``ir/coshaders.py``) dispatches on the handle's value over those candidates.
- The rig's lights are handles too (:func:`light_entry`: a :class:`CoShader` whose
  ``light`` is the bound ``ir.lights.LightShader``, its index after the co-shaders'),
  reached only through ``getlights()``: their members are the light shader's parameters
  and their one method is ``void light(output vector L; output color Cl)`` (the light
  run at the shading point). ``getshader()`` and ``getshaders()`` never return one.
- ``getvar(h, NAME[, v])``, ``hasvar(h, NAME)``, ``hasmethod(h, NAME)``: NAME must be a
  constant string (E3033), like ``getlights("category", NAME)``'s (E3034).

Imports only the syntax tree and sema; runs no front end.
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

from ..records import field, node
from ..syntax import ast as A
from .calls import _match_cost
from .scopes import FunctionSym, Symbol
from .types import COLOR, ERROR, FLOAT, VECTOR, VOID, Type

#: the prefix of a light handle's name (``fetched`` holds co-shaders' and lights' names)
LIGHT_HANDLE = "light:"
#: the built-ins whose second argument names a member or method (a constant string)
QUERIES = ("getvar", "hasvar", "hasmethod")


@node(eq=False)
class CoShader:
    """One co-shader present: its handle, the value of that handle, and its checked class."""

    handle: str
    index: int
    path: str
    node: A.ClassDef | None  # None for a rig light
    params: list[Symbol] = field(default_factory=list)
    methods: dict[str, list[FunctionSym]] = field(default_factory=dict)
    fields: dict[str, Symbol] = field(default_factory=dict)  # members, then parameters
    smap: Any = None  # the SourceMap of its file (lowering locates its statements by it)
    info: Any = None  # its typecheck.ShaderInfo
    light: Any = None  # a rig light's ir.lights.LightShader (reached by getlights())
    fetches: set[str] = field(default_factory=set)  # the handles its own code fetches


def describe(catalogue: list[CoShader], lights: bool = False) -> str:
    """The co-shaders of ``catalogue`` by handle (and, with ``lights``, the rig's lights
    that getlights() returns, by name), for a diagnostic's help."""
    text = ", ".join(f"'{c.handle}'" for c in catalogue if c.light is None) or "none"
    if lights:
        names = [c.handle[len(LIGHT_HANDLE):] for c in catalogue if c.light is not None]
        text += "; lights (getlights()): " + (", ".join(f"'{n}'" for n in names) or "none")
    return text


def light_entry(u: Any, index: int) -> CoShader:
    """The handle of rig light ``u`` (an ``ir.lights.LightShader``): its parameters as
    members (uniform, the rig's values), its run at the shading point as ``light()``."""
    cs = CoShader(LIGHT_HANDLE + u.light.name, index, u.light.shader, None, light=u)
    for p in u.shader.params:
        if not p.var.name.startswith("__"):
            cs.fields[p.var.name] = Symbol(p.var.name, "param", p.var.ty, varying=False,
                                           writable=False)
    outs = [Symbol("L", "formal", VECTOR, output=True), Symbol("Cl", "formal", COLOR,
                                                                output=True)]
    cs.methods["light"] = [FunctionSym("light", None, VOID, outs)]
    return cs


class CoshaderChecks:
    """A mixin of ``typecheck.Checker``: ``self.coshaders`` is the catalogue and
    ``self.fetched`` the handles the program's ``getshader``/``getshaders`` calls reach."""

    coshaders: list[CoShader]
    fetched: set[str]

    def init_coshaders(self, catalogue: list[CoShader] | None) -> None:
        self.coshaders = list(catalogue or ())
        self.fetched = set()

    #: the names ``after_call`` looks at (calls.py calls it after a call to one resolved)
    after_call_names = frozenset(("getshader", "getshaders", "getlights", *QUERIES))

    def after_call(self, e: A.Call) -> None:
        """A resolved call's co-shader checks: what it fetches, a query's constant name."""
        if isinstance(e.target, FunctionSym) or e.target is None:
            return
        if e.name == "getshader" and e.args:
            self.note_getshader(e)
        elif e.name == "getshaders":
            self.fetched |= {c.handle for c in self.coshaders if c.light is None}
        elif e.name == "getlights":
            self.note_getlights(e)
        elif e.name in QUERIES and len(e.args) > 1 and not isinstance(e.args[1],
                                                                      A.StringLit):
            self.rep.report("E3033", e.args[1].span, name=e.name)  # type: ignore[attr-defined]

    def note_getlights(self, e: A.Call) -> None:
        """``getlights()`` or ``getlights("category", NAME)``: the rig lights of that
        category are fetched (``rig.Light.in_category``)."""
        args = e.args
        ok = len(args) in (0, 2) and all(isinstance(a, A.StringLit) for a in args)
        if not ok or (args and args[0].value != "category"):  # type: ignore[attr-defined]
            where = args[0].span if args else e.span
            self.rep.report("E3034", where)  # type: ignore[attr-defined]
            return
        want = args[1].value if args else ""  # type: ignore[attr-defined]
        self.fetched |= {c.handle for c in self.coshaders
                         if c.light is not None and c.light.light.in_category(want)}

    def note_getshader(self, e: A.Call) -> None:
        arg = e.args[0]
        if not isinstance(arg, A.StringLit):
            self.rep.report("E3030", arg.span)  # type: ignore[attr-defined]
            return
        if any(c.handle == arg.value and c.light is None for c in self.coshaders):
            self.fetched.add(arg.value)
        else:
            self.rep.report("W4011", arg.span, name=arg.value,  # type: ignore[attr-defined]
                            present=describe(self.coshaders))

    def coshader_access(self, e: A.Arrow, arg_types: list[Type],
                        expected: Type | None) -> Type:
        """The type of ``h->m(args)`` or ``h->x`` (see the module docstring)."""
        found: list[tuple[CoShader, Any]] = []
        for cs in self.coshaders:
            if e.args is None:
                sym = cs.fields.get(e.member)
                if sym is not None:
                    found.append((cs, sym))
                continue
            best = _best_method(cs.methods.get(e.member, ()), arg_types)
            if best is not None:
                found.append((cs, best))
        e.target = found
        if not found:
            what = "member" if e.args is None else "method"
            self.rep.report("W4012", e.span, what=what, name=e.member,  # type: ignore
                            present=describe(self.coshaders, lights=True))
            return expected if expected is not None and expected != ERROR else FLOAT
        types = {(sym.ret if isinstance(sym, FunctionSym) else sym.type) for _, sym in found}
        if len(types) > 1:
            self.rep.report("E3032", e.span, name=e.member,  # type: ignore[attr-defined]
                            types=", ".join(sorted(str(t) for t in types)))
            return ERROR
        for cs, sym in found:
            if isinstance(sym, FunctionSym) and cs.light is not None:
                self.mark_lights()  # type: ignore[attr-defined]  # it runs a rig light
            elif isinstance(sym, FunctionSym):
                self.note_user_call(sym)  # type: ignore[attr-defined]
            if isinstance(sym, FunctionSym):
                for i, (p, arg) in enumerate(zip(sym.params, e.args or (), strict=False)):
                    if p.output:
                        self.check_output_arg(SimpleNamespace(name=e.member),  # type: ignore
                                              arg, i, True)
        return types.pop()


def _best_method(methods: Any, arg_types: list[Type]) -> FunctionSym | None:
    best, best_cost = None, None
    for fn in methods:
        cost = _match_cost([(p.type, p.output) for p in fn.params], False, arg_types, True)
        if cost is not None and (best_cost is None or cost < best_cost):
            best, best_cost = fn, cost
    return best


def catalogue_entry(handle: str, index: int, path: str, checked: Any, smap: Any
                    ) -> CoShader | None:
    """The co-shader ``handle`` from a checked file: its first class; None without one."""
    info = next((s for s in checked.shaders if isinstance(s.node, A.ClassDef)), None)
    if info is None:
        return None
    node: A.ClassDef = info.node
    cs = CoShader(handle, index, path, node, list(info.params), smap=smap, info=info)
    by_node = {id(fn.node): fn for fn in checked.functions}
    for m in node.methods:
        fn = by_node.get(id(m))
        if fn is not None:
            cs.methods.setdefault(m.name, []).append(fn)
    for group in node.members:
        for d in group.declarators:
            if d.sym is not None:
                cs.fields[d.name] = d.sym
    for p in info.params:
        cs.fields.setdefault(p.name, p)
    return cs
