"""Every syntax error, rendered in full (location, source line, caret, hint) and compared
with ``tests/syntax/golden/<case>.txt``.

Regenerate after a deliberate wording change with ``STLC_REGEN_GOLDEN=1 pytest
tests/syntax`` and review the diff.
"""
from __future__ import annotations

import functools
import os
import re
from pathlib import Path

import pytest
from lark.exceptions import LarkError

from stlc.errors import SpecEncodingError, SpecError, SpecErrors
from stlc.syntax.parser import parse

from .error_cases import CASES

GOLDEN = Path(__file__).parent / "golden"
REGEN = os.environ.get("STLC_REGEN_GOLDEN") == "1"
# Lark's terminal names, which must never reach a user.
TERMINAL_NAMES = re.compile(r"\b(?:LPAR|RPAR|LSQB|RSQB|COMMA|EQUAL|NAME|NUMBER|CMP|PLUS|MINUS|STAR"
                            r"|SLASH|TRUE|FALSE|_[A-Z]+|\$END|__ANON_\d+)\b")


def error_for(text: str | bytes) -> SpecError:
    with pytest.raises(SpecError) as info:
        parse(text, filename="spec.stl")
    return info.value


@functools.cache
def case_error(name: str) -> SpecError:
    """The error of a case, computed once (some cases take a second to parse)."""
    return error_for(CASES[name][0])


@pytest.mark.parametrize("name", sorted(CASES))
def test_golden_message(name: str) -> None:
    cls = CASES[name][1]
    err = case_error(name)
    assert type(err) is cls
    rendered = str(err) + "\n"
    path = GOLDEN / f"{name}.txt"
    if REGEN:
        path.write_text(rendered, encoding="utf-8")
    assert rendered == path.read_text(encoding="utf-8")


@pytest.mark.parametrize("name", sorted(CASES))
def test_messages_speak_the_spec_language(name: str) -> None:
    err = case_error(name)
    parts = err.errors if isinstance(err, SpecErrors) else [err]
    for part in parts:
        if not isinstance(part, SpecEncodingError):  # Unicode names are upper case too
            assert not TERMINAL_NAMES.search(part.message), part.message
        assert not TERMINAL_NAMES.search(part.hint or ""), part.hint
        assert part.source is not None and part.source.filename == "spec.stl"
    assert not isinstance(err.__cause__, LarkError)
    assert err.__suppress_context__ or not isinstance(err.__context__, LarkError)


def test_a_signal_called_g_gets_told_why() -> None:
    err = error_for("signal G\nspec G <= 1")
    assert "'G' is an operator" in (err.hint or "")


def test_errors_raised_while_building_the_ast_keep_their_type(monkeypatch: pytest.MonkeyPatch) -> None:
    from stlc.errors import SpecValueError
    from stlc.syntax import build

    def refuse(self: object, meta: object, items: object) -> None:
        raise SpecValueError("refused")
    monkeypatch.setattr(build.ToAst, "add", build.rule(refuse))
    with pytest.raises(SpecValueError, match="refused") as info:
        parse("spec x + 1", filename="spec.stl")
    assert info.value.source is not None  # not a lark VisitError, and it quotes the source


def test_a_recursion_error_never_escapes(monkeypatch: pytest.MonkeyPatch) -> None:
    from stlc.errors import SpecTooDeepError
    from stlc.syntax import parser

    def explode(tree: object) -> None:
        raise RecursionError
    monkeypatch.setattr(parser, "to_statements", explode)
    with pytest.raises(SpecTooDeepError, match="nested too deeply"):
        parse("spec x")


def test_no_golden_file_is_orphaned() -> None:
    assert {p.stem for p in GOLDEN.glob("*.txt")} == set(CASES)


def test_errors_carry_line_and_column() -> None:
    err = error_for("signal x\n\nspec G[0,] x")
    assert err.span is not None and (err.span.line, err.span.column) == (3, 10)
    assert err.location == "spec.stl:3:10"


def test_the_caret_lines_up_under_tabs() -> None:
    lines = str(error_for("signal x\n\tspec\tG x")).splitlines()
    assert lines[1] == "    \tspec\tG x" and lines[2] == "    \t    \t  ^"


def test_a_long_line_is_quoted_as_a_window_around_the_caret() -> None:
    err = error_for("spec " + " and ".join(["x"] * 5000) + " $")
    quoted, caret = str(err).splitlines()[1:3]
    assert len(quoted) < 220 and quoted.startswith("    ...") and quoted.endswith("$")
    assert caret.index("^") == quoted.index("$")
