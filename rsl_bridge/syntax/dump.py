"""AST text forms: ``dump`` (an S-expression for snapshot tests) and ``to_rsl`` (RSL source).

Contract
- Input: any ``ast`` node (a Program, a definition, a statement, an expression, a TypeSpec
  or a Declarator).
- ``dump(node, with_spans=False)``: a stable, indented S-expression. Expressions,
  declarations and simple statements take one line each; programs, definitions, blocks
  and control flow put each child on its own line, two spaces deeper. A missing optional
  part is ``()``. Spans are left out unless ``with_spans``, which appends ``@start:end`` to
  the head of every node (``(+@4:9 a@4:5 b@8:9)``).
- ``to_rsl(node)``: RSL source that parses back to the same tree (the round-trip tests
  compare dumps). The printer mirrors the parser's precedence table (``parser.BINARY_LEVELS``
  with assignment and ``?:`` below it, prefix ``- ! +`` and casts, then postfix ``[]``
  ``->`` and calls above it; see ``parser``'s docstring, RISpec 3.2 chapter 11) and adds
  only the parentheses that table needs: ``a - (b - c)`` keeps its parentheses,
  ``(a * b) + c`` prints ``a * b + c``. It adds braces only where an ``else`` would
  otherwise bind to an inner ``if``/``gather``, and parentheses around an expression
  statement that would otherwise read as a declaration (``(color x + y);``).
- Numbers keep their spelling; comments and the original layout are not kept.

Non-goals: sema's annotations (types, symbols) are not shown; no line wrapping of
expressions.
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ..records import fields
from . import ast as A
from .parser import BINARY_LEVELS

# --------------------------------------------------------------------------- dump


@dataclass(slots=True)
class _List:
    """A parenthesised list. ``head`` None: one line; n: the first n items on the head
    line and every other item on a line of its own."""

    items: list[Any]
    head: int | None = None


def dump(node: A.Node | None, with_spans: bool = False) -> str:
    """The indented S-expression of ``node`` (see the module docstring)."""
    return _layout(_Dumper(with_spans).sexp(node), 0)


def _flat(x: str | _List) -> str:
    if isinstance(x, str):
        return x
    return "(" + " ".join(_flat(i) for i in x.items) + ")"


def _layout(x: str | _List, depth: int) -> str:
    if isinstance(x, str) or x.head is None or len(x.items) <= x.head:
        return _flat(x)
    pad = "  " * (depth + 1)
    first = " ".join(_flat(i) for i in x.items[: x.head])
    rest = "\n".join(pad + _layout(i, depth + 1) for i in x.items[x.head :])
    return f"({first}\n{rest})"


def _number(value: float) -> str:
    if value.is_integer() and abs(value) < 1e15:
        return str(int(value))
    return repr(value)


class _Dumper:
    """Node -> S-expression, one ``_d_<ClassName>`` method per node class."""

    def __init__(self, with_spans: bool) -> None:
        self.with_spans = with_spans

    def sexp(self, node: Any) -> str | _List:
        if node is None:
            return "()"
        method = getattr(self, "_d_" + type(node).__name__, None)
        if method is None:
            return self._generic(node)
        return method(node)

    def tag(self, head: str, node: A.Node) -> str:
        if not self.with_spans:
            return head
        return f"{head}@{node.span.start}:{node.span.end}"

    def all(self, nodes: list[Any]) -> list[str | _List]:
        return [self.sexp(n) for n in nodes]

    def _generic(self, node: Any) -> str | _List:
        """Fallback for node classes without a method: ``(Class field=value ...)``."""
        items: list[Any] = [self.tag(type(node).__name__, node)]
        for f in fields(node):
            if f.name == "span" or not f.init:
                continue
            value = getattr(node, f.name)
            if isinstance(value, A.Node):
                items.append(self.sexp(value))
            elif isinstance(value, list):
                items.append(_List([f.name, *self.all(value)]))
            else:
                items.append(f"{f.name}={value!r}")
        return _List(items)

    # ---------------------------------------------------------------- expressions
    def _d_FloatLit(self, e: A.FloatLit) -> str:
        return self.tag(_number(e.value), e)

    def _d_StringLit(self, e: A.StringLit) -> str:
        return self.tag(json.dumps(e.value), e)

    def _d_Name(self, e: A.Name) -> str:
        return self.tag(e.name, e)

    def _d_Unary(self, e: A.Unary) -> _List:
        return _List([self.tag(e.op, e), self.sexp(e.operand)])

    def _d_Binary(self, e: A.Binary) -> _List:
        return _List([self.tag(e.op, e), self.sexp(e.left), self.sexp(e.right)])

    def _d_Ternary(self, e: A.Ternary) -> _List:
        return _List([self.tag("?:", e), *self.all([e.cond, e.then, e.other])])

    def _d_Assign(self, e: A.Assign) -> _List:
        return _List([self.tag(e.op, e), self.sexp(e.target), self.sexp(e.value)])

    def _d_Tuple(self, e: A.Tuple) -> _List:
        return _List([self.tag("tuple", e), *self.all(e.items)])

    def _d_ArrayLit(self, e: A.ArrayLit) -> _List:
        return _List([self.tag("array", e), *self.all(e.items)])

    def _d_Cast(self, e: A.Cast) -> _List:
        space = [] if e.space is None else [self.sexp(e.space)]
        return _List([self.tag("cast", e), e.type_name, *space, self.sexp(e.operand)])

    def _d_Call(self, e: A.Call) -> _List:
        return _List([self.tag("call", e), e.name, *self.all(e.args)])

    def _d_Index(self, e: A.Index) -> _List:
        return _List([self.tag("index", e), self.sexp(e.base), self.sexp(e.index)])

    def _d_Arrow(self, e: A.Arrow) -> _List:
        if e.args is None:
            return _List([self.tag("->", e), self.sexp(e.obj), e.member])
        return _List([self.tag("->call", e), self.sexp(e.obj), e.member, *self.all(e.args)])

    # ---------------------------------------------------------------- declarations
    def _d_TypeSpec(self, t: A.TypeSpec) -> _List:
        words = ["extern"] * t.extern + ["output"] * t.output + [t.detail or ""] + [t.base]
        return _List([self.tag("type", t), *(w for w in words if w)])

    def _d_Declarator(self, d: A.Declarator) -> _List:
        items: list[Any] = [self.tag("var", d), d.name]
        if d.array is not None:
            items.append(f"[{d.array or ''}]")
        if d.init is not None:
            items.append(self.sexp(d.init))
        return _List(items)

    def _d_VarDecl(self, s: A.VarDecl) -> _List:
        return _List([self.tag("decl", s), self.sexp(s.type), *self.all(s.declarators)])

    # ---------------------------------------------------------------- statements
    def _d_Block(self, s: A.Block) -> _List:
        return _List([self.tag("block", s), *self.all(s.stmts)], 1)

    def _d_ExprStmt(self, s: A.ExprStmt) -> _List:
        return _List([self.tag("expr", s), self.sexp(s.expr)])

    def _d_Empty(self, s: A.Empty) -> _List:
        return _List([self.tag("empty", s)])

    def _d_If(self, s: A.If) -> _List:
        other = [] if s.other is None else [self.sexp(s.other)]
        return _List([self.tag("if", s), *self.all([s.cond, s.then]), *other], 2)

    def _d_While(self, s: A.While) -> _List:
        return _List([self.tag("while", s), *self.all([s.cond, s.body])], 2)

    def _d_For(self, s: A.For) -> _List:
        return _List([self.tag("for", s), *self.all([s.init, s.cond, s.step, s.body])], 4)

    def _d_Break(self, s: A.Break) -> _List:
        return _List([self.tag("break", s), str(s.level)])

    def _d_Continue(self, s: A.Continue) -> _List:
        return _List([self.tag("continue", s), str(s.level)])

    def _d_Return(self, s: A.Return) -> _List:
        value = [] if s.value is None else [self.sexp(s.value)]
        return _List([self.tag("return", s), *value])

    def _d_Illuminance(self, s: A.Illuminance) -> _List:
        parts = [s.category, s.position, s.axis, s.angle, s.body]
        return _List([self.tag("illuminance", s), *self.all(parts)], 5)

    def _d_Illuminate(self, s: A.Illuminate) -> _List:
        parts = [s.position, s.axis, s.angle, s.body]
        return _List([self.tag("illuminate", s), *self.all(parts)], 4)

    def _d_Solar(self, s: A.Solar) -> _List:
        return _List([self.tag("solar", s), *self.all([s.axis, s.angle, s.body])], 3)

    def _d_Gather(self, s: A.Gather) -> _List:
        args = self.all([s.category, s.position, s.direction, s.angle, s.samples])
        options = _List(["options", *self.all(s.options)])
        return _List([self.tag("gather", s), *args, options, *self.all([s.body, s.other])], 7)

    # ---------------------------------------------------------------- definitions
    def _d_FunctionDef(self, f: A.FunctionDef) -> _List:
        head: list[Any] = [self.tag("function", f)] + ["public"] * f.public
        head += [self.sexp(f.return_type), f.name]
        formals = _List(["formals", *self.all(f.formals)], 1)
        return _List([*head, formals, self.sexp(f.body)], len(head))

    def _d_ShaderDef(self, s: A.ShaderDef) -> _List:
        params = _List(["params", *self.all(s.params)], 1)
        return _List([self.tag("shader", s), s.kind, s.name, params, self.sexp(s.body)], 3)

    def _d_ClassDef(self, c: A.ClassDef) -> _List:
        params = _List(["params", *self.all(c.params)], 1)
        members = _List(["members", *self.all(c.members)], 1)
        methods = _List(["methods", *self.all(c.methods)], 1)
        return _List([self.tag("class", c), c.name, params, members, methods], 2)

    def _d_StructDef(self, s: A.StructDef) -> _List:
        return _List([self.tag("struct", s), s.name, *self.all(s.fields)], 2)

    def _d_Program(self, p: A.Program) -> _List:
        return _List([self.tag("program", p), *self.all(p.items)], 1)


# --------------------------------------------------------------------------- to_rsl

# Precedence levels, lowest first, mirroring parser.Parser.parse_assignment ... _primary.
_ASSIGN = 1
_TERNARY = 2
_BINARY: dict[str, int] = {op: 3 + i for i, ops in enumerate(BINARY_LEVELS) for op in ops}
_PREFIX = 3 + len(BINARY_LEVELS)  # unary - ! + and casts: `type ["space"] unary`
_POSTFIX = _PREFIX + 1  # x[i], x->m, x->m(...)
_ATOM = _POSTFIX + 1  # names, literals, calls, tuples, {arrays}

_INDENT = "    "
_MAX_INLINE_PARAMS = 88  # a parameter list longer than this goes one group per line
_CAST_WORDS = ("float", "point", "vector", "normal", "color", "matrix", "string")
# an expression statement starting like this would parse as a declaration
_READS_AS_DECL = re.compile("(?:" + "|".join(_CAST_WORDS) + r")\b(?!\s*[\"(])")
_STRING_ESCAPES = {
    "\\": "\\\\",
    '"': '\\"',
    "\n": "\\n",
    "\t": "\\t",
    "\r": "\\r",
    "\b": "\\b",
    "\f": "\\f",
}


def to_rsl(node: A.Node) -> str:
    """RSL source for ``node``; a Program or a definition ends with a newline."""
    return _Printer().node(node)


def _dangles(s: A.Stmt | None) -> bool:
    """Would an ``else`` written right after ``s`` bind to an ``if``/``gather`` inside it?"""
    if isinstance(s, A.If | A.Gather):
        return s.other is None or _dangles(s.other)
    if isinstance(s, A.While | A.For | A.Illuminance | A.Illuminate | A.Solar):
        return _dangles(s.body)
    return False


def _braced(s: A.Stmt) -> A.Stmt:
    return A.Block(s.span, [s])


def _string(value: str) -> str:
    return '"' + "".join(_STRING_ESCAPES.get(c, c) for c in value) + '"'


class _Printer:
    """Node -> RSL text. Expressions: ``_e_<Class>`` returns (text, precedence);
    statements: ``_s_<Class>`` returns lines indented ``depth`` levels."""

    _cache: dict[tuple[str, type], Callable[..., Any]] = {}

    def method(self, prefix: str, node: Any) -> Callable[..., Any]:
        key = (prefix, type(node))
        fn = self._cache.get(key)
        if fn is None:
            fn = getattr(type(self), prefix + type(node).__name__, None)
            if fn is None:
                raise TypeError(f"to_rsl cannot print {type(node).__name__}")
            self._cache[key] = fn
        return fn

    def node(self, node: A.Node) -> str:
        if isinstance(node, A.Expr):
            return self.expr(node)
        if isinstance(node, A.TypeSpec):
            return self.typespec(node)
        if isinstance(node, A.Declarator):
            return self.declarator(node)
        if isinstance(node, A.Program):
            return "\n\n".join("\n".join(self.stmt(i, 0)) for i in node.items) + "\n"
        text = "\n".join(self.stmt(node, 0))
        return text + "\n" if isinstance(node, A.ShaderDef | A.ClassDef | A.StructDef) else text

    # ---------------------------------------------------------------- expressions
    def expr(self, e: A.Expr | None, min_prec: int = _ASSIGN) -> str:
        if e is None:
            return ""
        text, prec = self.method("_e_", e)(self, e)
        return f"({text})" if prec < min_prec else text

    def args(self, items: list[A.Expr]) -> str:
        return ", ".join(self.expr(i) for i in items)

    def _e_FloatLit(self, e: A.FloatLit) -> tuple[str, int]:
        text = e.text or _number(e.value)
        return text, (_PREFIX if text.startswith("-") else _ATOM)

    def _e_StringLit(self, e: A.StringLit) -> tuple[str, int]:
        return _string(e.value), _ATOM

    def _e_Name(self, e: A.Name) -> tuple[str, int]:
        return e.name, _ATOM

    def _e_Unary(self, e: A.Unary) -> tuple[str, int]:
        inner = self.expr(e.operand, _PREFIX)
        sep = " " if inner.startswith(("-", "+")) else ""  # `- -x`, never `--x`
        return f"{e.op}{sep}{inner}", _PREFIX

    def _e_Binary(self, e: A.Binary) -> tuple[str, int]:
        prec = _BINARY[e.op]
        left = self.expr(e.left, prec)  # left associative: an equal left operand is bare
        right = self.expr(e.right, prec + 1)
        return f"{left} {e.op} {right}", prec

    def _e_Ternary(self, e: A.Ternary) -> tuple[str, int]:
        cond = self.expr(e.cond, _TERNARY + 1)
        then = self.expr(e.then, _ASSIGN)
        other = self.expr(e.other, _TERNARY)
        return f"{cond} ? {then} : {other}", _TERNARY

    def _e_Assign(self, e: A.Assign) -> tuple[str, int]:
        target = self.expr(e.target, _TERNARY)
        return f"{target} {e.op} {self.expr(e.value, _ASSIGN)}", _ASSIGN

    def _e_Tuple(self, e: A.Tuple) -> tuple[str, int]:
        return f"({self.args(e.items)})", _ATOM

    def _e_ArrayLit(self, e: A.ArrayLit) -> tuple[str, int]:
        return "{" + self.args(e.items) + "}", _ATOM

    def _e_Cast(self, e: A.Cast) -> tuple[str, int]:
        operand = self.expr(e.operand, _PREFIX)
        if e.space is None:
            if operand.startswith('"'):  # `float ("x")`: a bare string would read as a space
                operand = f"({operand})"
            return f"{e.type_name} {operand}", _PREFIX
        return f"{e.type_name} {self.expr(e.space, _ATOM)} {operand}", _PREFIX

    def _e_Call(self, e: A.Call) -> tuple[str, int]:
        return f"{e.name}({self.args(e.args)})", _ATOM

    def _e_Index(self, e: A.Index) -> tuple[str, int]:
        return f"{self.expr(e.base, _POSTFIX)}[{self.expr(e.index)}]", _POSTFIX

    def _e_Arrow(self, e: A.Arrow) -> tuple[str, int]:
        text = f"{self.expr(e.obj, _POSTFIX)}->{e.member}"
        if e.args is not None:
            text += f"({self.args(e.args)})"
        return text, _POSTFIX

    # ---------------------------------------------------------------- declarations
    def typespec(self, t: A.TypeSpec) -> str:
        words = ["extern"] * t.extern + ["output"] * t.output + [t.detail or "", t.base]
        return " ".join(w for w in words if w)

    def declarator(self, d: A.Declarator) -> str:
        text = d.name
        if d.array is not None:
            text += f"[{d.array or ''}]"
        if d.init is not None:
            text += f" = {self.expr(d.init)}"
        return text

    def group(self, s: A.VarDecl) -> str:
        """``type name [= init], ...`` without the ``;``."""
        names = ", ".join(self.declarator(d) for d in s.declarators)
        return f"{self.typespec(s.type)} {names}"

    def params(self, head: str, groups: list[A.VarDecl], depth: int) -> list[str]:
        """``head(group; group)``, or one group per line when that is too long."""
        pad = _INDENT * depth
        inline = f"{pad}{head}({'; '.join(self.group(g) for g in groups)})"
        if len(inline) <= _MAX_INLINE_PARAMS:
            return [inline]
        inner = pad + _INDENT
        return [f"{pad}{head}(", *(f"{inner}{self.group(g)};" for g in groups), f"{pad})"]

    # ---------------------------------------------------------------- statements
    def stmt(self, s: A.Node | None, depth: int) -> list[str]:
        if s is None:
            return [_INDENT * depth + ";"]
        return self.method("_s_", s)(self, s, depth)

    def stmts(self, items: list[A.Stmt], depth: int) -> list[str]:
        return [line for s in items for line in self.stmt(s, depth)]

    def body(self, header: str, body: A.Stmt | None, depth: int) -> list[str]:
        """``header {`` ... ``}`` for a block, else the header and the indented statement."""
        pad = _INDENT * depth
        if isinstance(body, A.Block):
            return [f"{pad}{header} {{", *self.stmts(body.stmts, depth + 1), f"{pad}}}"]
        return [pad + header, *self.stmt(body, depth + 1)]

    def with_else(self, lines: list[str], other: A.Stmt, depth: int) -> list[str]:
        pad = _INDENT * depth
        if isinstance(other, A.If):
            tail = self.stmt(other, depth)
            tail[0] = f"{pad}else {tail[0].lstrip()}"
        else:
            tail = self.body("else", other, depth)
        if lines[-1] == pad + "}":  # `} else {` / `} else if (...)`
            return [*lines[:-1], f"{pad}}} {tail[0].lstrip()}", *tail[1:]]
        return [*lines, *tail]

    def _s_Block(self, s: A.Block, depth: int) -> list[str]:
        pad = _INDENT * depth
        return [pad + "{", *self.stmts(s.stmts, depth + 1), pad + "}"]

    def _s_ExprStmt(self, s: A.ExprStmt, depth: int) -> list[str]:
        text = self.expr(s.expr)
        if text.startswith("{") or _READS_AS_DECL.match(text):
            text = f"({text})"
        return [f"{_INDENT * depth}{text};"]

    def _s_Empty(self, s: A.Empty, depth: int) -> list[str]:
        return [_INDENT * depth + ";"]

    def _s_VarDecl(self, s: A.VarDecl, depth: int) -> list[str]:
        return [f"{_INDENT * depth}{self.group(s)};"]

    def _s_If(self, s: A.If, depth: int) -> list[str]:
        then = _braced(s.then) if s.other is not None and _dangles(s.then) else s.then
        lines = self.body(f"if ({self.expr(s.cond)})", then, depth)
        return lines if s.other is None else self.with_else(lines, s.other, depth)

    def _s_While(self, s: A.While, depth: int) -> list[str]:
        return self.body(f"while ({self.expr(s.cond)})", s.body, depth)

    def _s_For(self, s: A.For, depth: int) -> list[str]:
        cond, step = self.expr(s.cond), self.expr(s.step)
        parts = ";".join(
            [self.expr(s.init), f" {cond}" if cond else "", f" {step}" if step else ""]
        )
        return self.body(f"for ({parts})", s.body, depth)

    def _s_Break(self, s: A.Break, depth: int) -> list[str]:
        return [_INDENT * depth + ("break;" if s.level == 1 else f"break {s.level};")]

    def _s_Continue(self, s: A.Continue, depth: int) -> list[str]:
        return [_INDENT * depth + ("continue;" if s.level == 1 else f"continue {s.level};")]

    def _s_Return(self, s: A.Return, depth: int) -> list[str]:
        value = "" if s.value is None else " " + self.expr(s.value)
        return [f"{_INDENT * depth}return{value};"]

    def _s_Illuminance(self, s: A.Illuminance, depth: int) -> list[str]:
        args = [a for a in (s.category, s.position, s.axis, s.angle) if a is not None]
        return self.body(f"illuminance ({self.args(args)})", s.body, depth)

    def _s_Illuminate(self, s: A.Illuminate, depth: int) -> list[str]:
        args = [a for a in (s.position, s.axis, s.angle) if a is not None]
        return self.body(f"illuminate ({self.args(args)})", s.body, depth)

    def _s_Solar(self, s: A.Solar, depth: int) -> list[str]:
        args = [a for a in (s.axis, s.angle) if a is not None]
        return self.body(f"solar ({self.args(args)})", s.body, depth)

    def _s_Gather(self, s: A.Gather, depth: int) -> list[str]:
        args = [s.category, s.position, s.direction, s.angle, s.samples, *s.options]
        body = _braced(s.body) if s.other is not None and _dangles(s.body) else s.body
        lines = self.body(f"gather ({self.args(args)})", body, depth)
        return lines if s.other is None else self.with_else(lines, s.other, depth)

    # ---------------------------------------------------------------- definitions
    def definition(
        self, head: str, groups: list[A.VarDecl], body: list[str], depth: int
    ) -> list[str]:
        """``head(params)`` then the body in braces on lines of their own."""
        pad = _INDENT * depth
        return [*self.params(head, groups, depth), pad + "{", *body, pad + "}"]

    def _s_FunctionDef(self, f: A.FunctionDef, depth: int) -> list[str]:
        head = ("public " if f.public else "") + f"{self.typespec(f.return_type)} {f.name}"
        body = [] if f.body is None else self.stmts(f.body.stmts, depth + 1)
        return self.definition(head, f.formals, body, depth)

    def _s_ShaderDef(self, s: A.ShaderDef, depth: int) -> list[str]:
        body = [] if s.body is None else self.stmts(s.body.stmts, depth + 1)
        return self.definition(f"{s.kind} {s.name}", s.params, body, depth)

    def _s_ClassDef(self, c: A.ClassDef, depth: int) -> list[str]:
        body = self.stmts(list(c.members), depth + 1)
        for method in c.methods:
            if body:
                body.append("")
            body += self.stmt(method, depth + 1)
        return self.definition(f"class {c.name}", c.params, body, depth)

    def _s_StructDef(self, s: A.StructDef, depth: int) -> list[str]:
        pad = _INDENT * depth
        return [
            f"{pad}struct {s.name}",
            pad + "{",
            *self.stmts(list(s.fields), depth + 1),
            pad + "}",
        ]
