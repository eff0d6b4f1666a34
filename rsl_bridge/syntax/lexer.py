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
    """One token (a slots dataclass: the parser reads its fields faster than a named
    tuple's)."""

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


#: the first characters after a number that make it malformed or suffixed (a slow path
#: checks them: ``_float_suffix``, ``_check_number_tail``); other letters are non-ASCII
_NUMBER_TAIL = frozenset("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ_")
#: an identifier's kind: keywords map to "keyword", anything else is "ident"
_WORD_KIND = dict.fromkeys(KEYWORDS, "keyword")


def tokenize(text: str, reporter: Reporter) -> list[Token]:
    """The tokens of ``text`` (see the module docstring), ending with one ``eof``.

    Well-formed text (the usual case) takes ``_tokenize_clean``: one ``findall`` over the
    whole text, no per-token match objects. From the first thing it would have to report
    (a stray character, an unterminated comment or string, an unknown escape, a number
    suffix or tail) ``_tokenize_checked`` goes on, which reports as it goes: it would
    have stood at that token's start too, having reported nothing before it."""
    tokens, stop = _tokenize_clean(text)
    if stop is not None:
        _tokenize_checked(text, reporter, tokens, stop)
    return tokens


# The fast path's pattern: per match the skipped white space and comments, then one token
# kind's group: names, operators (first the one-character ones that start no longer one:
# the same tokens as longest-first, in fewer steps), numbers, strings. ``bad`` takes what
# the clean path does not handle (an unterminated ``/*`` is not the operator ``/``, nor
# ``.`` that of ``.5f``: no token is made that the per-token lexer would not make); the
# number is atomic, so a letter after it fails the match instead of backtracking to a
# shorter number. The skipped part is written as white space, then comments each
# followed by white space (the same text as ``(?:white|comment)*``, matched in fewer
# steps: the usual skip is one space).
_CLEAN_RE = re.compile(
    r"""
    ([ \t\f\v\n]*(?:(?://[^\n]*|/\*[\s\S]*?\*/)[ \t\f\v\n]*)*)
    (?:
    ([A-Za-z_][A-Za-z_0-9]*)
  | ([(),;{}\[\]]|->|[-+*/=!<>]=|&&|\|\||/(?!\*)|\.(?!\d)|[-+*^=<>!?:])
  | ((?>(?:\d+\.\d*|\.\d+|\d+)(?:[eE][+-]?\d+)?)(?![A-Za-z_\x80-\U0010ffff]))
  | ("(?:[^"\\\n]|\\[nt\\"rbf'])*")
  | ([\s\S])
    )?
    """,
    re.VERBOSE,
)


def _tokenize_clean(text: str) -> tuple[list[Token], int | None]:
    """The tokens of ``text`` and None; for text that needs a diagnostic, the tokens
    before the first such place and the end of the last of them (no ``eof`` then).

    Each token and its span are made as ``object.__new__`` and field stores, not through
    ``Token(...)`` and ``Span(...)``: no Python-level call per token (a tenth of the
    lexer's time; all four fields of both are set)."""
    tokens: list[Token] = []
    append, word_kind = tokens.append, _WORD_KIND.get
    new, set_start, set_end = object.__new__, Span.start.__set__, Span.end.__set__
    pos = 0
    for skip, ident, punct, number, string, bad in _CLEAN_RE.findall(text):
        start = pos + len(skip)
        if ident:
            pos = start + len(ident)
            kind, word, value = word_kind(ident, "ident"), ident, None
        elif punct:
            pos = start + len(punct)
            kind, word, value = "punct", punct, None
        elif number:
            pos = start + len(number)
            kind, word, value = "number", number, float(number)
        elif string:
            pos = start + len(string)
            body = string[1:-1]
            kind, word = "string", string
            value = _ESCAPE_RE.sub(_unescape, body) if "\\" in body else body
        elif bad:
            return tokens, pos
        else:  # only white space and comments: the end of the text
            pos = start
            continue
        span = new(Span)  # Span(start, pos)
        set_start(span, start)
        set_end(span, pos)
        tok = new(Token)  # Token(kind, word, span, value)
        tok.kind, tok.text, tok.span, tok.value = kind, word, span, value
        append(tok)
    n = len(text)
    if pos != n:  # pragma: no cover - findall covers the text; a safety net
        return tokens[:0], 0
    tokens.append(Token("eof", "", Span(n, n)))
    return tokens, None


# a known escape in a string (the clean path's strings have no other)
_ESCAPE_RE = re.compile(r"\\(.)")


def _unescape(m: re.Match[str]) -> str:
    return _ESCAPES[m[1]]


def _tokenize_checked(text: str, reporter: Reporter, tokens: list[Token] | None = None,
                      pos: int = 0) -> list[Token]:
    """``tokenize`` with every diagnostic: one ``_TOKEN_RE`` match per token, from ``pos``
    on (the end of the last of ``tokens``, which it appends to)."""
    tokens = [] if tokens is None else tokens
    append, match, word_kind = tokens.append, _TOKEN_RE.match, _WORD_KIND.get
    span = span_maker()  # Span(start, end), faster: one per token
    n = len(text)
    while pos < n:
        m = match(text, pos)
        kind = m.lastgroup  # None: only white space and comments, then no token
        end = m.end()
        if kind == "ident":
            word = m[kind]
            append(Token(word_kind(word, "ident"), word, span(end - len(word), end)))
        elif kind == "punct":
            word = m[kind]
            append(Token("punct", word, span(end - len(word), end)))
        elif kind == "number":
            word = m[kind]
            start = end - len(word)
            if end < n and (text[end] in _NUMBER_TAIL or text[end] > "\x7f"):
                end = _float_suffix(text, end, word, reporter)
                sp = span(start, end)
                _check_number_tail(text, end, word, sp, reporter)
            else:
                sp = span(start, end)
            append(Token("number", word, sp, float(word)))
        elif kind is None:
            if end < n:  # a character no token starts with
                reporter.report("E2001", Span(end, end + 1), char=text[end])
                end += 1
        elif kind == "block_comment":
            start = m.start(kind)
            close = text.find("*/", end)
            if close < 0:
                reporter.report("E2003", Span(start, start + 2))
                end = n
            else:
                end = close + 2
        else:  # string
            end = _lex_string(text, m.start(kind), tokens, reporter)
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
