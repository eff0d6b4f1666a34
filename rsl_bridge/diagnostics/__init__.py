"""Diagnostics: what went wrong, where, and what to do about it.

Input: a code from ``codes.REGISTRY``, its format arguments and a ``Span`` of the
preprocessed buffer (or none, for driver errors). Output: rustc-style text
(``render_text``) or JSON (``render_json``). Stages collect diagnostics in a ``Reporter``;
the driver stops before the next stage once one holds an error.
"""

from __future__ import annotations

from ..records import field, node
from ..source import SourceFile, Span
from .codes import REGISTRY, Code


class _Default(dict):
    def __missing__(self, key: str) -> str:
        return "{" + key + "}"


@node
class Note:
    message: str
    span: Span | None = None


@node
class Diagnostic:
    code: str
    args: dict[str, object] = field(default_factory=dict)
    span: Span | None = None
    notes: list[Note] = field(default_factory=list)
    help: str | None = None  # overrides the registry's help line when set
    # a location outside the preprocessed buffer (driver errors): (file name, line, col)
    where: tuple[str, int, int] | None = None
    # a position in an original file, for stages before the buffer exists (the
    # preprocessor): (SourceFile, character offset, caret width)
    origin: tuple[SourceFile, int, int] | None = None

    @property
    def entry(self) -> Code:
        return REGISTRY[self.code]

    @property
    def is_error(self) -> bool:
        return self.entry.is_error

    @property
    def severity(self) -> str:
        return "error" if self.is_error else "warning"

    @property
    def message(self) -> str:
        return self.entry.template.format_map(_Default(self.args))

    @property
    def help_text(self) -> str | None:
        text = self.help if self.help is not None else self.entry.help
        if text is None:
            return None
        return text.format_map(_Default(self.args))


class Reporter:
    """Collects diagnostics of one translation."""

    def __init__(self) -> None:
        self.items: list[Diagnostic] = []

    def report(
        self,
        code: str,
        span: Span | None = None,
        help: str | None = None,
        notes: list[Note] | None = None,
        origin: tuple[SourceFile, int, int] | None = None,
        **args: object,
    ) -> Diagnostic:
        if code not in REGISTRY:
            raise KeyError(f"unregistered diagnostic code {code}")
        diag = Diagnostic(code, dict(args), span, list(notes or []), help, origin=origin)
        self.items.append(diag)
        return diag

    def extend(self, diags: list[Diagnostic]) -> None:
        self.items.extend(diags)

    @property
    def has_errors(self) -> bool:
        return any(d.is_error for d in self.items)

    @property
    def errors(self) -> list[Diagnostic]:
        return [d for d in self.items if d.is_error]

    @property
    def warnings(self) -> list[Diagnostic]:
        return [d for d in self.items if not d.is_error]


class CompileError(Exception):
    """Raised by a stage that cannot go on; carries the diagnostics reported so far."""

    def __init__(self, diagnostics: list[Diagnostic]) -> None:
        super().__init__("; ".join(d.message for d in diagnostics))
        self.diagnostics = diagnostics
