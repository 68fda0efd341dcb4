"""Throughput of the compiled evaluators on the paper's spec (issue 3, item 6).

    pytest tests/benchmarks/test_bench_compile.py --benchmark-enable --benchmark-columns=median,iqr,rounds

Robustness at t = 0 for B ∈ {1, 64, 1024} traces of 1,000 steps × 3 signals: numpy
float64/float32 and torch float32/float64 on CPU, both on one core (the library leaves
``torch.set_num_threads`` to the user; these benchmarks set 1 thread, as numpy uses,
since OpenMP threads fighting other processes for a shared core can be 50x slower).  Also ``flags`` and
``reward`` on B = 100 windows of τ = 100, and ``FlagTracker.update`` per step for N streams.
Each benchmark stores ``traces_per_s`` (or ``us_per_call``) in ``extra_info``.  The
naive per-sample baseline and the ×1,000 ratio live in ``test_bench_compile_baseline.py``.
Target: ≥ 50,000 traces/s for numpy at B = 1024 on one core.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

SPEC = Path(__file__).resolve().parents[2] / "specs" / "two_wheeled_robot.stl"
STEPS = 1000


@pytest.fixture(scope="module", autouse=True)
def one_torch_thread():
    try:
        import torch
    except ImportError:
        yield
        return
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


@pytest.fixture(scope="module")
def spec():
    from stlc.compile.api import load

    return load(SPEC)


def robot_traces(batch: int, steps: int = STEPS) -> np.ndarray:
    """Random walks through the work space, heading free: (batch, steps, 3) float64."""
    rng = np.random.default_rng(batch)
    start = rng.uniform([1.0, 1.0, -3.0], [4.0, 4.0, 3.0], size=(batch, 1, 3))
    return np.clip(start + np.cumsum(rng.normal(0.0, 0.15, (batch, steps, 3)), axis=1), -1.0, 6.0)


def _record(benchmark, batch: int) -> None:
    stats = getattr(benchmark, "stats", None)
    if stats is not None and getattr(stats, "stats", None) is not None and stats.stats.median:
        benchmark.extra_info["traces_per_s"] = round(batch / stats.stats.median)


@pytest.mark.parametrize("dtype", ["float64", "float32"])
@pytest.mark.parametrize("batch", [1, 64, 1024])
def test_numpy_robustness(benchmark, spec, batch, dtype):
    benchmark.group = f"robustness B={batch}"
    x = robot_traces(batch).astype(dtype)
    rho = benchmark(spec.robustness, x)
    assert rho.shape == (batch,) and rho.dtype == np.dtype(dtype)
    _record(benchmark, batch)


@pytest.mark.parametrize("dtype", ["float32", "float64"])
@pytest.mark.parametrize("batch", [1, 64, 1024])
def test_torch_robustness(benchmark, spec, batch, dtype):
    torch = pytest.importorskip("torch")
    benchmark.group = f"robustness B={batch}"
    x = torch.from_numpy(robot_traces(batch)).to(getattr(torch, dtype))
    rho = benchmark(spec.robustness, x)
    assert rho.shape == (batch,) and rho.dtype == x.dtype
    _record(benchmark, batch)


def test_numpy_satisfied(benchmark, spec):
    benchmark.group = "robustness B=1024"
    x = robot_traces(1024)
    assert benchmark(spec.satisfied, x).dtype == np.bool_
    _record(benchmark, 1024)


def test_torch_robustness_backward(benchmark, spec):
    """Forward + backward (float32, B = 64): the cost of differentiating ρ."""
    torch = pytest.importorskip("torch")
    benchmark.group = "robustness B=64"
    x = torch.from_numpy(robot_traces(64)).float().requires_grad_()

    def step() -> None:
        x.grad = None
        spec.robustness(x).sum().backward()

    benchmark(step)
    _record(benchmark, 64)


@pytest.mark.parametrize("what", ["flags", "reward"])
def test_windows(benchmark, spec, what):
    benchmark.group = "windows B=100, tau=100"
    w = robot_traces(100, spec.tau)
    out = benchmark(getattr(spec, what), w)
    assert out.shape[0] == 100
    _record(benchmark, 100)


@pytest.mark.parametrize("n", [1, 10, 100])
def test_tracker_update(benchmark, spec, n):
    benchmark.group = "FlagTracker.update per step"
    stream = robot_traces(n, 64)
    tracker = spec.flag_tracker(n)
    tracker.reset(stream[:, 0])
    out = np.empty((n, spec.M))
    states = [np.ascontiguousarray(stream[:, k]) for k in range(64)]
    it = iter(range(10**12))

    def step() -> None:
        tracker.update(states[next(it) % 64], out=out)

    benchmark(step)
    stats = getattr(benchmark, "stats", None)
    if stats is not None and getattr(stats, "stats", None) is not None:
        benchmark.extra_info["us_per_call"] = round(stats.stats.median * 1e6, 2)


@pytest.mark.parametrize("n", [1, 100])
def test_tracker_reward(benchmark, spec, n):
    benchmark.group = "FlagTracker.update per step"
    tracker = spec.flag_tracker(n)
    tracker.reset(robot_traces(n, 1)[:, 0])
    benchmark(tracker.reward, 100.0)
