"""The RSL preprocessor: ``#include``, ``#define``, ``#if``, ``#line``, ``#pragma``.

Contract
- Input: the main ``SourceFile``, a ``Reporter``, include folders, ``-D`` style defines.
  Output: a ``PreprocessResult``: ONE text buffer for the lexer, the ``SourceMap`` from
  that buffer back to the original files, every file read and every include resolved.
- It never raises on bad input: problems become diagnostics (E1001-E1017, W1001-W1003)
  reported with ``origin=(SourceFile, offset, width)``, and it goes on to find more.

Output form
- Text outside directives is copied verbatim, comments included (the lexer skips them);
  it maps linearly, so offsets of verbatim text map back exactly.
- Every directive line, and every line of a group skipped by ``#if``, becomes an empty
  line: its newline is kept (and maps to itself), so the line structure survives.
- A macro invocation is replaced by its expansion, which maps as one non-linear segment
  to the whole invocation (``macro=NAME``): a diagnostic inside it points at the use.
  The expansion is padded with a space where it would otherwise paste onto a
  neighbouring token, and gets the newlines of a multi-line invocation appended.
- ``#line N ["file"]``: later positions are reported through a renamed *view* of the
  file (a ``SourceFile`` with the same text and shifted line starts), so diagnostics
  show the new line number and file name; ``files`` lists only the real files.

Include search: ``#include "f"`` looks in the including file's folder first; both forms
then search ``include_dirs`` in order, then the folders of the environment variable
``RSL_INCLUDE_PATH`` (``os.pathsep`` separated). ``#pragma once`` is honoured silently;
every other ``#pragma`` is ignored with W1001. ``#warning`` (a GCC extension used by some
shader libraries) gives W1003.

Predefined macros (``PREDEFINED``): only ``RSL_BRIDGE`` (value 1), so a shader can tell
it is being translated. None of the renderer macros that shaders test (``BMRT``,
``PRMAN``, ``AQSIS``, ``PIXIE``, ``DELIGHT``, ...) is defined: shaders then take their
generic, RI-specification code path, which is the one this translator models. Pass
``defines`` (``rsl2osl -D``) to choose another path. ``__FILE__`` and ``__LINE__`` are
built in as in C.

Limits: ``#if`` arithmetic uses Python integers and floats (no 64-bit wrap-around); a
function-like macro's argument list must not contain a directive line; ``defined``
produced by a macro expansion is not recognised (it evaluates as 0).
"""

from __future__ import annotations

import bisect
import os
import re
from collections.abc import Callable, Mapping, Sequence
from functools import lru_cache
from pathlib import Path
from types import MappingProxyType

from .diagnostics import Reporter
from .macros import (
    _DIR_END,
    _DIR_NAME,
    _DIR_PIECE,
    _DIRECTIVE_START,
    _DYNAMIC,
    _IDENT,
    _NL,
    _STRUCT,
    MAX_EXPANSION_TOKENS,
    _EvalError,
    _Expander,
    _ExpandError,
    _ExprParser,
    _join,
    _Macro,
    _next_solid,
    _pastes,
    _quote,
    _Reader,
    _Stream,
    _strip,
    _Tok,
    _tokens,
)
from .records import field, node
from .source import Segment, SourceFile, SourceMap

PREDEFINED: dict[str, str] = {"RSL_BRIDGE": "1"}
MAX_INCLUDE_DEPTH = 64
MAX_LINE_NUMBER = 2147483647  # the largest #line number C allows (C11 6.10.4)

_NO_DEFINES: Mapping[str, str] = MappingProxyType({})
_Origin = tuple[SourceFile, int, int]


@node
class PreprocessResult:
    text: str  # the preprocessed buffer
    smap: SourceMap
    files: list[SourceFile]  # every file read (main first)
    includes: list[str]  # resolved include paths, for dependency tracking



# --- directives --------------------------------------------------------------------------


@node
class _Directive:
    """One directive line: continuations spliced, comments blanked, offsets kept."""

    view: SourceFile
    start: int  # offset of '#'
    end: int  # offset of the newline that ends it (or the file's length)
    clean: str  # the text from '#', as the directive parser sees it
    offs: list[int]  # source offset of each character of ``clean``
    name: str = ""
    name_at: int = 1
    rest_at: int = 1

    def origin(self, i: int, j: int) -> _Origin:
        """Origin of clean[i:j] (clamped)."""
        i = max(0, min(i, len(self.offs) - 1))
        j = max(i + 1, min(j, len(self.offs)))
        a, b = self.offs[i], self.offs[j - 1]
        return self.view, a, max(1, b - a + 1)

    def whole(self) -> _Origin:
        return self.origin(0, len(self.clean.rstrip()))

    def rest_origin(self) -> _Origin:
        rest = self.clean[self.rest_at:]
        lead = len(rest) - len(rest.lstrip())
        return self.origin(self.rest_at + lead, len(self.clean.rstrip()))

    def tokens(self) -> list[tuple[_Tok, int, int]]:
        return _tokens(self.clean, self.rest_at)


def _directive_end(text: str, pos: int) -> int:
    """Offset of the newline ending the directive that starts at ``pos`` (or len)."""
    while (m := _DIR_END.search(text, pos)) is not None:
        if m.group() == "\n":
            return m.start()
        pos = m.end()
    return len(text)


def _clean_directive(view: SourceFile, start: int, end: int) -> _Directive:
    chars: list[str] = []
    offs: list[int] = []
    for m in _DIR_PIECE.finditer(view.text, start, end):
        piece = m.group()
        if piece == "\\\n":
            continue
        if piece[:2] in ("/*", "//"):
            chars.append(" ")
            offs.append(m.start())
            continue
        chars.append(piece)
        offs.extend(range(m.start(), m.end()))
    d = _Directive(view, start, end, "".join(chars), offs)
    m = _DIR_NAME.match(d.clean)
    if m is not None:
        d.name, d.name_at = m.group(1), m.start(1)
        d.rest_at = m.start(1) if d.name.isdigit() else m.end(1)
    return d


def _next_directive(text: str, pos: int) -> tuple[int, int] | None:
    """(line start, offset of '#') of the next directive outside comments, or None."""
    if _DIRECTIVE_START.search(text, pos) is None:
        return None
    while (m := _STRUCT.search(text, pos)) is not None:
        pos = m.end()
        if m.lastgroup == "dir" and text[max(0, m.start() - 2):m.start()] != "\\\n":
            return m.start(), m.end() - 1
    return None


@lru_cache(maxsize=256)
def _scan_pattern(names: tuple[str, ...]) -> re.Pattern[str]:
    alts = "|".join(re.escape(n) for n in names)
    return re.compile(r'/\*[\s\S]*?(?:\*/|\Z)|//[^\n]*|"(?:\\.|[^"\\\n])*"?'
                      r"|(?<![A-Za-z0-9_])(?<![0-9]\.)(?P<mac>" + alts + r")(?![A-Za-z0-9_])")


# --- output ------------------------------------------------------------------------------


class _Output:
    def __init__(self) -> None:
        self.parts: list[str] = []
        self.segs: list[Segment] = []
        self.n = 0

    def last_char(self) -> str:
        return self.parts[-1][-1] if self.parts else ""

    def copy(self, file: SourceFile, start: int, end: int) -> None:
        if end <= start:
            return
        self.parts.append(file.text[start:end])
        last = self.segs[-1] if self.segs else None
        size = end - start
        if (last is not None and last.linear and last.file is file
                and last.out_end == self.n and last.src_end == start):
            self.segs[-1] = Segment(last.out_start, self.n + size, file, last.src_start, end)
        else:
            self.segs.append(Segment(self.n, self.n + size, file, start, end))
        self.n += size

    def expansion(self, text: str, file: SourceFile, start: int, end: int, name: str
                  ) -> None:
        if not text:
            return
        self.parts.append(text)
        self.segs.append(Segment(self.n, self.n + len(text), file, start, end, False, name))
        self.n += len(text)


@node
class _Cond:
    directive: str  # if, ifdef, ifndef (the opening directive)
    origin: _Origin
    active: bool  # this group's lines are kept
    taken: bool  # some group of this #if was (or cannot be) chosen
    parent_active: bool
    seen_else: bool = False


@node
class _FileState:
    file: SourceFile
    view: SourceFile
    conds: list[_Cond] = field(default_factory=list)

    @property
    def active(self) -> bool:
        return not self.conds or self.conds[-1].active


_BUILT_IN_HERE = (SourceFile("<built-in>", ""), 0)  # __FILE__/__LINE__ before any expansion
_DYNAMIC_MACROS = {n: _Macro(n, dynamic=True) for n in _DYNAMIC}  # __FILE__, __LINE__
_CONDITIONALS = ("if", "ifdef", "ifndef", "elif", "else", "endif")


class _Preprocessor:
    def __init__(self, reporter: Reporter, dirs: list[Path], env_dirs: list[Path]) -> None:
        self.reporter = reporter
        self.dirs = dirs
        self.env_dirs = env_dirs
        self.macros: dict[str, _Macro] = dict(_DYNAMIC_MACROS)  # (never changed: shared)
        self.expander = _Expander(self.macros, self._dynamic)
        self.cached: dict[str, str] = {}  # object-like expansions; cleared by #define
        self.out = _Output()
        self.files: list[SourceFile] = []
        self.includes: list[str] = []
        self.cache: dict[str, SourceFile] = {}
        self.stack: list[tuple[str | None, SourceFile]] = []  # (key, file)
        self.once: set[str] = set()
        self.here: tuple[SourceFile, int] = _BUILT_IN_HERE  # (read only: shared)

    # --- driving ------------------------------------------------------------------------
    def run(self, main: SourceFile) -> PreprocessResult:
        self.files.append(main)
        # the main file's key (its real path) is made when first needed (``_keys``): a
        # file without #include or #pragma once never needs it
        self.stack.append((None, main))
        view = self._run_file(main)
        n = len(main.text)  # the end of the buffer maps to the end of the main file
        self.out.segs.append(Segment(self.out.n, self.out.n + 1, view, n, n + 1))
        smap = SourceMap(self.out.segs)
        return PreprocessResult("".join(self.out.parts), smap, self.files, self.includes)

    def _run_file(self, file: SourceFile) -> SourceFile:
        """Preprocess one file into the output; returns its last view (after #line)."""
        st = _FileState(file, file)
        text = file.text
        pos = 0
        while (found := _next_directive(text, pos)) is not None:
            line_start, hash_pos = found
            self._region(st, pos, line_start)
            nl = _directive_end(text, hash_pos)
            self._directive(st, _clean_directive(st.view, hash_pos, nl))
            self._newlines(st, line_start, min(nl + 1, len(text)))
            pos = nl + 1
        self._region(st, pos, len(text))
        for cond in reversed(st.conds):
            self.reporter.report("E1006", origin=cond.origin, directive=cond.directive)
        return st.view

    def _region(self, st: _FileState, start: int, end: int) -> None:
        if start >= end:
            return
        if st.active:
            self._text_region(st, start, end)
        else:
            self._newlines(st, start, end)

    def _newlines(self, st: _FileState, start: int, end: int) -> None:
        for m in _NL.finditer(st.file.text, start, end):
            self.out.copy(st.view, m.start(), m.end())

    def _text_region(self, st: _FileState, start: int, end: int) -> None:
        text = st.file.text
        if not self._any_macro_text(text, start, end):  # the fastest path: no macro's
            self.out.copy(st.view, start, end)           # name occurs even as a substring
            return
        names = self.macros.keys() & set(_IDENT.findall(text, start, end))
        if not names:  # the fast path: no macro is used here
            self.out.copy(st.view, start, end)
            return
        pat = _scan_pattern(tuple(sorted(names, key=lambda s: (-len(s), s))))
        pos = copy_from = start
        while (m := pat.search(text, pos, end)) is not None:
            pos = m.end()
            name = m.group("mac")
            if name is None:
                continue
            res = self._expand_at(st, m.start(), m.end(), end, name)
            if res is None:
                continue
            expansion, src_end = res
            self.out.copy(st.view, copy_from, m.start())
            expansion = self._pad(expansion, text, src_end)
            nl = text.count("\n", m.start(), src_end) - expansion.count("\n")
            expansion += "\n" * max(0, nl)
            self.out.expansion(expansion, st.view, m.start(), src_end, name)
            pos = copy_from = src_end
        self.out.copy(st.view, copy_from, end)

    def _any_macro_text(self, text: str, start: int, end: int) -> bool:
        """Whether some macro's name occurs in ``text[start:end]`` (as any substring; True
        for more than a few macros, where the names are not searched one by one)."""
        if len(self.macros) > 8:
            return True
        find = text.find
        for name in self.macros:
            if find(name, start, end) >= 0:
                return True
        return False

    def _pad(self, s: str, text: str, src_end: int) -> str:
        left = self.out.last_char()
        right = text[src_end] if src_end < len(text) else ""
        if not s:
            return " " if left and right and _pastes(left, right) else ""
        if left and _pastes(left, s[0]):
            s = " " + s
        if right and _pastes(s[-1], right):
            s += " "
        return s

    # --- expansion ----------------------------------------------------------------------
    def _dynamic(self, name: str) -> _Tok:
        view, offset = self.here
        if name == "__LINE__":
            return _Tok("num", str(view.line_col(offset)[0]))
        return _Tok("str", _quote(view.name))

    def _expand(self, stream: _Stream, origin: _Origin) -> list[_Tok] | None:
        self.expander.budget = MAX_EXPANSION_TOKENS
        self.expander.used_dynamic = False
        self.here = (origin[0], origin[1])
        try:
            return self.expander.run(stream)
        except _ExpandError as e:
            self.reporter.report(e.code, origin=origin, **e.fmt)
        except RecursionError:
            self.reporter.report("E1016", origin=origin, name=self.expander.last)
        return None

    def _expand_at(self, st: _FileState, p: int, name_end: int, end: int, name: str
                   ) -> tuple[str, int] | None:
        if name in self.cached:
            return self.cached[name], name_end
        reader = _Reader(st.file.text, name_end, end)
        stream = _Stream([], reader)
        if self.macros[name].params is not None and not stream.peek_paren():
            return None  # a function-like macro's name without arguments
        stream.buf.appendleft(_Tok("id", name))
        toks = self._expand(stream, (st.view, p, name_end - p))
        if toks is None:
            return None
        text = _join(toks)
        if not (stream.peeked or self.expander.used_dynamic):
            self.cached[name] = text  # the expansion does not depend on its context
        return text, reader.pos

    # --- directives ---------------------------------------------------------------------
    def _directive(self, st: _FileState, d: _Directive) -> None:
        name = d.name
        if not st.active and name not in _CONDITIONALS:
            return
        if name == "":
            return  # the null directive
        handler = self._handlers.get("line" if name.isdigit() else name)
        if handler is None:
            self.reporter.report("E1004", origin=d.origin(d.name_at, d.name_at + len(name)),
                                 name=name)
            return
        handler(self, st, d)

    def _macro_name(self, st: _FileState, d: _Directive) -> str | None:
        toks = [(t, a, b) for t, a, b in d.tokens() if t.kind != "ws"]
        if not toks or toks[0][0].kind != "id":
            origin = d.origin(toks[0][1], toks[0][2]) if toks else d.whole()
            self.reporter.report("E1017", origin=origin, directive=d.name)
            return None
        return toks[0][0].text

    def _d_define(self, st: _FileState, d: _Directive) -> None:
        self.define(d.tokens(), d)

    def define(self, toks: list[tuple[_Tok, int, int]], d: _Directive) -> None:
        """Parse a #define from its tokens (after the directive name) and record it."""
        i = _next_solid([t for t, _, _ in toks], 0)
        if i is None:
            self.reporter.report("E1008", origin=d.whole(), reason="missing macro name")
            return
        name_tok, a, b = toks[i]
        if name_tok.kind != "id" or name_tok.text == "defined":
            reason = ("'defined' cannot be a macro name" if name_tok.text == "defined"
                      else "the macro name must be an identifier")
            self.reporter.report("E1008", origin=d.origin(a, b), reason=reason)
            return
        mac = _Macro(name_tok.text)
        i += 1
        if i < len(toks) and toks[i][0].text == "(" and toks[i][1] == b:
            i = self._params(toks, i + 1, mac, d)
            if i < 0:
                return
        body = _strip([t for t, _, _ in toks[i:]])
        mac.body = [t for k, t in enumerate(body)
                    if t.kind != "ws" or body[k - 1].kind != "ws"]
        reason = _check_body(mac)
        if reason:
            self.reporter.report("E1008", origin=d.origin(a, b), reason=reason)
            return
        old = self.macros.get(mac.name)
        if old is not None and not old.same_as(mac):
            self.reporter.report("W1002", origin=d.origin(a, b), name=mac.name)
        self.macros[mac.name] = mac
        self.cached.clear()

    def _params(self, toks: list[tuple[_Tok, int, int]], i: int, mac: _Macro,
                d: _Directive) -> int:
        """Parse a parameter list from toks[i] (after '('); index after ')' or -1."""
        params: list[str] = []
        need_name = False  # after a comma
        while i < len(toks):
            t, a, b = toks[i]
            i += 1
            if t.kind == "ws":
                continue
            if t.text == ")" and not need_name:
                mac.params = tuple(params)
                return i
            if (need_name or not params) and (t.kind == "id" or t.text == "..."):
                if t.text in params:
                    return self._bad(d, a, b, f"duplicate parameter '{t.text}'")
                mac.variadic = t.text == "..."
                params.append("__VA_ARGS__" if mac.variadic else t.text)
                need_name = False
            elif t.text == "," and params and not need_name and not mac.variadic:
                need_name = True
            else:
                return self._bad(d, a, b, f"unexpected '{t.text}' in the parameter list")
        end = len(d.clean.rstrip())
        return self._bad(d, end - 1, end, "missing ')' after the parameter list")

    def _bad(self, d: _Directive, a: int, b: int, reason: str) -> int:
        self.reporter.report("E1008", origin=d.origin(a, b), reason=reason)
        return -1

    def _d_undef(self, st: _FileState, d: _Directive) -> None:
        name = self._macro_name(st, d)
        if name is not None:
            self.macros.pop(name, None)
            self.cached.clear()

    def _d_include(self, st: _FileState, d: _Directive) -> None:
        parsed = self._include_name(d)
        if parsed is None:
            self.reporter.report("E1003", origin=d.rest_origin())
            return
        name, angled, where = parsed
        if len(self.stack) > MAX_INCLUDE_DEPTH:
            self.reporter.report("E1013", origin=where, depth=MAX_INCLUDE_DEPTH)
            return
        path, searched = self._resolve(name, angled, st.file)
        if path is None:
            listed = ", ".join(searched) if searched else "(no include folders)"
            self.reporter.report("E1001", origin=where, name=name, searched=listed,
                                 help=vendor_header_help(name, listed, st.file.text))
            return
        key = os.path.realpath(path)
        if key in self.once:
            return
        keys = self._keys()
        if key in keys:
            first = keys.index(key)
            chain = [f.name for _, f in self.stack[first:]] + [self.stack[first][1].name]
            self.reporter.report("E1002", origin=where, name=name, chain=" -> ".join(chain))
            return
        inc = self._read(key, path, name, where)
        if inc is not None:
            self.stack.append((key, inc))
            self._run_file(inc)
            self.stack.pop()

    def _keys(self) -> list[str]:
        """The keys of the files being read (their real paths, else ``<id>``), the main
        file's made now if not yet."""
        key, main = self.stack[0]
        if key is None:
            key = os.path.realpath(main.path) if main.path else f"<{id(main)}>"
            self.stack[0] = (key, main)
        return [k for k, _ in self.stack]

    def _include_name(self, d: _Directive) -> tuple[str, bool, _Origin] | None:
        rest, at = d.clean[d.rest_at:], d.rest_at
        m = re.match(r'[ \t]*(?:"([^"]*)"|<([^>]*)>)[ \t]*$', rest)
        if m is None:  # a computed include: #include MACRO
            toks = self._expand(_Stream([t for t, _, _ in d.tokens()]), d.rest_origin())
            text = _join(_strip(toks or []))
            m2 = re.fullmatch(r'"([^"]*)"|<([^>]*)>', text)
            if m2 is None or not (m2.group(1) or m2.group(2)):
                return None
            return m2.group(1) or m2.group(2), m2.group(2) is not None, d.rest_origin()
        name = m.group(1) if m.group(1) is not None else m.group(2)
        if not name:
            return None
        g = 1 if m.group(1) is not None else 2
        return name, g == 2, d.origin(at + m.start(g) - 1, at + m.end(g) + 1)

    def _resolve(self, name: str, angled: bool, current: SourceFile
                 ) -> tuple[Path | None, list[str]]:
        if Path(name).is_absolute():
            return (Path(name) if _is_file(Path(name)) else None), []
        folders: list[Path] = []
        if not angled and current.path is not None:
            folders.append(current.path.parent)
        folders += self.dirs + self.env_dirs
        searched: list[str] = []
        for folder in folders:
            cand = folder / name
            if _is_file(cand):
                return cand, searched
            if str(folder) not in searched:
                searched.append(str(folder))
        return None, searched

    def _read(self, key: str, path: Path, name: str, where: _Origin) -> SourceFile | None:
        if key in self.cache:
            return self.cache[key]
        try:
            inc = SourceFile.read(path, name=str(path))
        except OSError as e:
            self.reporter.report("E1014", origin=where, name=name,
                                 reason=e.strerror or str(e))
            return None
        self.cache[key] = inc
        self.files.append(inc)
        self.includes.append(str(path))
        return inc

    # --- conditionals -------------------------------------------------------------------
    def _push(self, st: _FileState, d: _Directive, value: bool | None) -> None:
        parent = st.active
        ok = bool(value) and parent
        st.conds.append(_Cond(d.name, d.whole(), ok, ok or not parent, parent))

    def _d_ifdef(self, st: _FileState, d: _Directive) -> None:
        name = self._macro_name(st, d) if st.active else None
        self._push(st, d, name is not None and (name in self.macros) == (d.name == "ifdef"))

    _d_ifndef = _d_ifdef

    def _d_if(self, st: _FileState, d: _Directive) -> None:
        self._push(st, d, self._condition(d) if st.active else None)

    def _open(self, st: _FileState, d: _Directive) -> _Cond | None:
        if not st.conds:
            self.reporter.report("E1005", origin=d.whole(), directive=d.name)
            return None
        cond = st.conds[-1]
        if cond.seen_else and d.name != "endif":
            self.reporter.report("E1015", origin=d.whole(), directive=d.name)
            return None
        return cond

    def _d_elif(self, st: _FileState, d: _Directive) -> None:
        cond = self._open(st, d)
        if cond is None:
            return
        value = cond.parent_active and not cond.taken and self._condition(d)
        cond.active = value
        cond.taken = cond.taken or value

    def _d_else(self, st: _FileState, d: _Directive) -> None:
        cond = self._open(st, d)
        if cond is None:
            return
        cond.active = cond.parent_active and not cond.taken
        cond.taken = cond.seen_else = True

    def _d_endif(self, st: _FileState, d: _Directive) -> None:
        if self._open(st, d) is not None:
            st.conds.pop()

    def _condition(self, d: _Directive) -> bool:
        toks = [t for t, _, _ in d.tokens()]
        where = d.rest_origin()
        replaced: list[_Tok] = []
        i = 0
        while i < len(toks):
            t = toks[i]
            i += 1
            if t.kind != "id" or t.text != "defined":
                replaced.append(t)
                continue
            j = _next_solid(toks, i)
            paren = j is not None and toks[j].text == "("
            k = _next_solid(toks, j + 1) if paren and j is not None else j
            close = _next_solid(toks, k + 1) if paren and k is not None else None
            if k is None or toks[k].kind != "id" or (
                    paren and (close is None or toks[close].text != ")")):
                return self._eval_error(d, "'defined' needs a macro name")
            replaced.append(_Tok("num", "1" if toks[k].text in self.macros else "0"))
            i = (close if paren and close is not None else k) + 1
        expanded = self._expand(_Stream(replaced), where)
        if expanded is None:
            return False
        try:
            return _ExprParser(expanded).parse() != 0
        except _EvalError as e:
            return self._eval_error(d, str(e))
        except RecursionError:
            return self._eval_error(d, "expression nested too deeply")

    def _eval_error(self, d: _Directive, reason: str) -> bool:
        self.reporter.report("E1011", origin=d.rest_origin(), directive=d.name,
                             reason=reason)
        return False

    # --- the rest -----------------------------------------------------------------------
    def _d_line(self, st: _FileState, d: _Directive) -> None:
        toks = _strip([t for t, _, _ in d.tokens()])
        if toks and toks[0].kind != "num":
            toks = _strip(self._expand(_Stream(toks), d.rest_origin()) or [])
        solid = [t for t in toks if t.kind != "ws"]
        reason = None
        if not solid or not solid[0].text.isdigit() or int(solid[0].text) < 1:
            reason = "expected a positive line number"
        elif int(solid[0].text) > MAX_LINE_NUMBER:
            reason = f"line number {solid[0].text} is over {MAX_LINE_NUMBER} (the C limit)"
        elif len(solid) > 1 and (solid[1].kind != "str" or len(solid[1].text) < 2
                                 or not solid[1].text.endswith('"')):
            reason = "expected a file name in double quotes after the line number"
        elif len(solid) > 2 and not d.name.isdigit():
            reason = f"unexpected '{solid[2].text}' after the file name"
        if reason is not None:
            self.reporter.report("E1012", origin=d.rest_origin(), reason=reason)
            return
        nl = d.end
        if nl >= len(st.file.text):
            return
        number = int(solid[0].text)
        name = st.view.name
        if len(solid) > 1:
            name = re.sub(r"\\(.)", r"\1", solid[1].text[1:-1])
        next_line = bisect.bisect_right(st.file.line_starts, nl + 1)
        st.view = SourceFile(name, st.file.text, st.file.path, st.file.line_starts,
                             number - next_line)

    def _d_pragma(self, st: _FileState, d: _Directive) -> None:
        text = d.clean[d.rest_at:].strip()
        if text == "once":
            self.once.add(self._keys()[-1])
            return
        self.reporter.report("W1001", origin=d.whole(), text=text)

    def _d_error(self, st: _FileState, d: _Directive) -> None:  # and #warning
        code = "E1007" if d.name == "error" else "W1003"
        self.reporter.report(code, origin=d.whole(), message=d.clean[d.rest_at:].strip())

    _handlers: dict[str, Callable[[_Preprocessor, _FileState, _Directive], None]] = {
        "define": _d_define, "undef": _d_undef, "include": _d_include, "if": _d_if,
        "ifdef": _d_ifdef, "ifndef": _d_ifndef, "elif": _d_elif, "else": _d_else,
        "endif": _d_endif, "line": _d_line, "pragma": _d_pragma, "error": _d_error,
        "warning": _d_error}


def _is_file(path: Path) -> bool:
    try:
        return path.is_file()
    except (OSError, ValueError):  # a name too long, or one the OS cannot represent
        return False


def _check_body(mac: _Macro) -> str | None:
    body = mac.body
    if body and (body[0].text == "##" or body[-1].text == "##"):
        return "'##' cannot appear at either end of a macro body"
    if mac.params is None:
        return None
    for i, t in enumerate(body):
        if t.kind == "op" and t.text == "#":
            j = _next_solid(body, i + 1)
            if j is None or body[j].text not in mac.params:
                return "'#' is not followed by a macro parameter"
    return None


def _define_text(pp: _Preprocessor, origin_name: str, name: str, value: str) -> None:
    text = f"#define {name} {value}"
    view = SourceFile(origin_name, text)
    d = _clean_directive(view, 0, len(text))
    pp.define(d.tokens(), d)


def preprocess(
    main: SourceFile,
    reporter: Reporter,
    include_dirs: Sequence[Path] = (),
    defines: Mapping[str, str] = _NO_DEFINES,
    env_var: str = "RSL_INCLUDE_PATH",
) -> PreprocessResult:
    """Preprocess ``main``; diagnostics go to ``reporter``. Never raises on bad input."""
    env = os.environ.get(env_var, "")
    env_dirs = [Path(p) for p in env.split(os.pathsep) if p]
    pp = _Preprocessor(reporter, [Path(p) for p in include_dirs], env_dirs)
    if defines:
        for name, value in {**PREDEFINED, **defines}.items():  # -D silently overrides
            _define_text(pp, "<command line>" if name in defines else "<built-in>", name,
                         value)
    else:  # the usual case: the predefined macros, parsed once (macros are not changed)
        pp.macros.update(_predefined_macros())
    return pp.run(main)


_PREDEFINED_MACROS: dict[tuple[tuple[str, str], ...], dict[str, _Macro]] = {}


def _predefined_macros() -> dict[str, _Macro]:
    """The macros of ``PREDEFINED`` as ``_define_text`` makes them (valid: no diagnostic),
    made once for its current contents."""
    key = tuple(PREDEFINED.items())
    got = _PREDEFINED_MACROS.get(key)
    if got is None:
        pp = _Preprocessor(Reporter(), [], [])
        for name, value in PREDEFINED.items():
            _define_text(pp, "<built-in>", name, value)
        got = _PREDEFINED_MACROS[key] = {name: pp.macros[name] for name in PREDEFINED}
    return got


#: include-path prefixes of headers that a renderer shipped with its RSL compiler, which
#: rsl_bridge does not copy: what they are and the prefix of the names they define
VENDOR_HEADERS = {
    "stdrsl/": ("one of PRMan's standard RSL headers (its stdrsl library of structs and "
                "classes)", "stdrsl_"),
}


def vendor_header_help(name: str, searched: str, text: str) -> str | None:
    """E1001's help for a missing header a renderer shipped (``stdrsl/...``): what it is,
    that rsl_bridge does not ship it, and which of its names the including file uses;
    None for any other header (the code's own help)."""
    for prefix, (what, names) in VENDOR_HEADERS.items():
        if name.replace("\\", "/").startswith(prefix):
            used = sorted(set(re.findall(rf"\b{names}\w+", text)))
            uses = (f"this file uses its names {', '.join(used)}" if used
                    else f"this file uses none of its {names}* names")
            return (f"'{name}' is {what}, which rsl_bridge does not ship: give the folder "
                    f"holding it with -I; {uses}; searched: {searched}")
    return None
