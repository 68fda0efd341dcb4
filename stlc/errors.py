"""One exception family for everything a user can get wrong in a spec.

Every error knows where it happened (a :class:`Span`) and renders itself as

    file.stl:3:14: error: unknown signal 'z'
        spec G[0,10] z <= 1
                     ^
    hint: known signals are x, y; did you mean 'x'?

so the CLI only has to print ``str(err)``.  Several problems found in one pass
(the checker collects them all) travel together in :class:`SpecErrors`.
"""
from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any, NoReturn


@dataclass(frozen=True)
class Span:
    """A region of source text: 1-based line/column of its start, 0-based offsets.

    ``end_line``/``end_column`` point just past the last character (lark's convention).
    """

    line: int
    column: int
    end_line: int
    end_column: int
    start_pos: int = 0
    end_pos: int = 0


@dataclass(frozen=True)
class Source:
    """The text a span refers to, kept so errors can quote the offending line."""

    text: str
    filename: str = "<string>"

    def line_text(self, line: int) -> str:
        lines = self.text.splitlines()
        return lines[line - 1] if 1 <= line <= len(lines) else ""


class SpecError(ValueError):
    """Base of every spec problem: message + optional location + optional hint."""

    kind = "error"

    def __init__(
        self,
        message: str,
        span: Span | None = None,
        source: Source | None = None,
        hint: str | None = None,
    ) -> None:
        self.message = message
        self.span = span
        self.source = source
        self.hint = hint
        super().__init__(self.render())

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickled by its parts (a pickled spec carries its fragment problems), not its rendering."""
        return (type(self), (self.message, self.span, self.source, self.hint), self.__dict__)

    def with_source(self, source: Source) -> SpecError:
        """Attach the source text (errors raised deep inside know only the span)."""
        if self.source is None:
            self.source = source
            self.args = (self.render(),)
        return self

    @property
    def location(self) -> str:
        name = self.source.filename if self.source else "<string>"
        if self.span is None:
            return name
        return f"{name}:{self.span.line}:{self.span.column}"

    def render(self) -> str:
        out = [f"{self.location}: {self.kind}: {self.message}"]
        if self.span is not None and self.source is not None:
            text = self.source.line_text(self.span.line)
            if text:
                if self.span.end_line == self.span.line:
                    width = max(1, self.span.end_column - self.span.column)
                else:
                    width = max(1, len(text) - self.span.column + 1)
                text, column, width = _clip_line(text, self.span.column, width)
                # Tabs are kept so the caret lines up with the quoted line.
                pad = "".join("\t" if c == "\t" else " " for c in text[: column - 1])
                out.append("    " + text)
                out.append("    " + pad + "^" + "~" * (width - 1))
        if self.hint:
            out.append(f"hint: {self.hint}")
        return "\n".join(out)

    def __str__(self) -> str:
        return self.render()


QUOTE_LIMIT = 200  # longer source lines are quoted as a window around the caret


def _clip_line(text: str, column: int, width: int) -> tuple[str, int, int]:
    """(text, column, width) of the part of a long line worth quoting (a 1 MB line is not)."""
    if len(text) <= QUOTE_LIMIT:
        return text, column, width
    start = max(0, min(column - 1 - 60, len(text) - QUOTE_LIMIT))
    end = start + QUOTE_LIMIT
    head, tail = ("..." if start else ""), ("..." if end < len(text) else "")
    width = max(1, min(width, end - (column - 1)))
    return head + text[start:end] + tail, column - start + len(head), width


class SpecSyntaxError(SpecError):
    """The text is not a well-formed spec (lexing/parsing)."""


class SpecEncodingError(SpecSyntaxError):
    """Bytes that are not UTF-8, NUL characters, look-alike code points."""


class SpecNameError(SpecError):
    """Undefined, duplicate, cyclic or reserved names."""


class SpecValueError(SpecError):
    """Numbers: non-finite constants, bad interval bounds, huge horizons, x/0."""


class SpecTypeError(SpecError):
    """Arithmetic where a formula is expected, or the reverse."""


class SpecFragmentError(SpecError):
    """Valid STL, but outside the τd-MDP fragment the paper's method needs."""


class SpecTooDeepError(SpecError):
    """Nesting beyond the documented limit (instead of a RecursionError)."""


class SpecErrors(SpecError):
    """Several problems reported together; iterate over ``errors``."""

    def __init__(self, errors: Sequence[SpecError]) -> None:
        self.errors = list(errors)
        first = self.errors[0]
        super().__init__(first.message, first.span, first.source, first.hint)

    def __reduce__(self) -> tuple[Any, ...]:
        return (type(self), (self.errors,), self.__dict__)

    def with_source(self, source: Source) -> SpecErrors:
        for err in self.errors:
            err.with_source(source)
        self.source = source
        self.args = (self.render(),)
        return self

    def render(self) -> str:
        parts = [e.render() for e in self.errors]
        if len(parts) > 1:
            parts.append(f"{len(parts)} problems found")
        return "\n".join(parts)


def fail(message: str, span: Span | None = None, *, hint: str | None = None,
         cls: type[SpecError] = SpecError) -> NoReturn:
    """The single exit for errors raised while walking a spec."""
    raise cls(message, span, hint=hint)


def raise_all(errors: Iterable[SpecError], source: Source | None = None) -> None:
    """Raise the collected errors at once (nothing if the list is empty)."""
    errs = list(errors)
    if not errs:
        return
    err: SpecError = errs[0] if len(errs) == 1 else SpecErrors(errs)
    if source is not None:
        err.with_source(source)
    raise err


class TraceError(ValueError):
    """A trace or window handed to a compiled spec has the wrong shape or values."""


class UsageError(Exception):
    """A problem with the command line, a config, a run folder or a checkpoint (exit 2)."""


class PlantError(UsageError):
    """A plant that its env id cannot find or build: the id, what went wrong (with its own fix), and
    how ``--env`` names a plant — advice that does not apply where the id is a saved run's."""

    def __init__(self, env: str, problem: str, naming: str = "") -> None:
        self.env, self.problem, self.naming = env, problem, naming
        super().__init__(f"--env {env}: {problem}" + (f"; {naming}" if naming else ""))

    def __reduce__(self) -> tuple[type, tuple[str, str, str]]:   # pickles (Ray) with its fields
        return type(self), (self.env, self.problem, self.naming)
