"""Every checker error and fragment problem, rendered in full (location, source line,
caret, hint) and compared with ``tests/check/golden/<case>.txt``.

Regenerate after a deliberate wording change with ``STLC_REGEN_GOLDEN=1`` and review
the diff.
"""
from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import pytest

from stlc.check.checker import check
from stlc.errors import SpecError, SpecErrors
from stlc.syntax.ast import Module
from stlc.syntax.parser import parse

from .cases import ERRORS, FRAGMENT, KEYWORDS

GOLDEN = Path(__file__).parent / "golden"
REGEN = os.environ.get("STLC_REGEN_GOLDEN") == "1"


def module_for(name: str, text: str) -> Module:
    """Parse ``text``; keyword cases are parsed with a placeholder, then renamed."""
    if name not in KEYWORDS:
        return parse(text, filename="spec.stl")
    placeholder, keyword = KEYWORDS[name]
    module = parse(text, filename="spec.stl")
    statements = tuple(
        dataclasses.replace(s, name=keyword) if getattr(s, "name", None) == placeholder else s
        for s in module.statements)
    return Module(statements, filename=module.filename,
                  source=module.source.replace(placeholder, keyword, 1))


def compare(name: str, rendered: str) -> None:
    path = GOLDEN / f"{name}.txt"
    if REGEN:
        path.write_text(rendered + "\n", encoding="utf-8")
    assert path.exists(), f"missing {path.name}: run with STLC_REGEN_GOLDEN=1"
    assert rendered + "\n" == path.read_text(encoding="utf-8")


@pytest.mark.parametrize("name", sorted(ERRORS))
def test_checker_error_messages(name: str) -> None:
    module = module_for(name, ERRORS[name])
    with pytest.raises(SpecError) as info:
        check(module)
    err = info.value
    errors = err.errors if isinstance(err, SpecErrors) else [err]
    assert all(e.source is not None and e.hint for e in errors)
    assert "Traceback" not in str(err)
    compare(name, str(err))


@pytest.mark.parametrize("name", sorted(FRAGMENT))
def test_fragment_problem_messages(name: str) -> None:
    checked = check(module_for(name, FRAGMENT[name]))   # valid STL: no exception
    assert not checked.in_fragment and checked.fragment_problems
    assert all(p.hint for p in checked.fragment_problems)
    compare(name, "\n".join(str(p) for p in checked.fragment_problems))


def test_every_golden_file_has_a_case() -> None:
    stems = {p.stem for p in GOLDEN.glob("*.txt")}
    assert stems == set(ERRORS) | set(FRAGMENT)
