"""Lexer: the preprocessed buffer -> tokens with spans.

Input: the preprocessed text (``preprocess.PreprocessResult.text``) and a Reporter.
Output: a list of ``Token`` ending with one ``EOF``. Comments (``//``, ``/* */``) and
white space are skipped. Errors (stray characters, unterminated strings or comments) are
reported and lexing goes on, so the parser still sees the rest of the file.
Numbers are RSL floats (``1``, ``.5``, ``1e-3``); a C-style suffix (``0.5f``, ``1e3L``),
which real shaders carry and aqsl accepted, is dropped with warning W2001.
"""

from __future__ import annotations

import re

from ..diagnostics import Reporter
from ..records import record
from ..source import Span, span_maker

KEYWORDS = frozenset(
    """float point vector normal color matrix string void uniform varying output extern
    if else while for break continue return illuminance illuminate solar gather
    surface displacement light volume imager transformation class struct public private
    shader""".split()
)

# longest first
PUNCT = (
    "->", "+=", "-=", "*=", "/=", "==", "!=", "<=", ">=", "&&", "||",
    "+", "-", "*", "/", ".", "^", "=", "<", ">", "!", "?", ":", ";", ",",
    "(", ")", "{", "}", "[", "]",
)

# white space and line comments before a token are skipped by the same match (one match
# per token, not two: the lexer's loop is most of its time)
_TOKEN_RE = re.compile(
    r"""
    (?:[ \t\f\v\n]+|//[^\n]*)*
    (?:
    (?P<block_comment>/\*)
  | (?P<number>(?:\d+\.\d*|\.\d+|\d+)(?:[eE][+-]?\d+)?)
  | (?P<ident>[A-Za-z_][A-Za-z_0-9]*)
  | (?P<string>")
  | (?P<punct>->|\+=|-=|\*=|/=|==|!=|<=|>=|&&|\|\||[-+*/.^=<>!?:;,(){}\[\]])
    )?
    """,
    re.VERBOSE,
)

_ESCAPES = {"n": "\n", "t": "\t", "\\": "\\", '"': '"', "r": "\r", "b": "\b", "f": "\f", "'": "'"}


@record(slots=True)
class Token:
    kind: str  # "ident" | "keyword" | "number" | "string" | "punct" | "eof"
    text: str
    span: Span
    value: object = None

    def is_(self, kind: str, text: str | None = None) -> bool:
        return self.kind == kind and (text is None or self.text == text)

    def describe(self) -> str:
        if self.kind == "eof":
            return "end of file"
        if self.kind == "string":
            return f"string {self.text}"
        if self.kind == "number":
            return f"number '{self.text}'"
        return f"'{self.text}'"


def tokenize(text: str, reporter: Reporter) -> list[Token]:
    tokens: list[Token] = []
    append, match, keywords = tokens.append, _TOKEN_RE.match, KEYWORDS
    span = span_maker()  # Span(start, end), faster: one per token
    pos, n = 0, len(text)
    while pos < n:
        m = match(text, pos)
        kind = m.lastgroup  # None: only white space and comments, then no token
        end = m.end()
        if kind is None:
            if end < n:  # a character no token starts with
                reporter.report("E2001", Span(end, end + 1), char=text[end])
                end += 1
            pos = end
            continue
        pos = m.start(kind)
        if kind == "ident":
            word = m.group(kind)
            append(Token("keyword" if word in keywords else "ident", word, span(pos, end)))
        elif kind == "punct":
            append(Token("punct", m.group(kind), span(pos, end)))
        elif kind == "number":
            word = m.group(kind)
            end = _float_suffix(text, end, word, reporter)
            sp = span(pos, end)
            _check_number_tail(text, end, word, sp, reporter)
            append(Token("number", word, sp, float(word)))
        elif kind == "block_comment":
            close = text.find("*/", end)
            if close < 0:
                reporter.report("E2003", Span(pos, pos + 2))
                pos = n
            else:
                pos = close + 2
            continue
        else:  # string
            pos = _lex_string(text, pos, tokens, reporter)
            continue
        pos = end
    tokens.append(Token("eof", "", Span(n, n)))
    return tokens


def _float_suffix(text: str, end: int, word: str, reporter: Reporter) -> int:
    """``0.5f``: a C float suffix (``f``/``F``/``l``/``L``) after a number with a point or
    an exponent, as aqsl's scanner takes it (not ``1f``), is skipped with W2001; returns
    the number's end."""
    if end < len(text) and text[end] in "fFlL" and ("." in word or "e" in word.lower()):
        nxt = text[end + 1] if end + 1 < len(text) else ""
        if not (nxt.isalnum() or nxt in "_."):
            reporter.report("W2001", Span(end - len(word), end + 1), text=word + text[end],
                            value=word)
            return end + 1
    return end


def _check_number_tail(text: str, end: int, word: str, span: Span, reporter: Reporter) -> None:
    """``1.5abc`` or ``1e`` is one malformed number, not a number and a name."""
    if end < len(text) and (text[end].isalpha() or text[end] == "_"):
        j = end
        while j < len(text) and (text[j].isalnum() or text[j] in "_."):
            j += 1
        reporter.report("E2004", Span(span.start, j), text=text[span.start : j])


def _lex_string(text: str, start: int, tokens: list[Token], reporter: Reporter) -> int:
    """Lex a string starting at the opening quote; returns the position after it."""
    i, n = start + 1, len(text)
    out: list[str] = []
    while i < n:
        ch = text[i]
        if ch == '"':
            tokens.append(Token("string", text[start : i + 1], Span(start, i + 1), "".join(out)))
            return i + 1
        if ch == "\n":
            break
        if ch == "\\" and i + 1 < n:
            esc = text[i + 1]
            if esc == "\n":  # line continuation inside a string
                i += 2
                continue
            if esc not in _ESCAPES:
                reporter.report("E2013", Span(i, i + 2), char=esc)
                out.append(esc)
            else:
                out.append(_ESCAPES[esc])
            i += 2
            continue
        out.append(ch)
        i += 1
    reporter.report("E2002", Span(start, i))
    tokens.append(Token("string", text[start:i] + '"', Span(start, i), "".join(out)))
    return i
