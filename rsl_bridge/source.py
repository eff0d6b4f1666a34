"""Source text, spans and the source map.

Contract
- A ``SourceFile`` is one file as read from disk (or given as a string): its decoded text
  (UTF-8, falling back to Latin-1; CRLF and lone CR normalised to LF) and line starts.
- A ``Span`` is a pair of character offsets into ONE buffer: the preprocessed translation
  unit that the lexer reads. Line and column are computed only when a message is rendered
  (as naga's ``span.rs`` does).
- A ``SourceMap`` maps an offset of the preprocessed buffer back to the original file,
  line and column. It is a sorted list of segments; text copied verbatim maps linearly,
  text produced by a macro expansion maps to the macro's invocation (with the macro's
  name kept for an "in expansion of" note).

- Every input file is read through ``read_input_bytes``: regular files only, at most
  ``max_input_size()`` bytes (4 MiB unless ``RSL_BRIDGE_MAX_INPUT_SIZE`` or
  ``input_size_limit`` says otherwise).

Non-goals: no include policy (the preprocessor decides what to read), no rendering.
"""

from __future__ import annotations

import bisect
import contextlib
import os
import stat
from collections.abc import Iterator
from contextvars import ContextVar
from itertools import accumulate
from pathlib import Path

from .records import field, node, record

#: Inputs (shaders, includes, light rigs) larger than this many bytes are refused.
DEFAULT_MAX_INPUT_SIZE = 4 * 1024 * 1024
#: The environment variable that overrides DEFAULT_MAX_INPUT_SIZE (a number of bytes).
MAX_INPUT_SIZE_ENV = "RSL_BRIDGE_MAX_INPUT_SIZE"
_limit_override: ContextVar[int | None] = ContextVar("rsl_bridge_max_input", default=None)


def max_input_size() -> int:
    """The input size limit in bytes: ``input_size_limit``'s, else the environment
    variable's, else DEFAULT_MAX_INPUT_SIZE (also when the variable is not a number)."""
    override = _limit_override.get()
    if override is not None:
        return override
    text = os.environ.get(MAX_INPUT_SIZE_ENV, "").strip()
    return int(text) if text.isdigit() else DEFAULT_MAX_INPUT_SIZE


@contextlib.contextmanager
def input_size_limit(limit: int | None) -> Iterator[None]:
    """Within the block, inputs over ``limit`` bytes are refused (None: the default)."""
    token = _limit_override.set(limit)
    try:
        yield
    finally:
        _limit_override.reset(token)


def _file_kind(mode: int) -> str:
    for test, word in ((stat.S_ISDIR, "a folder"), (stat.S_ISCHR, "a character device"),
                       (stat.S_ISBLK, "a block device"), (stat.S_ISFIFO, "a FIFO"),
                       (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return word
    return "not a regular file"


def read_input_bytes(path: str | Path, limit: int | None = None) -> bytes:
    """The bytes of an input file, refusing what is not a regular file or is over ``limit``
    bytes (default ``max_input_size()``) with an OSError whose ``strerror`` says why, so
    ``/dev/zero`` or a FIFO is never read without bound (or waited on)."""
    limit = max_input_size() if limit is None else limit
    fd = os.open(path, os.O_RDONLY | _O_NONBLOCK)
    try:  # (plain os.read: no file object, which costs more than the read itself)
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise OSError(0, f"not a regular file ({_file_kind(st.st_mode)})", str(path))
        # reading limit + 1 would allocate the whole limit (megabytes) for every file: ask
        # for the size fstat gives, then for the rest should the file have grown since
        want = min(st.st_size, limit) + 1
        data = _read_upto(fd, want)
        if len(data) == want and want <= limit:
            data += _read_upto(fd, limit + 1 - want)
    finally:
        os.close(fd)
    if len(data) > limit:
        raise OSError(0, f"the file is over the input size limit of {limit} bytes (set it "
                      f"with --max-input-size or {MAX_INPUT_SIZE_ENV})", str(path))
    return data


_PLUS_ONE = (1).__add__
_PATH_TYPE = type(Path())  # (PosixPath or WindowsPath: what Path() makes here)
_O_NONBLOCK = getattr(os, "O_NONBLOCK", 0)


def _read_upto(fd: int, size: int) -> bytes:
    """Up to ``size`` bytes of ``fd`` (fewer only at its end), as a file object's
    ``read(size)`` gives them."""
    data = os.read(fd, size)
    if len(data) == size or not data:
        return data
    parts = [data]
    size -= len(data)
    while size > 0:
        more = os.read(fd, size)
        if not more:
            break
        parts.append(more)
        size -= len(more)
    return b"".join(parts)


def decode_text(data: bytes) -> str:
    """Decode shader bytes: UTF-8 (BOM allowed), else Latin-1; newlines become LF."""
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        text = data.decode("latin-1")
    return text.replace("\r\n", "\n").replace("\r", "\n")


@node
class SourceFile:
    """One original source file: its display name, decoded text and line starts."""

    name: str
    text: str
    path: Path | None = None
    line_starts: list[int] = field(default_factory=list)
    # added to every line number reported (a ``#line`` view of the file)
    line_shift: int = 0

    def __post_init__(self) -> None:
        if not self.line_starts:  # 0, then one past each newline (no Python step per line)
            lines = self.text.split("\n")
            del lines[-1]
            self.line_starts = list(accumulate(map(_PLUS_ONE, map(len, lines)), initial=0))

    @classmethod
    def read(cls, path: Path, name: str | None = None) -> SourceFile:
        """Read and decode a file. Raises OSError as the OS reports it, and for a file that
        is not a regular file or is over the input size limit (``read_input_bytes``)."""
        data = read_input_bytes(path)
        return cls(name or str(path), decode_text(data),
                   path if type(path) is _PATH_TYPE else Path(path))

    def line_col(self, offset: int) -> tuple[int, int]:
        """1-based line and column of a character offset."""
        offset = max(0, min(offset, len(self.text)))
        line = bisect.bisect_right(self.line_starts, offset) - 1
        return line + 1 + self.line_shift, offset - self.line_starts[line] + 1

    def line_text(self, line: int) -> str:
        """The text of a 1-based line (as reported, ``line_shift`` included), without its
        newline."""
        line -= self.line_shift
        if line < 1 or line > len(self.line_starts):
            return ""
        start = self.line_starts[line - 1]
        end = self.text.find("\n", start)
        return self.text[start:] if end < 0 else self.text[start:end]


@record(frozen=True, slots=True)
class Span:
    """Half-open character range [start, end) in the preprocessed buffer."""

    start: int
    end: int

    def to(self, other: Span) -> Span:
        """The span covering self through other."""
        return make_span(min(self.start, other.start), max(self.end, other.end))


def span_maker():
    """``make(start, end)``: ``Span(start, end)`` without the frozen dataclass's
    ``__init__`` (two ``object.__setattr__`` calls through Python: the lexer makes one
    span per token). Bind it once: ``make = span_maker()``."""
    new, set_start, set_end = object.__new__, Span.start.__set__, Span.end.__set__

    def make(start: int, end: int) -> Span:
        s = new(Span)
        set_start(s, start)
        set_end(s, end)
        return s

    return make


make_span = span_maker()


@record(frozen=True, slots=True)
class Location:
    """A resolved position in an original file."""

    file: SourceFile
    offset: int
    macro: str | None = None

    @property
    def line_col(self) -> tuple[int, int]:
        return self.file.line_col(self.offset)


@record(frozen=True, slots=True)
class Segment:
    """Output range [out_start, out_end) came from ``file`` at ``src_start``.

    ``linear`` segments are verbatim copies (offset k of the segment is src_start + k);
    others (macro expansions) map every offset to ``src_start`` / ``src_end``.
    """

    out_start: int
    out_end: int
    file: SourceFile
    src_start: int
    src_end: int
    linear: bool = True
    macro: str | None = None


class SourceMap:
    """Maps offsets of the preprocessed buffer back to original files."""

    def __init__(self, segments: list[Segment] | None = None) -> None:
        self.segments: list[Segment] = sorted(segments or [], key=lambda s: s.out_start)
        self._starts = [s.out_start for s in self.segments]

    @classmethod
    def identity(cls, file: SourceFile) -> SourceMap:
        """The map of a buffer that is the file itself."""
        n = len(file.text)
        return cls([Segment(0, n + 1, file, 0, n + 1)])

    def add(self, seg: Segment) -> None:
        if seg.out_end <= seg.out_start:
            return
        if self.segments and seg.out_start < self.segments[-1].out_start:
            raise ValueError("segments must be added in output order")
        self.segments.append(seg)
        self._starts.append(seg.out_start)

    def _segment(self, offset: int) -> Segment | None:
        if not self.segments:
            return None
        i = bisect.bisect_right(self._starts, offset) - 1
        if i < 0:
            i = 0
        return self.segments[i]

    def locate(self, offset: int, end: bool = False) -> Location | None:
        """Where an output offset came from (``end`` picks a macro's end position)."""
        seg = self._segment(offset)
        if seg is None:
            return None
        if seg.linear:
            return Location(seg.file, seg.src_start + (offset - seg.out_start), seg.macro)
        return Location(seg.file, seg.src_end if end else seg.src_start, seg.macro)

    def line_of(self, offset: int) -> tuple[int, str] | None:
        """``(locate(offset).line_col[0], locate(offset).file.name)`` without making the
        Location (lowering asks it for every statement); None where ``locate`` is None."""
        seg = self._segment(offset)
        if seg is None:
            return None
        at = seg.src_start + (offset - seg.out_start) if seg.linear else seg.src_start
        return seg.file.line_col(at)[0], seg.file.name

    def locate_span(self, span: Span) -> tuple[Location | None, int]:
        """Start location and caret width (at least 1) of a span."""
        start = self.locate(span.start)
        if start is None:
            return None, 1
        last = self.locate(max(span.start, span.end - 1), end=True)
        width = 1
        if last is not None and last.file is start.file:
            if start.line_col[0] == last.line_col[0]:
                tail = 1 if self._is_linear(max(span.start, span.end - 1)) else 0
                width = max(1, last.offset - start.offset + tail)
        return start, width

    def _is_linear(self, offset: int) -> bool:
        seg = self._segment(offset)
        return bool(seg and seg.linear)
