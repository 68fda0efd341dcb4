"""``.stl`` text → :class:`~stlc.syntax.ast.Module`, or one clear :class:`SpecError`.

The stages, each in its own module:

1. :mod:`~stlc.syntax.source` vets the raw input: at most 1 MB, UTF-8 (the byte
   offset of a bad byte is reported), no NUL or stray control characters, and no
   Unicode look-alikes (``−``, ``١٠``, fullwidth letters, non-breaking spaces, smart
   quotes) outside comments: each is named by code point with its ASCII twin.
2. :mod:`~stlc.syntax.grammar` holds the LALR parser (iterative, whatever the input).
   Statements end at a newline; a statement continues on the next line inside
   ``( )``/``[ ]``, after a token that cannot end one (an operator, ``=``, ``,``), or
   when the next line starts with an infix operator (``and``, ``or``, ``+``, ``->``...).
3. :mod:`~stlc.syntax.build` turns the tree into the AST without recursion.
4. :mod:`~stlc.syntax.walk` enforces the nesting limit (``MAX_DEPTH`` = 200 levels
   of operators; parentheses are free): the checker and compiler hash and compare
   these trees, and dataclass equality recurses, so anything deeper gets
   ``SpecTooDeepError("nested too deeply (N > 200)")`` here rather than a
   ``RecursionError`` later.

The parser accepts any number of ``spec`` statements (an empty file is an empty
Module); the checker requires exactly one.  ``nan`` and ``inf`` are plain names.

    >>> m = parse("signal x\\nspec G[0,10] x <= 1")
    >>> type(m.statements[1].body).__name__
    'Always'
"""
from __future__ import annotations

import os
from pathlib import Path

from lark.exceptions import LarkError, VisitError

from stlc.errors import Source, SpecError, SpecTooDeepError, UsageError
from stlc.syntax import walk
from stlc.syntax.ast import ConstDecl, FormulaDecl, Module, SpecDecl, Statement
from stlc.syntax.build import to_statements
from stlc.syntax.diagnostics import syntax_error
from stlc.syntax.grammar import get_parser
from stlc.syntax.source import MAX_SOURCE_BYTES, check_size, prepare

__all__ = ["MAX_SOURCE_BYTES", "parse", "parse_file"]


def parse(text: str | bytes, filename: str | None = None) -> Module:
    """Parse a whole spec file; bytes are decoded as UTF-8.

    >>> parse("signal x, y").statements[1].name
    'y'
    """
    name = filename or "<string>"
    source_text = prepare(text, name)
    source = Source(source_text, name)
    try:
        statements = _statements(source_text)
        for statement in statements:
            _check_depth(statement)
    except SpecError as err:
        raise err.with_source(source) from None
    return Module(statements, filename=name, source=source_text)


def parse_file(path: str | os.PathLike[str]) -> Module:
    """Read and parse a spec file (never reading more than the size limit).

    An unreadable path is a :class:`~stlc.errors.UsageError`, which the CLI prints cleanly.
    """
    name = os.fspath(path)
    try:
        with Path(path).open("rb") as handle:
            check_size(os.fstat(handle.fileno()).st_size, name)
            data = handle.read(MAX_SOURCE_BYTES + 1)
    except OSError as exc:
        raise UsageError(f"cannot read spec file {name!r}: {exc.strerror or exc}") from None
    return parse(data, filename=name)


def _statements(text: str) -> tuple[Statement, ...]:
    try:
        return to_statements(get_parser().parse(text))
    except VisitError as exc:  # only our own errors can be inside
        raise exc.orig_exc from None
    except LarkError as exc:
        raise syntax_error(exc, text) from None
    except RecursionError:  # a safety net: nothing on this path recurses per level
        raise SpecTooDeepError(f"nested too deeply (over {walk.MAX_DEPTH} levels)") from None


def _check_depth(statement: Statement) -> None:
    if isinstance(statement, (ConstDecl, FormulaDecl, SpecDecl)):
        walk.check_depth(walk.children(statement)[0])
