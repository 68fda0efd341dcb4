"""Every spec shipped in ``specs/`` parses and checks (the syntax engineer adds more)."""
from __future__ import annotations

from pathlib import Path

import pytest

from stlc.check.checker import check
from stlc.syntax.parser import parse_file
from stlc.syntax.printer import to_text

SPECS = sorted((Path(__file__).parents[2] / "specs").glob("*.stl"))


def test_there_are_specs() -> None:
    assert any(p.name == "two_wheeled_robot.stl" for p in SPECS)


@pytest.mark.parametrize("path", SPECS, ids=lambda p: p.name)
def test_spec_checks(path: Path) -> None:
    checked = check(parse_file(path))
    assert checked.horizon >= 0
    assert checked.in_fragment or checked.fragment_problems
    assert all(p.hint and p.source is not None for p in checked.fragment_problems)
    if checked.tau_d is not None:          # the numbers of Definition 1 hang together
        frag = checked.tau_d
        assert checked.horizon == frag.outer_end + frag.tau - 1
        assert frag.M == len(frag.subformulas) >= 1
    # the normalised formula is a spec of its own, with the same horizon
    signals = "signal " + ", ".join(checked.signals) + "\n"
    from stlc.syntax.parser import parse

    again = check(parse(signals + "spec " + to_text(checked.formula) + "\n"))
    assert again.horizon == checked.horizon and again.in_fragment == checked.in_fragment


def test_the_papers_spec_numbers() -> None:
    checked = check(parse_file(Path(__file__).parents[2] / "specs" / "two_wheeled_robot.stl"))
    frag = checked.require_fragment()
    assert (checked.horizon, frag.tau, frag.M, frag.kind, frag.outer_end) == (999, 100, 2, "G", 900)
    assert checked.state_dims(n_u=2, d=10) == (320, 25)
    assert checked.state_dims(n_u=2, d=0) == (300, 5)


@pytest.mark.parametrize("name, numbers", [
    ("reach_hold.stl", ("G", 30, 21, 32, 50)),              # F over G
    ("door_key_until.stl", ("G", 0, 26, 51, 25)),           # until
    ("reach_avoid_conjunction.stl", ("G", 0, 21, 2, 20)),   # a conjunction at the top
])
def test_unrolled_example_specs(name: str, numbers: tuple) -> None:
    """The examples of each rewritten form: outside the fragment as written, unrolled exactly."""
    checked = check(parse_file(Path(__file__).parents[2] / "specs" / name))
    frag = checked.require_fragment()
    assert not checked.in_fragment and frag is checked.unrolled
    assert (frag.kind, frag.outer_end, frag.tau, frag.M, checked.horizon) == numbers
    assert checked.horizon == frag.outer_end + frag.tau - 1
