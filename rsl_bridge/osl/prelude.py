"""The OSL prelude: OSL implementations of RSL built-ins, emitted on demand.

The helpers live in ``osl_templates/rsl_prelude*.osl.h`` at the repository root
(installed as ``rsl_bridge/osl_templates``: :data:`PRELUDE_DIR` finds either).
Each helper is a block that starts with a marker line::

    // @helper rsl_NAME requires: rsl_OTHER1 rsl_OTHER2

(the ``requires:`` part is optional and may be wrapped in square brackets) and
ends just before the next marker or at the end of its file. Text before a file's
first marker is documentation and is never emitted.

Contracts:

- :func:`emit` returns the requested helpers plus everything they transitively
  require, each exactly once, dependencies before dependents, ties broken by the
  order in the files. The result depends only on the *set* of names asked for,
  never on their order or repetition, so generated OSL is reproducible.
- :func:`available` is the set of helper names.
- The files are parsed and checked once (names unique and ``rsl_``-prefixed,
  every block defines its name, every requirement exists, no cycles); a broken
  file raises :class:`PreludeError` on first use.

This module imports neither ``bpy`` nor OpenImageIO.
"""

from __future__ import annotations

import functools
import heapq
import re
from collections.abc import Iterable, Mapping
from pathlib import Path

from ..records import record

__all__ = [
    "PRELUDE_DIR",
    "PRELUDE_GLOB",
    "Helper",
    "Prelude",
    "PreludeError",
    "UnknownHelperError",
    "available",
    "default_prelude",
    "emit",
]

#: Which files of the prelude folder are prelude files (read in sorted order).
PRELUDE_GLOB = "rsl_prelude*.osl.h"


def _prelude_dir() -> Path:
    """``osl_templates/``: inside the installed package (a wheel installs it as
    ``rsl_bridge/osl_templates``), else beside the package (a checkout, an editable
    install, the Blender extension zip)."""
    package = Path(__file__).resolve().parents[1]
    for folder in (package / "osl_templates", package.parent / "osl_templates"):
        if any(folder.glob(PRELUDE_GLOB)):
            return folder
    return package.parent / "osl_templates"


#: Folder that holds the prelude files.
PRELUDE_DIR: Path = _prelude_dir()

_MARKER_START = re.compile(r"^\s*//\s*@helper\b")
_MARKER = re.compile(
    r"""^\s*//\s*@helper\s+(?P<name>[A-Za-z_][A-Za-z0-9_]*)
        (?:\s+\[?\s*requires:(?P<requires>[\sA-Za-z0-9_,]*?)\s*\]?)?
        \s*$""",
    re.VERBOSE,
)
_OPEN_PAREN = re.compile(r"\s*\(")
_IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


class PreludeError(Exception):
    """A prelude file is malformed (bad marker, duplicate, missing or cyclic requirement)."""


class UnknownHelperError(PreludeError, KeyError):
    """A requested helper name is not in the prelude."""

    def __str__(self) -> str:  # KeyError would repr() the message
        return str(self.args[0]) if self.args else ""


@record(frozen=True)
class Helper:
    """One helper block.

    Attributes:
        name: the OSL function name the block defines (``rsl_`` prefix).
        requires: names of helpers this block calls, as written in the marker.
        text: the block's text, marker line included, trailing blank lines removed,
            ending in one newline.
        source: the file it came from (or a label for text parsed directly).
        line: 1-based line of the marker in ``source``.
        order: position among all helpers of the prelude (file order).
    """

    name: str
    requires: tuple[str, ...]
    text: str
    source: str
    line: int
    order: int


def _parse_requires(raw: str | None) -> tuple[str, ...]:
    if not raw:
        return ()
    return tuple(n for n in re.split(r"[\s,]+", raw.strip()) if n)


def _parse_text(text: str, source: str, start_order: int) -> list[Helper]:
    """Split one file's text into helper blocks (no cross-block checks)."""
    lines = text.splitlines()
    markers: list[tuple[int, str, tuple[str, ...]]] = []
    for idx, line in enumerate(lines):
        if "@helper" not in line or not _MARKER_START.match(line):  # (the cheap test first)
            continue
        m = _MARKER.match(line)
        if m is None:
            raise PreludeError(f"{source}:{idx + 1}: malformed helper marker: {line.strip()!r}")
        markers.append((idx, m.group("name"), _parse_requires(m.group("requires"))))
    helpers: list[Helper] = []
    for k, (idx, name, requires) in enumerate(markers):
        end = markers[k + 1][0] if k + 1 < len(markers) else len(lines)
        block = lines[idx:end]
        while block and not block[-1].strip():
            block.pop()
        helpers.append(
            Helper(
                name=name,
                requires=requires,
                text="\n".join(block) + "\n",
                source=source,
                line=idx + 1,
                order=start_order + k,
            )
        )
    return helpers


def _calls_or_defines(body: str, name: str) -> bool:
    """Whether ``name(`` occurs in ``body`` as a whole word (blanks allowed before the
    parenthesis), found by ``str.find``: a regex per helper name cost a compile each at
    every start, one pattern for all names a scan of every word of the prelude."""
    i = body.find(name)
    while i >= 0:
        before = body[i - 1] if i else " "
        if not (before.isalnum() or before == "_") and _OPEN_PAREN.match(body, i + len(name)):
            return True
        i = body.find(name, i + 1)
    return False


class Prelude:
    """A checked set of helpers with dependency-ordered emission."""

    def __init__(self, helpers: Iterable[Helper]) -> None:
        """Check ``helpers`` (names, definitions, requirements, cycles).

        Raises:
            PreludeError: on any inconsistency.
        """
        by_name: dict[str, Helper] = {}
        for h in helpers:
            where = f"{h.source}:{h.line}"
            if not h.name.startswith("rsl_"):
                raise PreludeError(f"{where}: helper name {h.name!r} must start with 'rsl_'")
            if h.name in by_name:
                first = by_name[h.name]
                raise PreludeError(
                    f"{where}: helper {h.name!r} already defined at {first.source}:{first.line}"
                )
            body = h.text.split("\n", 1)[1] if "\n" in h.text else ""
            if not _calls_or_defines(body, h.name):
                raise PreludeError(f"{where}: block {h.name!r} does not define {h.name}(...)")
            for r in h.requires:
                if not _IDENT.match(r):
                    raise PreludeError(f"{where}: bad requirement name {r!r}")
            by_name[h.name] = h
        for h in by_name.values():
            missing = [r for r in h.requires if r not in by_name]
            if missing:
                raise PreludeError(
                    f"{h.source}:{h.line}: {h.name!r} requires unknown helper(s) {missing}"
                )
        self._helpers: dict[str, Helper] = by_name
        self._check_acyclic()

    @classmethod
    def from_text(cls, text: str, source: str = "<string>") -> Prelude:
        """Parse one prelude text (for tests and tools)."""
        return cls(_parse_text(text, source, 0))

    @classmethod
    def from_files(cls, paths: Iterable[Path]) -> Prelude:
        """Parse prelude files in the given order.

        Raises:
            PreludeError: if no file is given or a file is malformed.
            OSError: if a file cannot be read.
        """
        helpers: list[Helper] = []
        count = 0
        for path in paths:
            count += 1
            helpers.extend(_parse_text(path.read_text(encoding="utf-8"), str(path), len(helpers)))
        if count == 0:
            raise PreludeError("no prelude files found")
        return cls(helpers)

    def _check_acyclic(self) -> None:
        state: dict[str, int] = {}  # 1 = on stack, 2 = done

        def visit(name: str, path: list[str]) -> None:
            s = state.get(name)
            if s == 2:
                return
            if s == 1:
                cycle = path[path.index(name) :] + [name]
                h = self._helpers[name]
                raise PreludeError(f"{h.source}:{h.line}: requirement cycle: {' -> '.join(cycle)}")
            state[name] = 1
            path.append(name)
            for r in self._helpers[name].requires:
                visit(r, path)
            path.pop()
            state[name] = 2

        for n in self._helpers:
            visit(n, [])

    @property
    def helpers(self) -> Mapping[str, Helper]:
        """All helpers by name (read-only view)."""
        return dict(self._helpers)

    def available(self) -> set[str]:
        """Names of all helpers."""
        return set(self._helpers)

    def helper(self, name: str) -> Helper:
        """The helper called ``name``.

        Raises:
            UnknownHelperError: if there is none.
        """
        try:
            return self._helpers[name]
        except KeyError:
            raise UnknownHelperError(f"unknown prelude helper {name!r}") from None

    def closure(self, names: Iterable[str]) -> list[str]:
        """``names`` plus their transitive requirements, in emission order.

        Dependencies come before dependents; among helpers whose requirements are
        all placed, the one earliest in the files goes first.

        Raises:
            UnknownHelperError: if a name is not a helper.
        """
        wanted = set(names)
        unknown = sorted(wanted - self._helpers.keys())
        if unknown:
            raise UnknownHelperError(f"unknown prelude helper(s): {', '.join(unknown)}")
        needed: set[str] = set()
        stack = list(wanted)
        while stack:
            n = stack.pop()
            if n in needed:
                continue
            needed.add(n)
            stack.extend(self._helpers[n].requires)
        pending = {n: set(self._helpers[n].requires) for n in needed}
        users: dict[str, list[str]] = {n: [] for n in needed}
        for n, reqs in pending.items():
            for r in reqs:
                users[r].append(n)
        ready = [(self._helpers[n].order, n) for n, reqs in pending.items() if not reqs]
        heapq.heapify(ready)
        out: list[str] = []
        while ready:
            _, n = heapq.heappop(ready)
            out.append(n)
            for u in users[n]:
                pending[u].discard(n)
                if not pending[u]:
                    heapq.heappush(ready, (self._helpers[u].order, u))
        return out

    def emit(self, names: Iterable[str]) -> str:
        """OSL source of ``names`` and their requirements (see :meth:`closure`).

        Blocks are separated by one blank line; the result ends with a newline,
        or is ``""`` when nothing is asked for.

        Raises:
            UnknownHelperError: if a name is not a helper.
        """
        return "\n".join(self._helpers[n].text for n in self.closure(names))


@functools.lru_cache(maxsize=1)
def default_prelude() -> Prelude:
    """The prelude read from :data:`PRELUDE_DIR` (parsed once per process).

    Raises:
        PreludeError: if the files are missing or malformed.
    """
    return Prelude.from_files(sorted(PRELUDE_DIR.glob(PRELUDE_GLOB)))


def emit(names: Iterable[str]) -> str:
    """OSL text of the named helpers plus their transitive requirements, in
    dependency order (see :meth:`Prelude.emit`); remembered per set of names (shaders
    ask for the same few sets again and again)."""
    return _emit(frozenset(names))


@functools.lru_cache(maxsize=256)
def _emit(names: frozenset[str]) -> str:
    return default_prelude().emit(names)


def available() -> set[str]:
    """Names of all helpers in the default prelude."""
    return default_prelude().available()
