"""A small line writer for generated Python (Jinja2's ``CodeGenerator`` idea, in 40 lines).

Generated code is one operation per line, so a formula nested thousands deep
still compiles; nothing a user wrote ever becomes an identifier: values are
named by index (``f3``, ``m12``) and numbers go through :func:`number`.
"""
from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager


class Writer:
    """Accumulates indented source lines.

    >>> w = Writer()
    >>> w.writeline("def f(x):")
    >>> with w.indent():
    ...     w.writeline("return x")
    >>> print(w.source(), end="")
    def f(x):
        return x
    """

    def __init__(self) -> None:
        self._lines: list[str] = []
        self._depth = 0

    def writeline(self, line: str = "") -> None:
        self._lines.append(("    " * self._depth + line) if line else "")

    @contextmanager
    def indent(self) -> Iterator[None]:
        self._depth += 1
        try:
            yield
        finally:
            self._depth -= 1

    def extend(self, other: Writer) -> None:
        """Append another writer's lines, indented by this writer's current depth."""
        for line in other._lines:
            self.writeline(line)

    def source(self) -> str:
        return "\n".join(self._lines) + "\n"


def number(value: float) -> str:
    """A float literal: ``repr`` of a finite float, ``_INF``/``_NINF`` for ±inf, never NaN.

    >>> number(3.75), number(-float("inf"))
    ('3.75', '_NINF')
    """
    v = float(value)
    if math.isnan(v):
        raise ValueError("NaN constant in a compiled formula")
    if math.isinf(v):
        return "_INF" if v > 0 else "_NINF"
    text = repr(v)
    assert float(text) == v or v == 0.0
    return f"({text})" if text.startswith("-") else text
