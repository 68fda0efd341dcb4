"""Load ``stl.lark`` and build the one LALR parser that every parse shares.

The grammar is package data: an installed wheel carries it as ``stlc/grammars/stl.lark``
(pyproject maps the top-level ``grammars/`` there); a source checkout has no
``stlc/grammars/``, so we fall back to the repository's ``grammars/`` folder.

    >>> get_parser().parse("signal x\\nspec G[0,2] x <= 1").data == "start"
    True
"""
from __future__ import annotations

import functools
import importlib.resources
from collections.abc import Iterator
from pathlib import Path

from lark import Lark, Token

GRAMMAR_NAME = "stl.lark"

# Tokens after which a newline really ends a statement; after anything else
# (an operator, '=', ',', '[', a keyword) the statement continues on the next line.
ENDS_STATEMENT = frozenset({"NAME", "NUMBER", "TRUE", "FALSE", "RPAR"})
OPENERS = frozenset({"LPAR", "LSQB"})
CLOSERS = frozenset({"RPAR", "RSQB"})


class StatementJoiner:
    """Postlexer deciding which newlines end statements.

    LALR cannot ignore newlines only inside parentheses, so this filter does it:
    newlines inside ``( )``/``[ ]`` or after a token that cannot end a statement are
    dropped, runs of newlines collapse to one, and the last statement gets a
    (zero-width) newline even when the file does not end with one.
    """

    always_accept = ("_NL",)

    def process(self, stream: Iterator[Token]) -> Iterator[Token]:
        depth = 0
        last: Token | None = None
        for tok in stream:
            if tok.type == "_NL":
                if depth == 0 and last is not None and last.type in ENDS_STATEMENT:
                    yield tok
                    last = tok
                continue
            if tok.type in OPENERS:
                depth += 1
            elif tok.type in CLOSERS:
                depth = max(0, depth - 1)
            yield tok
            last = tok
        if depth == 0 and last is not None and last.type in ENDS_STATEMENT:
            yield _end_of_file(last)


def _end_of_file(last: Token) -> Token:
    """A zero-width newline just after ``last`` (its value '' marks the end of the file)."""
    return Token(
        "_NL", "", start_pos=last.end_pos, line=last.end_line, column=last.end_column,
        end_line=last.end_line, end_column=last.end_column, end_pos=last.end_pos,
    )


def grammar_text() -> str:
    """The grammar source, from package data when installed, else from the repository."""
    packaged = importlib.resources.files("stlc") / "grammars" / GRAMMAR_NAME
    if packaged.is_file():
        return packaged.read_text(encoding="utf-8")
    repo = Path(__file__).resolve().parents[2] / "grammars" / GRAMMAR_NAME
    return repo.read_text(encoding="utf-8")


@functools.lru_cache(maxsize=1)
def get_parser() -> Lark:
    """The shared parser (built once: building costs far more than a typical parse)."""
    return Lark(
        grammar_text(),
        parser="lalr",
        lexer="contextual",
        postlex=StatementJoiner(),
        propagate_positions=True,
        maybe_placeholders=False,
    )
