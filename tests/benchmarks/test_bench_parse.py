"""Parse speed alone: the paper's spec, and a generated spec with 2,000 sub-formulae.

Run with ``pytest tests/benchmarks/test_bench_parse.py --benchmark-enable``; the specs
come from ``bench_specs.py`` (parse + check lives in ``test_bench_check.py``).
"""
from __future__ import annotations

import pytest

from stlc.syntax.ast import SpecDecl
from stlc.syntax.parser import parse
from stlc.syntax.walk import iter_nodes

from bench_specs import PAPER, M, generated_spec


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
