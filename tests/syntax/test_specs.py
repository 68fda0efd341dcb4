"""The example specs in ``specs/`` parse, print back to themselves, and are commented."""
from __future__ import annotations

from pathlib import Path

import pytest

from stlc.syntax.ast import SignalDecl, SpecDecl
from stlc.syntax.parser import parse, parse_file
from stlc.syntax.printer import to_text

SPECS = sorted((Path(__file__).parents[2] / "specs").glob("*.stl"))
# name -> in the τd-MDP fragment?
EXPECTED = {
    "two_wheeled_robot": True, "reach_avoid": True, "patrol": True, "cartpole_settling": True,
    "pendulum_swing_up": True, "dock_until": False, "request_response": False,
    "reach_hold": False, "door_key_until": False, "reach_avoid_conjunction": False,   # unrolled (issue 29)
}


def test_the_spec_folder_holds_the_paper_spec_and_six_more() -> None:
    assert {p.stem for p in SPECS} >= set(EXPECTED)


@pytest.mark.parametrize("path", SPECS, ids=lambda p: p.stem)
def test_spec_parses_round_trips_and_is_commented(path: Path) -> None:
    module = parse_file(path)
    assert sum(isinstance(s, SpecDecl) for s in module.statements) == 1
    assert parse(to_text(module)) == module
    assert path.read_text(encoding="utf-8").lstrip().startswith("#")


def test_pendulum_spec_observes_gymnasium_pendulum() -> None:
    module = parse_file(next(p for p in SPECS if p.stem == "pendulum_swing_up"))
    signals = [s.name for s in module.statements if isinstance(s, SignalDecl)]
    assert signals == ["cos_th", "sin_th", "thdot"]


@pytest.mark.parametrize("name, in_fragment", sorted(EXPECTED.items()))
def test_specs_sit_where_they_say_relative_to_the_fragment(name: str, in_fragment: bool) -> None:
    checker = pytest.importorskip("stlc.check.checker")
    checked = checker.check(parse_file(next(p for p in SPECS if p.stem == name)))
    assert checked.in_fragment is in_fragment
    if name == "pendulum_swing_up":
        assert checked.horizon <= 199  # Pendulum-v1 episodes have 200 steps
