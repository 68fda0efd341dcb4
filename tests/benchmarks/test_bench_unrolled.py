"""An env step of a spec unrolled into M >= 30 sub-formulae, with and without the default shaping.

Run: ``pytest tests/benchmarks/test_bench_unrolled.py --benchmark-enable``.  Issue 29's targets, in
one run on one machine: with the default ``unmet`` shaping a step of the M = 33 spec costs at most
1.5× the unshaped step, and the unshaped wrapper's overhead (wrapped − bare plant) at most 2× that
of the robot's M = 2 spec.  First the potential evaluated each ϕ_i as a spec of its own (34
evaluator calls per step, 4×) and the tracker rebuilt its and/or gates per reward (M > 16); then
ρ, clipping, the flags' mask and φ's combination were separate passes (1.52–1.62×, 1.77–2.11×).
Now the potential is one min/max/sum program (:mod:`stlc.compile.pull`), and the tracker gathers
te's states from a per-slot table and its flags from a bool table: 1.43–1.44× and 1.46× (AMD EPYC,
2 cores, 2026-12-22, one training trial on the other core).
``extra_info["us_per_step"]`` is the median per agent step; the last test checks the ratios.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import stlc
from stlc.config import TrainConfig
from stlc.env.robot import TwoWheeledRobot
from stlc.env.taud_mdp import TauDMDP
from stlc.training.envs import shaping_of

ROBOT = Path(__file__).resolve().parents[2] / "specs" / "two_wheeled_robot.stl"
UNROLLED = """signal x, y, theta
region1 = 3.75 <= x <= 5 and 3.75 <= y <= 5
region2 = 3.75 <= x <= 5 and 1.25 <= y <= 2.5
blocked = 2 <= x <= 3 and 2 <= y <= 3
spec G[0,300] (F[0,15] (G[0,5] region1 or G[0,5] region2) and G[0,9] not blocked)
"""
DELAYS = dict(d_sc=5, d_ca=5, d_sc_max=5, d_ca_max=5)
STEPS = 200
MEDIANS: dict[str, float] = {}


def _actions() -> list[np.ndarray]:
    rng = np.random.default_rng(0)
    return [rng.uniform(-1, 1, size=2).astype(np.float32) for _ in range(STEPS)]


def _run(benchmark, name: str, env) -> None:
    env.reset(seed=0)
    actions = _actions()

    def loop():
        for a in actions:
            out = env.step(a)
            if len(out) == 5 and (out[2] or out[3]):
                env.reset()
    benchmark(loop)
    stats = getattr(getattr(benchmark, "stats", None), "stats", None)
    if stats is not None:
        MEDIANS[name] = stats.median / STEPS
        benchmark.extra_info["us_per_step"] = MEDIANS[name] * 1e6


class Bare:
    """The plant alone, stepped like the wrapper (reset when the wrapper's episode would end)."""

    def __init__(self) -> None:
        self.plant = TwoWheeledRobot()

    def reset(self, seed=None):
        return self.plant.reset(seed=seed)

    def step(self, a):
        return self.plant.step(a)[:1]


def test_bench_bare_plant(benchmark):
    _run(benchmark, "bare", Bare())


def test_bench_robot_m2_unshaped(benchmark):
    _run(benchmark, "robot", TauDMDP(TwoWheeledRobot(), stlc.load(ROBOT), **DELAYS))


def test_bench_unrolled_unshaped(benchmark):
    spec = stlc.loads(UNROLLED)
    assert spec.M >= 30 and not spec.checked.in_fragment
    _run(benchmark, "unrolled", TauDMDP(TwoWheeledRobot(), spec, **DELAYS))


def test_bench_unrolled_default_shaping(benchmark):
    shaping = shaping_of(TrainConfig())
    assert shaping is not None and shaping.potential == "unmet"
    _run(benchmark, "shaped", TauDMDP(TwoWheeledRobot(), stlc.loads(UNROLLED), shaping=shaping, **DELAYS))


def test_the_ratios_meet_the_issues_targets():
    if len(MEDIANS) < 4:
        pytest.skip("timings need --benchmark-enable (and the four benchmarks above in this run)")
    shaped, unshaped = MEDIANS["shaped"] / MEDIANS["unrolled"], MEDIANS["unrolled"] - MEDIANS["bare"]
    overhead = unshaped / (MEDIANS["robot"] - MEDIANS["bare"])
    print(f"\nper step (µs): bare {MEDIANS['bare'] * 1e6:.1f}, robot M=2 {MEDIANS['robot'] * 1e6:.1f}, "
          f"unrolled M=33 {MEDIANS['unrolled'] * 1e6:.1f}, shaped {MEDIANS['shaped'] * 1e6:.1f}; "
          f"shaped/unshaped {shaped:.2f} (≤ 1.5), overhead M=33/M=2 {overhead:.2f} (≤ 2)")
    assert shaped <= 1.5
    assert overhead <= 2.0
