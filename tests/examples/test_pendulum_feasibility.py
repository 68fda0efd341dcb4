"""The by-hand check behind beyond.toml's Pendulum task: predicting through the pending inputs
balances it under d_sc = 3, d_ca = 4; acting on the delayed measurement does not."""
from __future__ import annotations

import numpy as np
import pytest

import stlc
from tests.examples.example_scripts import load_example

check = load_example("examples/paper_section5/pendulum_feasibility.py")


def test_the_predictor_s_model_is_the_plant_s_own_step() -> None:
    import gymnasium as gym

    env = gym.make("Pendulum-v1")
    env.reset(seed=3)
    rng = np.random.default_rng(0)
    for torque in rng.uniform(-3, 3, size=20):
        theta, speed = env.unwrapped.state
        env.step(np.array([torque], dtype=np.float32))
        assert np.allclose(check.model_step(theta, speed, np.float32(torque)), env.unwrapped.state)


@pytest.mark.parametrize("law, satisfied", [("predicted", True), ("delayed", False)])
def test_only_the_predicting_law_keeps_the_spec(law: str, satisfied: bool) -> None:
    spec = stlc.load(check.SPEC)
    traces = np.stack([check.episode(seed, (10.0, 2.0), law) for seed in range(4)])
    assert spec.satisfied(traces).tolist() == [satisfied] * 4
