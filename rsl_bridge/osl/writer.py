"""OSL writer: IR expressions and statements -> OSL text, one section at a time.

Input: a ``nodes.Shader``, the rig's lights that reach it (``ir.lights.LightShader``),
the mode and a Reporter. ``assemble.py`` asks the writer for the sections of a file
(:meth:`Writer.function_section`, :meth:`Writer.light_section`, :meth:`Writer.body_section`)
and arranges them; it never touches the writer's state. What a section needs besides
its own lines is collected on the writer as it writes: the prelude helpers used
(:meth:`use`), helpers written for this shader only (:meth:`own_helper`), the user
functions called, and the constructs that cannot be translated (E4001, reported by
``assemble.write_osl``).

Built-in calls go through the OSL registry (``osl/builtins.py``): native calls, prelude
helpers, emitted code (``osl/calls.py``), or unsupported. Light loops (``illuminance``,
``illuminate``, ``solar``) are in ``osl/lightloop.py``.

Names: RSL globals are fields of ``struct RslGlobals g`` (``g.N``) in the shader and its
functions, locals ``g_N`` inside a light function (``light_section``); ``L``, ``Cl``,
``Ol`` are the light loop's locals. A shader parameter the body assigns is copied to a
local ``<name>_local``. Every RSL statement is preceded by a ``// file.sl:LINE``
comment, which ``api.compiler_messages`` uses to map OSL errors back to RSL lines.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import TYPE_CHECKING

from ..diagnostics import Reporter
from ..ir import nodes as N
from ..ir.coordsys import function_uses_named
from ..ir.lights import LightShader
from ..ir.walk import assigned_vars, captured_vars, has_return
from ..records import field, method_of, record
from ..sema.types import Type
from . import arrays, coordsys, tracecalls
from .bodies import Bodies, body_statements
from .builtins import OSL
from .lightloop import LightLoopMixin, light_function_name
from .messages import query_field, surface_queries
from .names import comment, osl_space, safe

if TYPE_CHECKING:
    from ..ir.affine import AffineFold
    from . import physical

OSL_TYPE = {"float": "float", "point": "point", "vector": "vector", "normal": "normal",
            "color": "color", "matrix": "matrix", "string": "string", "void": "void",
            "shader": "float"}  # a co-shader handle: its index, null = 0 (ir/coshaders.py)
PREC = {"||": 1, "&&": 2, "==": 3, "!=": 3, "<": 4, ">": 4, "<=": 4, ">=": 4, "+": 5,
        "-": 5, "*": 6, "/": 6}
SPACE_HELPER = {"point": "rsl_transform_point", "vector": "rsl_transform_vector",
                "normal": "rsl_transform_normal", "matrix": "rsl_space_matrix"}
LIGHT_LOCALS = ("Ps", "L", "Cl", "Ol")  # a light function's own variables
#: Prelude helpers the writer uses itself (the registry names those of the built-ins):
#: spaces and colour spaces of constructors, components of expressions, the light
#: loops' cone test and shadow rays (lightloop.py), dPdu/dPdv (assemble.py).
WRITER_HELPERS = (*SPACE_HELPER.values(), "rsl_ctransform", "rsl_comp", "rsl_incone",
                  "rsl_unshadowed", "rsl_dPduv", *tracecalls.GATHER_HELPERS)


class WriteError(Exception):
    pass


@record
class _Section:
    """Where the writer is: the lines of the section, the function or light being
    written, the indentation and the last RSL line commented."""

    lines: list[str] = field(default_factory=list)
    indent: int = 0
    fn: N.Function | None = None
    light: N.Shader | None = None
    last_line: tuple[str, int] = ("", -1)


#: (type's base, its array length, name) -> Writer.decl's text (a function of these alone)
_DECLS: dict[tuple[str, int | None, str], str] = {}
_REF, _CONST, _CONVERT = N.Ref, N.Const, N.Convert
# (writer class, node class) -> the writer's function for that node: "x_" + the class
# name for expressions, "s_" + it for statements (records.method_of: once per class)
_METHODS: dict[tuple[type, type], Callable] = {}


class _Indent:
    """``Writer.indented()``: one more level for the ``with`` block (a plain object: a
    ``contextmanager`` made a generator and a wrapper per use; the writer holds none, so
    that it is freed by reference counting, not left to the cycle collector)."""

    __slots__ = ("w",)

    def __init__(self, w: Writer) -> None:
        self.w = w

    def __enter__(self) -> None:
        self.w.at.indent += 1

    def __exit__(self, *exc: object) -> None:
        self.w.at.indent -= 1


class _Entered:
    """``Writer.section()``: the new section is the writer's for the ``with`` block (a
    plain object: a ``contextmanager`` made a generator and a wrapper per section)."""

    __slots__ = ("w", "new", "saved")

    def __init__(self, w: Writer, new: _Section) -> None:
        self.w, self.new = w, new

    def __enter__(self) -> list[str]:
        self.saved, self.w.at = self.w.at, self.new
        return self.new.lines

    def __exit__(self, *exc: object) -> None:
        self.w.at = self.saved


class Writer(LightLoopMixin):
    #: node class -> this class's x_/s_ function for it (filled on first use, per class:
    #: :meth:`expr` and :meth:`stmt` look the node's exact class up in one dict)
    _fns: dict[type, Callable] = {}

    def __init_subclass__(cls, **kw: object) -> None:
        super().__init_subclass__(**kw)
        cls._fns = {}

    def __init__(self, shader: N.Shader, lights: list[LightShader], mode: str,
                 reporter: Reporter, source_name: str,
                 plan: physical.Plan | None = None,
                 walked: Bodies | None = None) -> None:
        self.sh = shader
        #: :func:`body_statements` of the shader (its bodies walked once per write)
        self.walked = walked if walked is not None else body_statements(shader)
        self.lights = lights
        self.mode = mode
        self.rep = reporter
        self.source_name = source_name
        self.plan = plan
        self.helpers: set[str] = set()
        self.own_helpers: dict[str, str] = {}  # helpers written for this shader only
        self.unsupported: list[tuple[str, str]] = []
        self.unsupported_at: dict[str, tuple[str, int]] = {}  # construct -> first RSL line
        self.used_fns: set[int] = set()
        # var_name's answers, by id of the Var: in the shader and its functions, and in a
        # light function (what they depend on is fixed for the writer, but local_params,
        # whose setter forgets them)
        self._names: dict[int, str] = {}
        self._light_names: dict[int, str] = {}
        self._local_params: set[int] = set()
        self.closures: dict[str, str] = {}  # physical: captured term key -> closure local
        self.closure_of: dict[int, list[str]] = {}  # var id -> its closure locals
        self.closure_decls = 0  # where body_section declares the closures of nested blocks
        # walk.captured_vars memo; a RISpec definition of a built-in (ir/stdlib.sl) is a
        # top-level function calling no other: it captures nothing (its walk skipped;
        # tests/test_writer_memos.py checks every definition)
        self.captured: dict[int, list[tuple[N.Var, bool]]] = {
            id(fn): [] for fn in shader.functions if fn.stdlib and not fn.callees}
        self.asked: dict[int, list[tuple[str, Type]]] = {}  # light id -> surface_queries
        self.at = _Section()
        self.spaces: dict[str, tuple[float, ...]] = {}  # the rig's named coordinate systems
        self.named_spaces: list[str] = []  # those the shader uses (osl/coordsys.py)
        self.renames = shadowing_renames(shader, self.walked)
        self.lamp = False  # a light shader written as a lamp's emission (osl/lamp.py)
        self.medium = False  # a volume's extinction as a Cycles volume (osl/medium.py)
        self.fold: AffineFold | None = None  # an atmosphere folded into the closure (ir/affine.py)
        self._file_comments: dict[str, str] = {}  # a statement's file -> its line comment's
        self.init_light_loops()

    # ----------------------------------------------------------------- for emitters
    @property
    def shader_name(self) -> str:
        return self.sh.name

    @property
    def in_light(self) -> bool:
        """Writing a light shader's function (its globals are locals ``g_NAME``)."""
        return self.at.light is not None

    def use(self, helper: str) -> None:
        """The prelude helper ``helper`` is needed (emitted once, with its requirements)."""
        self.helpers.add(helper)

    def own_helper(self, name: str, text: str) -> None:
        self.own_helpers[name] = text

    def own_helper_name(self, prefix: str) -> str:
        return f"{prefix}{len(self.own_helpers)}"

    def reject(self, construct: str, hint: str) -> None:
        """``construct`` cannot be translated: E4001 with ``hint`` (the text goes on)."""
        self.unsupported.append((construct, hint))
        self.unsupported_at.setdefault(construct, self.at.last_line)

    def glob(self, name: str) -> str:
        """The OSL spelling of RSL global ``name`` where the writer is."""
        if self.at.light is not None:  # (in_light, without the property's call)
            return name if name in LIGHT_LOCALS else "g_" + name
        return name if name in ("L", "Cl", "Ol") else "g." + name

    def line(self, text: str) -> None:
        at = self.at
        at.lines.append(("    " * at.indent + text if at.indent else text) if text else "")

    def literal(self, value: object, ty: Type) -> str:
        return const_text(value, ty)

    def queries(self, light: N.Shader) -> list[tuple[str, Type]]:
        """``messages.surface_queries(light)``, found once per writer (the IR does not
        change while it is written)."""
        got = self.asked.get(id(light))
        if got is None:  # (no walk where the light calls no surface(): Shader.builtins
            # holds every built-in its code calls)
            got = self.asked[id(light)] = (surface_queries(light)
                                           if "surface" in light.builtins else [])
        return got

    # ----------------------------------------------------------------- sections
    def section(self, indent: int = 0, fn: N.Function | None = None,
                light: N.Shader | None = None) -> _Entered:
        """``with w.section(...) as lines:`` writes a new section's ``lines``; the one
        being written before is taken up again after the block."""
        return _Entered(self, _Section(indent=indent, fn=fn, light=light))

    def indented(self) -> _Indent:
        """``with w.indented():`` writes the block's lines one level deeper."""
        return _Indent(self)

    def function_section(self, fn: N.Function) -> list[str]:
        """A user function (or an RSL definition of a built-in) as an OSL function."""
        with self.section(fn=fn) as lines:
            assigned = assigned_vars(fn.body)
            params: list[str] = []
            copies: list[str] = []
            if needs_globals(fn):
                params.append("output RslGlobals g")
            if fn.uses_lights:
                params.append("RslLights lights")
            for p in fn.params:
                name = safe(p.name)
                if p.output:
                    params.append("output " + self.decl(p.ty, name))
                elif id(p) in assigned:
                    params.append(self.decl(p.ty, name + "_in"))
                    copies.append(f"{self.decl(p.ty, name)} = {name}_in;")
                else:
                    params.append(self.decl(p.ty, name))
            # class members, extern of a scope
            for var, written in captured_vars(fn, memo=self.captured):
                params.append(("output " if written else "") + self.decl(var.ty,
                                                                        self.var_name(var)))
            where = comment(f"{os.path.basename(fn.file) or self.source_name}:{fn.line}")
            self.line(f"// RISpec 3.2 definition of the built-in {fn.name}()" if fn.stdlib
                      else f"// RSL function {fn.name} ({where})")
            self.line(f"{self.type_name(fn.ret)} {function_name(fn)}({', '.join(params)})")
            self.line("{")
            with self.indented():
                for c in copies:
                    self.line(c)
                self.block(fn.body)
            self.line("}")
        return lines

    def light_section(self, sh: N.Shader) -> list[str]:
        """A light shader as ``int rsl_light_<name>(Ps, params..., L, Cl)``: 1 when it lit
        ``Ps`` (its illuminate or solar ran)."""
        with self.section(light=sh) as lines:
            params = [self.decl(p.var.ty, safe(p.var.name)) for p in sh.params]
            for name, ty in self.queries(sh):  # surface() answers (osl/messages.py)
                value, has = query_field(name, ty)
                params += [self.decl(ty, value), f"int {has}"]
            sig = ", ".join(["point Ps", *params, "output vector L", "output color Cl"])
            self.line(f"// light shader '{sh.name}' "
                      f"({comment(os.path.basename(sh.source) or 'stdlights.sl')})")
            self.line(f"int {light_function_name(sh)}({sig})")
            self.line("{")
            with self.indented():
                self.line("int rsl_lit = 0;")
                for name, var in sorted(sh.globals.items()):
                    if name not in LIGHT_LOCALS:
                        init = ('transform("camera", "common", point(0, 0, 0))'
                                if name == "E" else zero(var.ty))
                        self.line(f"{self.decl(var.ty, 'g_' + name)} = {init};")
                assigned = assigned_vars(sh.body)
                for p in sh.params:
                    if id(p.var) in assigned:
                        self.reject(f"assigning the light parameter '{p.var.name}'",
                                    "copy it into a local variable first")
                self.block(sh.body)
                self.line("return rsl_lit;")
            self.line("}")
        return lines

    def body_section(self, prologue: list[str], kind: str) -> list[str]:
        """The shader body: the rig's parameters into ``lights``, ``ambient()``, the
        ``prologue`` (parameter fix-ups), the RSL body, then the outputs."""
        with self.section(indent=1) as lines:
            self.light_setup()
            for text in prologue:
                self.line(text)
            # closures captured inside a block (or the loop a return needs) are declared
            # here, so the outputs see them (closure_statement)
            self.closure_decls = len(lines)
            wrap = self.walked.has(N.Return, 0)  # has_return(self.sh.body)
            if wrap:
                self.line("int rsl_returned = 0;")
                self.line("for (int rsl_once = 0; rsl_once < 1; rsl_once++) {  "
                          "// RSL return -> break")
                self.at.indent += 1
            if kind == "light":
                self.light_preview()
            else:
                self.block(self.sh.body)
            if wrap:
                self.at.indent -= 1
                self.line("}")
            self.outputs(kind)
        return lines

    def outputs(self, kind: str) -> None:
        if kind == "displacement":
            self.line("Dout = g.P - P;")
            self.line("Nout = g.N;")
            return
        if self.medium:  # Oi holds the extinction, Ci the emission (osl/medium.py)
            self.line("Cout = g.Oi[0] * absorption() + g.Ci * emission();")
            return
        terms = ""
        if self.closure_of:  # physical mode's closures (closure_statement)
            ci = next((v for v in self.sh.globals.values() if v.name == "Ci"), None)
            terms = "".join(f" + {c}" for c in self.closure_of.get(id(ci), [])) if ci else ""
        self.line(f"Cout = g.Ci * emission(){terms};")
        self.transparency("g.Oi")
        if self.fold is not None:  # camera rays see the atmosphere (ir/affine.py)
            fold = self.fold
            a, b, o = (self.var_name(v) for v in (fold.ci_at, fold.ci_plus, fold.oi_at))
            scaled = f" + ({b} - {a}) * ({terms[3:]})" if terms else ""
            self.line(f'if (raytype("camera")) {{  // atmosphere \'{fold.shader}\', folded')
            with self.indented():
                self.block(N.Block(0, "", list(fold.stmts)))
                self.line(f"Cout = {a} * emission(){scaled};")
                self.transparency(o)
            self.line("}")

    def transparency(self, oi: str) -> None:
        """``Cout += (1 - Oi) transparent()``, guarded by ``Oi != 1``: where Oi folds to 1
        (most surfaces), OSL's optimiser drops the closure and its JIT code (measured
        about 1 ms of CPU per render); elsewhere the picture is the same, since the
        closure's weight is 0 exactly where the guard skips it."""
        self.line(f"if ({oi} != color(1))")
        self.line(f"    Cout += (color(1) - {oi}) * transparent();")

    # ----------------------------------------------------------------- names
    @property
    def local_params(self) -> set[int]:
        """ids of the shader parameters the body changes: written as a local copy."""
        return self._local_params

    @local_params.setter
    def local_params(self, ids: set[int]) -> None:
        self._local_params = ids
        self._names.clear()
        self._light_names.clear()

    def var_name(self, v: N.Var) -> str:
        """The OSL name of ``v`` where the writer is (remembered per Var)."""
        memo = self._names if self.at.light is None else self._light_names
        got = memo.get(id(v))
        if got is None:
            got = memo[id(v)] = self._var_name(v)
        return got

    def _var_name(self, v: N.Var) -> str:
        key = id(v)
        renamed = self.renames.get(key)
        if renamed is not None:
            return renamed
        if key in self._local_params and self.at.light is None:
            return safe(v.name) + "_local"  # (a light function has its own parameters)
        if v.kind == "global":
            return self.glob(v.name)
        return safe(v.name)

    def type_name(self, t: Type) -> str:
        base = OSL_TYPE.get(t.base)
        if base is None:
            raise WriteError(f"type {t} has no OSL equivalent")
        return base

    def decl(self, t: Type, name: str) -> str:
        key = (t.base, t.array, name)
        got = _DECLS.get(key)
        if got is None:
            if len(_DECLS) > 8192:  # (bounded in a long-lived process)
                _DECLS.clear()
            got = _DECLS[key] = self._decl(t, name)
        return got

    def _decl(self, t: Type, name: str) -> str:
        if t.is_array:
            if t.array == 0:
                raise WriteError("resizable arrays have no OSL equivalent")
            return f"{self.type_name(t)} {name}[{t.array}]"
        return f"{self.type_name(t)} {name}"

    # ----------------------------------------------------------------- expressions
    def expr(self, e: N.Expr, parent: int = 0) -> str:
        cls = type(e)
        # the leaves, most nodes, inline (x_Ref, x_Const: precedence 9, never bracketed)
        if cls is _REF:
            var = e.var  # type: ignore[attr-defined]
            memo = self._names if self.at.light is None else self._light_names
            got = memo.get(id(var))
            return got if got is not None else self.var_name(var)
        if cls is _CONST:
            value = e.value  # type: ignore[attr-defined]
            if value.__class__ is float and value - value == 0.0:  # finite: fmt_float's
                text = repr(value)
                return text if "e" in text or "." in text else text + ".0"
            return const_text(value, e.ty)  # type: ignore[attr-defined]
        fn = self._fns.get(cls)
        if fn is None:
            fn = self._fns[type(e)] = method_of(self, "x_", e, _METHODS)
        text, prec = fn(self, e)
        return f"({text})" if prec < parent else text

    def x_Const(self, e: N.Const):
        return const_text(e.value, e.ty), 9

    def x_Ref(self, e: N.Ref):
        return self.var_name(e.var), 9

    def x_Convert(self, e: N.Convert):
        inner = self.expr(e.value)
        if e.ty.is_array:  # T[n] passed to a T[] parameter: the array itself
            return inner, 9
        if e.ty.base == "matrix" and e.value.ty.is_float:
            return f"matrix({inner})", 9
        return f"{self.type_name(e.ty)}({inner})", 9

    def x_Unary(self, e: N.Unary):
        inner = self.expr(e.value, 8)
        if inner.startswith("-"):  # "--x" is OSL's decrement: a syntax error
            inner = f"({inner})"
        return f"{e.op}{inner}", 8

    def x_Binary(self, e: N.Binary):
        a, b = e.left, e.right
        if e.op == ".":
            return f"dot({self.expr(a)}, {self.expr(b)})", 9
        if e.op == "^":
            return f"cross({self.expr(a)}, {self.expr(b)})", 9
        if e.op == "/" and b.ty.base == "matrix" and a.ty.is_float:
            # RSL 1/m is the inverse; OSL's matrix division is m1 * inverse(m2) (checked)
            return f"matrix({self.expr(_unpromote(a))}) / {self.expr(b, 7)}", 6
        p = PREC[e.op]
        if e.op in ("&&", "||"):
            return f"{self.truth(a, p)} {e.op} {self.truth(b, p + 1)}", p
        if p >= 5:  # OSL mixes float and triple operands itself: drop the promotion
            if isinstance(a, _CONVERT):
                a = _unpromote(a)
            if isinstance(b, _CONVERT):
                b = _unpromote(b)
        return f"{self.expr(a, p)} {e.op} {self.expr(b, p + 1)}", p

    def truth(self, e: N.Expr, prec: int) -> str:
        if isinstance(e, N.Binary) and e.op in PREC and PREC[e.op] <= 4:
            return self.expr(e, prec)
        return f"({self.expr(e)} != 0)"

    def x_Select(self, e: N.Select):
        return (f"{self.expr(e.cond, 1)} ? {self.expr(e.then, 1)} : {self.expr(e.other, 1)}",
                0)

    def x_Construct(self, e: N.Construct):
        return f"{self.type_name(e.ty)}({', '.join([self.expr(i) for i in e.items])})", 9

    def x_SpaceTo(self, e: N.SpaceTo):
        named = coordsys.space_to(self, e)  # a named coordinate system (osl/coordsys.py)
        if named is not None:
            return named
        helper = SPACE_HELPER[e.ty.base]
        self.use(helper)
        if e.ty.base == "matrix":  # the space-to-current matrix times the value
            return f"{helper}({self.expr(e.space)}, \"current\") * {self.expr(e.value, 6)}", 6
        return f"{helper}({osl_space(self.expr(e.space))}, \"common\", {self.expr(e.value)})", 9

    def x_ColorFrom(self, e: N.ColorFrom):
        self.use("rsl_ctransform")
        return f"rsl_ctransform({self.expr(e.space)}, \"rgb\", {self.expr(e.value)})", 9

    def x_Index(self, e: N.Index):
        idx, base = e.index, e.base
        if not isinstance(base, N.Ref | N.Index) and base.ty.is_triple:
            # OSL cannot index a call or an expression: rsl_comp takes its value
            self.use("rsl_comp")
            return f"rsl_comp({self.expr(base)}, {self.expr(idx)})", 9
        if isinstance(idx, N.Const):  # truncated and clamped, as RSL indices are
            count = base.ty.array if base.ty.is_array else 3
            k = int(max(-1.0, min(float(idx.value), 1e9)))
            text = str(min(max(k, 0), count - 1) if count else max(k, 0))
        else:
            text = f"(int)({self.expr(idx)})"
        return f"{self.expr(base, 9)}[{text}]", 9

    def x_ArrayLit(self, e: N.ArrayLit):
        return "{" + ", ".join([self.expr(i) for i in e.items]) + "}", 9

    def x_CallUser(self, e: N.CallUser):
        fn = e.func
        self.used_fns.add(id(fn))
        args = []
        if needs_globals(fn):
            args.append("g")
        if fn.uses_lights:
            args.append("lights")
        args.extend(self.expr(a) for a in e.args)
        args.extend(self.var_name(v) for v, _ in captured_vars(fn, memo=self.captured))
        return f"{function_name(fn)}({', '.join(args)})", 9

    def x_Call(self, e: N.Call):
        """A built-in call, as the OSL registry says."""
        impl = OSL[e.name]
        if impl.how == "emit":
            assert impl.emit is not None
            return impl.emit(self, e)
        if impl.how in ("unsupported", "lowered"):
            self.reject(e.name, impl.reason or "it should have been lowered (a bug)")
            return "0", 9
        if impl.how == "helper":
            self.use(impl.osl)
        args = [self.expr(a) for a in e.args]
        if impl.nest and len(args) > 2:
            text = args[0]
            for a in args[1:]:
                text = f"{impl.osl}({text}, {a})"
            return text, 9
        call = f"{impl.osl}({', '.join(args)})"
        if impl.cast:  # OSL picks noise()'s result type from the context: name it always
            return f"({self.type_name(e.ty)}){call}", 8
        return call, 9

    # ----------------------------------------------------------------- statements
    def block(self, b: N.Block) -> None:
        for s in b.stmts:
            self.stmt(s)

    def stmt(self, s: N.Stmt) -> None:
        at = self.at
        last = at.last_line
        if s.line and (s.line != last[1] or s.file != last[0]):
            name = self._file_comments.get(s.file)
            if name is None:
                name = self._file_comments[s.file] = comment(
                    os.path.basename(s.file) or self.source_name)
            at.lines.append(f"{'    ' * at.indent}// {name}:{s.line}")
            at.last_line = (s.file, s.line)  # (an atmosphere's lines are another file's)
        if self.plan is not None and id(s) in self.plan.statements:
            self.closure_statement(s)
            return
        fn = self._fns.get(type(s))
        if fn is None:
            fn = self._fns[type(s)] = method_of(self, "s_", s, _METHODS)
        fn(self, s)

    def closure_statement(self, s: N.Stmt) -> None:
        """Physical mode: capture the closure terms, keep the plain colour part."""
        assert self.plan is not None
        target, base, terms = self.plan.statements[id(s)]
        names: list[str] = []
        nested = self.at.indent != 1  # in a block: declared where the outputs see it
        for i, term in enumerate(terms):
            name = f"rsl_closure{len(self.closures)}"
            self.closures[f"{id(s)}:{i}"] = name
            if nested:
                self.at.lines.insert(self.closure_decls, f"    closure color {name} = 0;")
                self.closure_decls += 1
                self.line(f"{name} = {self.closure_text(term)};")
            else:
                self.line(f"closure color {name} = {self.closure_text(term)};")
            names.append(name)
        self.closure_of[id(target)] = names
        value = self.expr(base) if base is not None else "color(0)"
        if isinstance(s, N.Declare):
            self.line(f"{self.decl(target.ty, self.var_name(target))} = {value};")
        else:
            self.line(f"{self.var_name(target)} = {value};")

    def closure_text(self, t: physical.Term) -> str:
        if t.kind == "var":
            body = self.closures[t.name]
        else:
            from . import physical  # physical mode only

            body = physical.closure_call(t, [self.expr(a) for a in t.args], self.own_helper)
        return body if t.weight is None else f"{self.expr(t.weight, 6)} * {body}"

    def s_Block(self, s: N.Block) -> None:
        self.line("{")
        with self.indented():
            self.block(s)
        self.line("}")

    def s_Declare(self, s: N.Declare) -> None:
        var = s.var
        ty = var.ty
        if ty.array == 0:  # (array None: not an array)
            return arrays.declare(self, s)  # a resizable array: fixed bound + length
        name = self.var_name(var)
        if s.init is not None:
            self.line(f"{self.decl(ty, name)} = {self.expr(s.init)};")
        elif ty.array is not None:
            self.line(f"{self.decl(ty, name)};")
        else:
            self.line(f"{self.decl(ty, name)} = {zero(ty)};")

    def s_Assign(self, s: N.Assign) -> None:
        if s.target.ty.array == 0:  # arrays.is_resizable (array None: not an array)
            self.reject("assigning a whole resizable array", "copy it element by element")
        self.line(f"{self.expr(s.target)} = {self.expr(s.value)};")

    def s_Eval(self, s: N.Eval) -> None:
        e = s.expr
        if isinstance(e, N.Call):
            statement = OSL[e.name].statement
            if statement is not None and statement(self, e):
                return
        self.line(f"{self.expr(e)};")

    def s_If(self, s: N.If) -> None:
        self.line(f"if ({self.expr(s.cond)}) {{")
        with self.indented():
            self.block(s.then)
        if s.other is not None:
            self.line("} else {")
            with self.indented():
                self.block(s.other)
        self.line("}")

    def s_Loop(self, s: N.Loop) -> None:
        cond = self.expr(s.cond) if s.cond is not None else "1"
        step = ""
        if s.step_block is not None:
            parts = []
            for st in s.step_block.stmts:
                if isinstance(st, N.Assign):
                    parts.append(f"{self.expr(st.target)} = {self.expr(st.value)}")
                elif isinstance(st, N.Eval):
                    parts.append(self.expr(st.expr))
            step = ", ".join(parts)
        elif s.step is not None:
            step = self.expr(s.step)
        self.line(f"for (; {cond}; {step}) {{" if step else f"while ({cond}) {{")
        with self.indented():
            self.block(s.body)
        self.line("}")
        self.propagate_return(s)

    def s_Gather(self, s: N.Gather) -> None:
        tracecalls.gather_statement(self, s)
        self.propagate_return(s)

    def propagate_return(self, loop: N.Stmt) -> None:
        """After a loop in the shader body that holds a return: leave the enclosing ones."""
        if self.at.fn is not None or self.at.light is not None:
            return
        # (the shader body's loops: none holds a return where the body holds none; an
        # atmosphere's folded statements are not the body's)
        if (self.fold is not None or self.walked.has(N.Return, 0)) and has_return(loop.body):
            self.line("if (rsl_returned) break;")

    def s_Break(self, s: N.Break) -> None:
        if s.level != 1:
            self.reject("break " + str(s.level), "OSL breaks one loop only")
        self.line("break;")

    def s_Continue(self, s: N.Continue) -> None:
        if s.level != 1:
            self.reject("continue " + str(s.level), "OSL continues one loop")
        self.line("continue;")

    def s_Return(self, s: N.Return) -> None:
        if self.at.fn is None and not self.in_light:
            self.line("rsl_returned = 1;")
            self.line("break;  // RSL return from the shader body: leave every loop")
        elif self.at.fn is None:
            self.line("return rsl_lit;")
        else:
            self.line("return;" if s.value is None else f"return {self.expr(s.value)};")


# ------------------------------------------------------------------ helpers


def _unpromote(e: N.Expr) -> N.Expr:
    if isinstance(e, N.Convert) and e.value.ty.is_float and e.ty.is_triple:
        return e.value
    return e


_ESCAPE = {"\\": "\\\\", '"': '\\"', "\n": "\\n", "\t": "\\t", "\r": "\\r"}
_ESCAPES = str.maketrans(_ESCAPE)  # (str.translate: not a join over the characters)
_NUMBER = (float, int)
_INFINITE = (float("inf"), float("-inf"))


def const_text(value: object, ty: Type) -> str:
    if value.__class__ is float:  # the usual constant first
        return fmt_float(value)  # type: ignore[arg-type]
    if isinstance(value, str):
        return '"' + value.translate(_ESCAPES) + '"'
    if isinstance(value, _NUMBER):
        return fmt_float(float(value))
    if isinstance(value, tuple):
        inner = ", ".join([fmt_float(float(x)) for x in value])
        return f"{OSL_TYPE.get(ty.base, 'color')}({inner})"
    if isinstance(value, list):
        return "{" + ", ".join([const_text(v, ty.element) for v in value]) + "}"
    raise WriteError(f"cannot write constant {value!r}")


def fmt_float(x: float) -> str:
    if x != x or x in _INFINITE:
        return "0.0" if x != x else ("1e38" if x > 0 else "-1e38")
    text = repr(x)
    if "e" in text or "." in text:
        return text
    return text + ".0"


_ZEROS = {"string": '""', "matrix": "matrix(0)"}


def zero(t: Type) -> str:
    return _ZEROS.get(t.base, "0")


def shadowing_renames(sh: N.Shader, walked: Bodies | None = None) -> dict[int, str]:
    """OSL names for locals that hide a parameter of the same name (RSL allows it, W3012:
    ``float Kd = Kd * s;``; OSL would see one name declared twice): ``Kd_1``, ``Kd_2``...
    ``walked``: :func:`body_statements` of ``sh``, when the caller has it."""
    out: dict[int, str] = {}
    params = {p.var.name for p in sh.params}
    if walked is None:
        walked = body_statements(sh)
    # a method sees the class's parameters (passed in as captured variables): a local of
    # the same name in it hides one
    hides = [params, *({p.name for p in fn.params} | params for fn in sh.functions)]
    for i, (stmts, hidden) in enumerate(zip(walked.stmts, hides, strict=True)):
        if not hidden or not walked.has(N.Declare, i):
            continue
        for st in stmts:
            if isinstance(st, N.Declare) and st.var.name in hidden and id(st.var) not in out:
                out[id(st.var)] = f"{safe(st.var.name)}_{len(out) + 1}"
    return out


def needs_globals(fn: N.Function) -> bool:
    """Whether a function takes ``RslGlobals g``: it (or a callee) reads or writes an RSL
    global other than the light loop's, or calls a built-in that reads one (lowering
    counts those in ``globals_read``)."""
    return bool((fn.globals_read | fn.globals_written) - {"L", "Cl", "Ol"}) or (
        function_uses_named(fn))  # the named spaces' matrices are fields of g


def function_name(fn: N.Function) -> str:
    if fn.stdlib:
        return "rsl_std_" + fn.name
    return safe(fn.name)
