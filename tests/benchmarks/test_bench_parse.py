"""Parse speed alone: the paper's spec, and a generated spec with 2,000 sub-formulae.

Run with ``pytest tests/benchmarks/test_bench_parse.py --benchmark-enable``.  The big
spec groups its sub-formulae as a balanced ``and``/``or`` tree in parentheses: the
parser caps nesting at 200 levels, and a flat 2,000-term chain is 2,000 deep.
(Parse + check lives in ``test_bench_check.py``.)
"""
from __future__ import annotations

from pathlib import Path

import pytest

from stlc.syntax.ast import SpecDecl
from stlc.syntax.parser import parse
from stlc.syntax.walk import iter_nodes

PAPER = (Path(__file__).parents[2] / "specs" / "two_wheeled_robot.stl").read_text(encoding="utf-8")
M = 2_000


def generated_spec(m: int = M) -> str:
    """``G[0,500] ((φ_1 and φ_2) or ...)`` with ``m`` sub-formulae G/F[a,b] over 3 signals."""
    subs = [f"{'GF'[k % 2]}[{k % 5},{k % 5 + k % 40}] "
            f"(x <= {k % 7} and y >= -{k % 3}.5 or not abs(z - {k % 11}) < 0.25)"
            for k in range(m)]
    level = 0
    while len(subs) > 1:
        word = ("and", "or")[level % 2]
        pairs = [f"({a} {word} {b})" for a, b in zip(subs[::2], subs[1::2], strict=False)]
        subs = pairs + (subs[-1:] if len(subs) % 2 else [])
        level += 1
    return f"signal x, y, z\nspec G[0,500] {subs[0]}\n"


@pytest.mark.benchmark(group="parse")
def test_bench_parse_paper(benchmark) -> None:
    module = benchmark(parse, PAPER, "two_wheeled_robot.stl")
    assert len(module.statements) == 6


@pytest.mark.benchmark(group="parse")
def test_bench_parse_2000_subformulae(benchmark) -> None:
    text = generated_spec()
    module = benchmark.pedantic(parse, (text, "generated.stl"), rounds=5, iterations=1)
    spec = module.statements[-1]
    assert isinstance(spec, SpecDecl)
    temporal = [n for n in iter_nodes(spec.body) if type(n).__name__ in ("Always", "Eventually")]
    assert len(temporal) == M + 1
