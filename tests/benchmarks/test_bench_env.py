"""Env-steps/s of the τd-MDP on the paper's robot (preprocess on, d = 10), against a naive wrapper.

Run: ``pytest tests/benchmarks/test_bench_env.py --benchmark-enable``.  Each round is ``STEPS``
agent steps; ``extra_info["us_per_env_step"]`` divides the median by STEPS·N.  Overhead =
wrapped − bare plant (same N, same run).  The naive wrapper rebuilds ẑ from the whole window
every step (``spec.flags(window)``, ``spec.reward(window)``), as a direct reading of
Algorithm 1 would; the real one updates flags in O(M) and keeps rings, not shifted windows.
Target (issue 4): wrapper overhead < 20 µs per env-step in batched mode.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import stlc
from stlc.env.robot import TwoWheeledRobot, TwoWheeledRobotBatch
from stlc.env.taud_mdp import TauDMDP
from stlc.env.vector import TauDMDPVectorEnv

SPEC = Path(__file__).resolve().parents[2] / "specs" / "two_wheeled_robot.stl"
DELAYS = dict(d_sc=5, d_ca=5, d_sc_max=5, d_ca_max=5)
STEPS = 200


@pytest.fixture(scope="module")
def spec():
    return stlc.load(str(SPEC))


class NaiveVector:
    """The τd-MDP the obvious way: shift the window and a^d each step, rescan the window for ẑ and R_z."""

    def __init__(self, plant: TwoWheeledRobotBatch, spec, beta: float = 100.0) -> None:
        self.plant, self.spec, self.beta = plant, spec, beta
        self.n, self.T, self.tau, self.d = plant.num_envs, spec.horizon, spec.tau, 10
        self.delay = DELAYS["d_sc"] + DELAYS["d_ca"]

    def reset(self, seed=None):
        x0 = self.plant.reset(seed=seed)
        self.window = np.repeat(x0[:, None, :], self.tau, axis=1)
        self.acts = np.zeros((self.n, self.d, 2))
        self.k = 0
        return self._obs()

    def _obs(self):
        return np.concatenate([self.window[:, -1], self.spec.flags(self.window),
                               self.acts.reshape(self.n, -1)], axis=1).astype(np.float32)

    def step(self, actions):
        if self.k == self.T:
            return self.reset(), None
        u = self.acts[:, self.d - self.delay] if self.delay else actions   # a_{k−D}, before the shift
        self.acts = np.roll(self.acts, -1, axis=1)
        self.acts[:, -1] = actions
        x = self.plant.step(u)
        self.window = np.concatenate([self.window[:, 1:], x[:, None]], axis=1)
        self.k += 1
        return self._obs(), self.spec.reward(self.window, self.beta)


def _record(benchmark, n: int) -> None:
    benchmark.extra_info["num_envs"] = n
    stats = getattr(benchmark, "stats", None)
    if stats is not None and getattr(stats, "stats", None) is not None:
        benchmark.extra_info["us_per_env_step"] = stats.stats.median * 1e6 / (STEPS * n)


def _loop(step, actions):
    def run():
        for a in actions:
            step(a)
    return run


def _actions(n: int | None) -> list[np.ndarray]:
    rng = np.random.default_rng(0)
    shape = (2,) if n is None else (n, 2)
    return [rng.uniform(-1, 1, size=shape).astype(np.float32) for _ in range(STEPS)]


# --------------------------------------------------------------------------- single env
def test_bench_single_bare_plant(benchmark):
    env = TwoWheeledRobot()
    env.reset(seed=0)
    benchmark(_loop(env.step, _actions(None)))
    _record(benchmark, 1)


def test_bench_single_wrapped(benchmark, spec):
    env = TauDMDP(TwoWheeledRobot(), spec, **DELAYS)
    env.reset(seed=0)

    def step(a):
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
    benchmark(_loop(step, _actions(None)))
    _record(benchmark, 1)


def test_bench_single_naive(benchmark, spec):
    env = NaiveVector(TwoWheeledRobotBatch(1), spec)
    env.reset(seed=0)
    benchmark(_loop(lambda a: env.step(a[None]), _actions(None)))
    _record(benchmark, 1)


# --------------------------------------------------------------------------- batched
@pytest.mark.parametrize("n", [16, 100])
def test_bench_batch_bare_plant(benchmark, n):
    plant = TwoWheeledRobotBatch(n)
    plant.reset(seed=0)
    benchmark(_loop(plant.step, _actions(n)))
    _record(benchmark, n)


@pytest.mark.parametrize("n", [16, 100])
def test_bench_batch_wrapped(benchmark, spec, n):
    env = TauDMDPVectorEnv(TwoWheeledRobotBatch(n), spec, **DELAYS)   # NEXT_STEP autoreset, copy=True
    env.reset(seed=0)
    benchmark(_loop(env.step, _actions(n)))
    _record(benchmark, n)


@pytest.mark.parametrize("n", [16, 100])
def test_bench_batch_naive(benchmark, spec, n):
    env = NaiveVector(TwoWheeledRobotBatch(n), spec)
    env.reset(seed=0)
    benchmark(_loop(env.step, _actions(n)))
    _record(benchmark, n)


def test_naive_wrapper_agrees_with_the_real_one(spec):
    """The baseline must compute the same thing, or the comparison means nothing."""
    n = 3
    real = TauDMDPVectorEnv(TwoWheeledRobotBatch(n), spec, **DELAYS)
    naive = NaiveVector(TwoWheeledRobotBatch(n), spec)
    np.testing.assert_allclose(real.reset(seed=1)[0], naive.reset(seed=1), rtol=1e-6)
    for a in _actions(n)[:120]:
        obs, rew, *_ = real.step(a)
        obs_naive, rew_naive = naive.step(a)
        np.testing.assert_allclose(obs, obs_naive, rtol=1e-6, atol=1e-6)
        np.testing.assert_array_equal(rew, rew_naive)
