"""Baseline: the naive per-sample reference against the compiled numpy evaluator, same run.

The baseline is ``tests/reference/semantics.py`` itself: a pure-Python recursion, one time
step at a time, as rtamt-style monitors evaluate.  Issue 3 asks the compiled evaluator
for at least 1,000× its per-trace speed on the paper's spec (traces of 1,000 steps).

    pytest tests/benchmarks/test_bench_compile_baseline.py --benchmark-enable -s

prints the medians and the ratio; without ``--benchmark-enable`` every benchmark runs once
(a smoke test) and the ratio is still measured and checked.
"""
from __future__ import annotations

import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests/ → `reference`

from reference import semantics as ref

SPEC = Path(__file__).resolve().parents[2] / "specs" / "two_wheeled_robot.stl"
STEPS = 1000
SIZES = (1, 4)
TARGET = 1000.0                     # issue 3: ≥ 1,000× a pure-Python per-sample evaluator
_REFERENCE_SECONDS: dict[int, list[float]] = {}
_REFERENCE_VALUES: dict[int, list[float]] = {}


@pytest.fixture(scope="module")
def compiled():
    api = pytest.importorskip("stlc.compile.api")
    spec = api.load(SPEC)
    assert spec.horizon == 999 and spec.signals == ("x", "y", "theta")
    return spec


def robot_traces(batch: int) -> np.ndarray:
    """Random walks through the work space [0, 5]², heading free: (batch, 1000, 3)."""
    rng = np.random.default_rng(batch)
    steps = rng.normal(0.0, 0.15, size=(batch, STEPS, 3))
    start = rng.uniform([1.0, 1.0, -3.0], [4.0, 4.0, 3.0], size=(batch, 1, 3))
    return np.clip(start + np.cumsum(steps, axis=1), -1.0, 6.0)


def reference_rho(formula, x: np.ndarray) -> list[float]:
    """The baseline: ρ(x_{0:T}, Φ) per trace, by the per-time-step recursion (timed)."""
    lists = x.tolist()
    start = time.perf_counter()
    values = [ref.rho(formula, trace, 0) for trace in lists]
    _REFERENCE_SECONDS.setdefault(len(lists), []).append(time.perf_counter() - start)
    _REFERENCE_VALUES[len(lists)] = values
    return values


def median_seconds(fn: Callable[[], object], repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


@pytest.mark.parametrize("batch", SIZES)
def test_reference_baseline(benchmark, compiled, batch):
    benchmark.group = f"paper spec, B={batch}, T={STEPS}"
    x = robot_traces(batch)
    values = benchmark.pedantic(reference_rho, args=(compiled.checked.formula, x),
                                rounds=3 if batch == 1 else 1, iterations=1)
    assert len(values) == batch and all(np.isfinite(values))


def backend_input(backend: str, x: np.ndarray):
    if backend == "numpy":
        return x
    torch = pytest.importorskip("torch")
    return torch.from_numpy(x)                               # float64, CPU


@pytest.mark.parametrize("backend", ["numpy", "torch-float64"])
@pytest.mark.parametrize("batch", SIZES)
def test_compiled(benchmark, compiled, batch, backend):
    benchmark.group = f"paper spec, B={batch}, T={STEPS}"
    x = robot_traces(batch)
    got = benchmark(compiled.robustness, backend_input(backend, x))
    if batch not in _REFERENCE_VALUES:
        reference_rho(compiled.checked.formula, x)
    got = got.numpy() if hasattr(got, "numpy") else got
    np.testing.assert_allclose(got, _REFERENCE_VALUES[batch], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("backend", ["numpy", "torch-float64"])
@pytest.mark.parametrize("batch", SIZES)
def test_same_run_speedup(compiled, batch, backend):
    """Per-trace speed of a compiled backend over the reference, both timed in this run."""
    x = robot_traces(batch)
    if batch not in _REFERENCE_SECONDS:
        reference_rho(compiled.checked.formula, x)
    baseline = statistics.median(_REFERENCE_SECONDS[batch])
    data = backend_input(backend, x)
    compiled.robustness(data)                                # warm-up
    fast = median_seconds(lambda: compiled.robustness(data), repeat=200)
    ratio = baseline / fast
    print(f"\npaper spec B={batch} T={STEPS} {backend}: reference {baseline / batch * 1e3:.0f} ms/trace "
          f"(median of {len(_REFERENCE_SECONDS[batch])}), compiled {fast * 1e6:.1f} µs/call "
          f"= {batch / fast:,.0f} traces/s, ratio {ratio:,.0f}x")
    assert ratio >= TARGET, f"compiled {backend} is only {ratio:.0f}x the reference (target {TARGET:.0f}x)"
