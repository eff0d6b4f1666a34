"""The preprocessor's macro machinery: tokens, macro definitions and expansion (C's rules:
``#`` stringify, ``##`` paste, variadic ``__VA_ARGS__``, rescanning, no recursion into a
macro being expanded), and the ``#if`` expression evaluator (integers and floats,
``defined``). ``preprocess.py`` drives them over files and directives; this module knows
nothing of files, includes or the source map beyond the offsets it is given."""

from __future__ import annotations

import math
import operator
import re
from collections import deque
from collections.abc import Callable, Sequence
from typing import Any, NamedTuple

from .records import field, node

MAX_EXPANSION_TOKENS = 200_000


# --- tokens ------------------------------------------------------------------------------

_TOKEN = re.compile(
    r"""(?P<ws>[ \t\n\r\f\v]+)
    |(?P<com>/\*[\s\S]*?(?:\*/|\Z)|//[^\n]*)
    |(?P<str>"(?:\\.|[^"\\\n])*"?)
    |(?P<num>\.?[0-9](?:[eE][+-]|[0-9A-Za-z_.])*)
    |(?P<id>[A-Za-z_][A-Za-z0-9_]*)
    |(?P<op>\.\.\.|\#\#|->|<<|>>|<=|>=|==|!=|&&|\|\||\+\+|--|[-+*/%&|^]=|.)""",
    re.X,
)
_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_NL = re.compile(r"\n")
_DIRECTIVE_START = re.compile(r"^[ \t]*#", re.M)
_STRUCT = re.compile(
    r'/\*[\s\S]*?(?:\*/|\Z)|//[^\n]*|"(?:\\.|[^"\\\n])*"?|(?P<dir>^[ \t]*\#)', re.M
)
_DIR_END = re.compile(r'\\\n|/\*[\s\S]*?\*/|//[^\n]*|"(?:\\.|[^"\\\n])*"?|\n')
_DIR_PIECE = re.compile(
    r'\\\n|/\*[\s\S]*?\*/|//[^\n]*|"(?:\\.|[^"\\\n])*"?|[^\\/"]+|[\s\S]')
_DIR_NAME = re.compile(r"#[ \t]*([A-Za-z_][A-Za-z0-9_]*|[0-9]+|\S?)")
_PASTE_PAIRS = frozenset("## -> << >> <= >= == != && || ++ -- += -= *= /= %= &= |= ^= "
                         "// /* ..".split())
_WORD_CHARS = frozenset("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_")
_DYNAMIC = ("__FILE__", "__LINE__")


class _Tok(NamedTuple):
    kind: str  # ws, str, num, id, op, pm (placemarker)
    text: str
    hide: frozenset[str] = frozenset()


_PM = _Tok("pm", "")
_SPACE = _Tok("ws", " ")


def _tokens(text: str, pos: int = 0) -> list[tuple[_Tok, int, int]]:
    """Tokens of ``text`` from ``pos`` with their (start, end); comments become blanks."""
    out = []
    for m in _TOKEN.finditer(text, pos):
        kind = m.lastgroup or "op"
        tok = _SPACE if kind in ("ws", "com") else _Tok(kind, m.group())
        out.append((tok, m.start(), m.end()))
    return out


def _pastes(a: str, b: str) -> bool:
    """Would characters ``a`` and ``b`` lex as one token when written side by side?"""
    if a in _WORD_CHARS and b in _WORD_CHARS:
        return True
    return a + b in _PASTE_PAIRS or (a == "." and b.isdigit())


def _join(toks: Sequence[_Tok]) -> str:
    parts: list[str] = []
    last = ""
    for t in toks:
        if not t.text:
            continue
        if last and t.kind != "ws" and _pastes(last, t.text[0]):
            parts.append(" ")
        parts.append(t.text)
        last = t.text[-1]
    return "".join(parts)


def _strip(toks: list[_Tok]) -> list[_Tok]:
    i, j = 0, len(toks)
    while i < j and toks[i].kind == "ws":
        i += 1
    while j > i and toks[j - 1].kind == "ws":
        j -= 1
    return toks[i:j]


def _next_solid(toks: Sequence[_Tok], i: int) -> int | None:
    while i < len(toks):
        if toks[i].kind != "ws":
            return i
        i += 1
    return None


def _quote(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


# --- macros and their expansion ----------------------------------------------------------


@node
class _Macro:
    name: str
    body: list[_Tok] = field(default_factory=list)
    params: tuple[str, ...] | None = None  # None: object-like
    variadic: bool = False
    dynamic: bool = False  # __FILE__, __LINE__

    def same_as(self, other: _Macro) -> bool:
        return (self.params, self.variadic, [t.text for t in self.body]) == (
            other.params, other.variadic, [t.text for t in other.body])


class _ExpandError(Exception):
    def __init__(self, code: str, **args: object) -> None:
        super().__init__(code)
        self.code = code
        self.fmt = args


class _Reader:
    """Tokens read lazily from the original text, for arguments that follow a use."""

    def __init__(self, text: str, pos: int, end: int) -> None:
        self.text, self.pos, self.end = text, pos, end

    def next(self) -> _Tok | None:
        if self.pos >= self.end:
            return None
        m = _TOKEN.match(self.text, self.pos, self.end)
        assert m is not None  # every character matches some alternative
        self.pos = m.end()
        kind = m.lastgroup or "op"
        return _SPACE if kind in ("ws", "com") else _Tok(kind, m.group())


class _Stream:
    def __init__(self, toks: Sequence[_Tok], reader: _Reader | None = None) -> None:
        self.buf: deque[_Tok] = deque(toks)
        self.reader = reader
        self.peeked = False  # the source text after the use was looked at

    def pop(self) -> _Tok | None:
        if self.buf:
            return self.buf.popleft()
        return self.reader.next() if self.reader else None

    def peek_paren(self) -> bool:
        """True, with the blanks before it dropped, when the next token is '('."""
        for i, t in enumerate(self.buf):
            if t.kind != "ws":
                if t.kind == "op" and t.text == "(":
                    for _ in range(i):
                        self.buf.popleft()
                    return True
                return False
        if self.reader is None:
            return False
        self.peeked = True
        save = self.reader.pos
        t = self.reader.next()
        while t is not None and t.kind == "ws":
            t = self.reader.next()
        if t is not None and t.kind == "op" and t.text == "(":
            self.buf.clear()
            self.buf.append(t)
            return True
        self.reader.pos = save
        return False


class _Expander:
    """C macro expansion with hide sets (Prosser's algorithm)."""

    def __init__(self, macros: dict[str, _Macro], dynamic: Callable[[str], _Tok]) -> None:
        self.macros = macros
        self.dynamic = dynamic
        self.budget = MAX_EXPANSION_TOKENS
        self.last = ""  # the macro expanded last, for a report
        self.used_dynamic = False

    def run(self, stream: _Stream) -> list[_Tok]:
        out: list[_Tok] = []
        buf = stream.buf
        while buf:
            tok = buf.popleft()
            mac = self.macros.get(tok.text) if tok.kind == "id" else None
            if mac is None or tok.text in tok.hide:
                out.append(tok)
                continue
            self.last = mac.name
            if mac.dynamic:
                self.used_dynamic = True
                body = [self.dynamic(tok.text)._replace(hide=tok.hide | {tok.text})]
            elif mac.params is None:
                body = self._subst(mac, [], tok.hide | {tok.text})
            elif stream.peek_paren():
                args, close = self._collect(stream, mac.name)
                hide = (tok.hide & close.hide) | {tok.text}
                body = self._subst(mac, self._match(mac, args), hide)
            else:
                out.append(tok)
                continue
            self.budget -= len(body) + 1
            if self.budget < 0:
                raise _ExpandError("E1016", name=mac.name)
            buf.extendleft(reversed(body))
        return out

    @staticmethod
    def _collect(stream: _Stream, name: str) -> tuple[list[list[_Tok]], _Tok]:
        stream.pop()  # '('
        args: list[list[_Tok]] = [[]]
        depth = 0
        while True:
            t = stream.pop()
            if t is None:
                raise _ExpandError("E1010", name=name)
            if t.kind == "op":
                if t.text == "(":
                    depth += 1
                elif t.text == ")":
                    if depth == 0:
                        return args, t
                    depth -= 1
                elif t.text == "," and depth == 0:
                    args.append([])
                    continue
            args[-1].append(t)

    @staticmethod
    def _match(mac: _Macro, raw: list[list[_Tok]]) -> list[list[_Tok]]:
        args = [_strip(a) for a in raw]
        n = len(mac.params or ())
        if n == 0 and args == [[]]:
            return []
        if not mac.variadic:
            if len(args) != n:
                raise _ExpandError("E1009", name=mac.name, expected=n, got=len(args))
            return args
        fixed = n - 1
        if len(args) < fixed:
            raise _ExpandError("E1009", name=mac.name, expected=f"at least {fixed}",
                               got=len(args))
        rest: list[_Tok] = []
        for k, a in enumerate(raw[fixed:]):
            rest.extend(([_Tok("op", ",")] if k else []) + a)
        return args[:fixed] + [_strip(rest)]

    def _subst(self, mac: _Macro, args: list[list[_Tok]], hide: frozenset[str]
               ) -> list[_Tok]:
        body = mac.body
        index = {p: k for k, p in enumerate(mac.params or ())}
        expanded: dict[int, list[_Tok]] = {}
        out: list[_Tok] = []
        i = 0
        while i < len(body):
            t = body[i]
            j = _next_solid(body, i + 1)
            if j is not None and t.kind == "op" and t.text in ("#", "##") and (
                    t.text == "##" or mac.params is not None):
                nxt = body[j]
                arg = args[index[nxt.text]] if nxt.text in index else [nxt]
                if t.text == "#":
                    out.append(_stringify(arg))
                else:
                    _paste(out, arg)
                i = j + 1
            elif t.kind == "id" and t.text in index:
                k = index[t.text]
                if j is not None and body[j].kind == "op" and body[j].text == "##":
                    out.extend(args[k] or [_PM])
                else:
                    if k not in expanded:
                        expanded[k] = self.run(_Stream(args[k]))
                    out.extend(expanded[k])
                i += 1
            else:
                out.append(t)
                i += 1
        return [t._replace(hide=t.hide | hide) for t in out if t.kind != "pm"]


def _stringify(arg: list[_Tok]) -> _Tok:
    text = "".join(t.text.replace("\\", "\\\\").replace('"', '\\"') if t.kind == "str"
                   else t.text for t in arg)
    return _Tok("str", '"' + text + '"')


def _paste(out: list[_Tok], right: list[_Tok]) -> None:
    while out and out[-1].kind == "ws":
        out.pop()
    left = out.pop() if out else _PM
    right = _strip(right) or [_PM]
    first = right[0]
    if left.kind == "pm" or first.kind == "pm":
        out.append(first if left.kind == "pm" else left)
    else:
        out.extend(t for t, _, _ in _tokens(left.text + first.text))
    out.extend(right[1:])


# --- #if expressions ---------------------------------------------------------------------

_BINARY = {"||": 1, "&&": 2, "|": 3, "^": 4, "&": 5, "==": 6, "!=": 6, "<": 7, ">": 7,
           "<=": 7, ">=": 7, "<<": 8, ">>": 8, "+": 9, "-": 9, "*": 10, "/": 10, "%": 10}
_ARITH: dict[str, Callable[[Any, Any], Any]] = {
    "==": lambda a, b: int(a == b), "!=": lambda a, b: int(a != b),
    "<": lambda a, b: int(a < b), ">": lambda a, b: int(a > b),
    "<=": lambda a, b: int(a <= b), ">=": lambda a, b: int(a >= b),
    "+": operator.add, "-": operator.sub, "*": operator.mul}
_INT = re.compile(r"(0[xX][0-9A-Fa-f]+|0[0-7]*|[1-9][0-9]*)[uUlL]*")


class _EvalError(Exception):
    pass


def _number(text: str) -> int | float:
    m = _INT.fullmatch(text)
    if m:
        digits = m.group(1)
        if digits[:2] in ("0x", "0X"):
            return int(digits, 16)
        return int(digits, 8) if len(digits) > 1 and digits[0] == "0" else int(digits)
    try:
        return float(text.rstrip("fFlL"))
    except ValueError:
        raise _EvalError(f"malformed number '{text}'") from None


def _int_div(a: int, b: int) -> int:
    q = abs(a) // abs(b)
    return q if (a < 0) == (b < 0) else -q


def _apply(op: str, a: int | float, b: int | float, live: bool) -> int | float:
    if op in ("&&", "||"):
        return int(bool(a and b) if op == "&&" else bool(a or b))
    if op in _ARITH:
        return _ARITH[op](a, b)
    if op in ("/", "%"):
        if b == 0:
            if live:
                raise _EvalError("division by zero")
            return 0
        if isinstance(a, int) and isinstance(b, int):
            return _int_div(a, b) if op == "/" else a - b * _int_div(a, b)
        return a / b if op == "/" else math.fmod(a, b)
    if not (isinstance(a, int) and isinstance(b, int)):
        raise _EvalError(f"operator '{op}' needs integer operands")
    if op in ("<<", ">>"):
        if b < 0 or b > 64:
            raise _EvalError(f"shift count {b} out of range")
        return a << b if op == "<<" else a >> b
    return a & b if op == "&" else a | b if op == "|" else a ^ b


class _ExprParser:
    """Precedence climbing over the (macro-expanded) tokens of a #if line."""

    def __init__(self, toks: list[_Tok]) -> None:
        self.toks = [t for t in toks if t.kind != "ws"]
        self.i = 0

    def parse(self) -> int | float:
        if not self.toks:
            raise _EvalError("missing expression")
        value = self._ternary(True)
        if self.i < len(self.toks):
            raise _EvalError(f"unexpected '{self.toks[self.i].text}'")
        return value

    def _peek(self) -> str:
        if self.i < len(self.toks) and self.toks[self.i].kind == "op":
            return self.toks[self.i].text
        return ""

    def _expect(self, op: str) -> None:
        if self._peek() != op:
            found = self.toks[self.i].text if self.i < len(self.toks) else "end of line"
            raise _EvalError(f"expected '{op}', found '{found}'")
        self.i += 1

    def _ternary(self, live: bool) -> int | float:
        cond = self._binary(1, live)
        if self._peek() != "?":
            return cond
        self.i += 1
        a = self._ternary(live and cond != 0)
        self._expect(":")
        b = self._ternary(live and cond == 0)
        return a if cond != 0 else b

    def _binary(self, min_prec: int, live: bool) -> int | float:
        left = self._unary(live)
        while (prec := _BINARY.get(self._peek())) is not None and prec >= min_prec:
            op = self._peek()
            self.i += 1
            rlive = live and not (op == "&&" and not left) and not (op == "||" and left)
            right = self._binary(prec + 1, rlive)
            left = _apply(op, left, right, rlive)
        return left

    def _unary(self, live: bool) -> int | float:
        if self.i >= len(self.toks):
            raise _EvalError("unexpected end of expression")
        t = self.toks[self.i]
        self.i += 1
        if t.kind == "num":
            return _number(t.text)
        if t.kind == "id":
            return 0  # an identifier that is not a macro evaluates as 0, as in C
        if t.kind == "op" and t.text == "(":
            value = self._ternary(live)
            self._expect(")")
            return value
        if t.kind == "op" and t.text in ("+", "-", "!", "~"):
            v = self._unary(live)
            if t.text == "~":
                if not isinstance(v, int):
                    raise _EvalError("operator '~' needs an integer operand")
                return ~v
            return v if t.text == "+" else -v if t.text == "-" else int(not v)
        if t.kind == "str":
            raise _EvalError("strings cannot be compared in #if")
        raise _EvalError(f"unexpected '{t.text}'")
