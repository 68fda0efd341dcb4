"""Parse + check speed: the paper's spec, and a generated spec with 2,000 sub-formulae.

Run with ``pytest tests/benchmarks/test_bench_check.py --benchmark-enable``.  The big
spec is a balanced ``and``/``or`` tree in parentheses (the parser caps nesting at 200
levels; a flat 2,000-term chain would be 2,000 deep).
"""
from __future__ import annotations

from pathlib import Path

import pytest

from stlc.check.checker import check
from stlc.syntax.parser import parse

PAPER = (Path(__file__).parents[2] / "specs" / "two_wheeled_robot.stl").read_text(encoding="utf-8")
M = 2_000


def generated_spec(m: int = M) -> str:
    """``G[0,500] (φ_1 and φ_2 or ...)`` with ``m`` sub-formulae over three signals."""
    subs = [f"{'GF'[k % 2]}[{k % 5},{k % 5 + k % 40}] "
            f"(x <= {k % 7} and y >= -{k % 3}.5 or not abs(z - {k % 11}) < 0.25)"
            for k in range(m)]
    level = 0
    while len(subs) > 1:
        word = ("and", "or")[level % 2]
        pairs = [f"({a} {word} {b})" for a, b in zip(subs[::2], subs[1::2])]
        subs = pairs + (subs[-1:] if len(subs) % 2 else [])
        level += 1
    return f"signal x, y, z\nconst c = 3\nspec G[0,500] {subs[0]}\n"


@pytest.mark.benchmark(group="check")
def test_bench_parse_check_paper(benchmark) -> None:
    checked = benchmark(lambda: check(parse(PAPER, "two_wheeled_robot.stl")))
    assert checked.horizon == 999 and checked.require_fragment().M == 2


@pytest.mark.benchmark(group="check")
def test_bench_parse_check_2000_subformulae(benchmark) -> None:
    text = generated_spec()
    checked = benchmark(lambda: check(parse(text, "generated.stl")))
    frag = checked.require_fragment()
    assert frag.M == M and frag.tau == 4 + 39 + 1 and checked.horizon == 500 + 43
