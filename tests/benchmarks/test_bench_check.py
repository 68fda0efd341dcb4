"""Parse + check speed: the paper's spec, and a generated spec with 2,000 sub-formulae.

Run with ``pytest tests/benchmarks/test_bench_check.py --benchmark-enable``; the specs
come from ``bench_specs.py`` (this one adds an unused constant for the checker to resolve).
"""
from __future__ import annotations

import pytest

from stlc.check.checker import check
from stlc.syntax.parser import parse

from bench_specs import PAPER, M, generated_spec

CONSTANTS = "const c = 3\n"


@pytest.mark.benchmark(group="check")
def test_bench_parse_check_paper(benchmark) -> None:
    checked = benchmark(lambda: check(parse(PAPER, "two_wheeled_robot.stl")))
    assert checked.horizon == 999 and checked.require_fragment().M == 2


@pytest.mark.benchmark(group="check")
def test_bench_parse_check_2000_subformulae(benchmark) -> None:
    text = generated_spec(declarations=CONSTANTS)
    checked = benchmark(lambda: check(parse(text, "generated.stl")))
    frag = checked.require_fragment()
    assert frag.M == M and frag.tau == 4 + 39 + 1 and checked.horizon == 500 + 43
