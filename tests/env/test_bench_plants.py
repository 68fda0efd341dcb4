"""The benchmark's plants (stlc.env.bench_plants): dynamics by hand, seeded starts reproducible,
registered under stlc/ ids, gymnasium's env checker, and what each declares to stlc."""
from __future__ import annotations

import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import stlc
from stlc.env.bench_plants import ContinuousCartPole, DoubleIntegrator, Rover, cartpole_dynamics
from stlc.env.plant_interface import declared_arena, declared_signal_ranges

PLANTS = {"stlc/Rover-v0": Rover, "stlc/DoubleIntegrator-v0": DoubleIntegrator,
          "stlc/ContinuousCartPole-v0": ContinuousCartPole}


def test_rover_moves_by_its_speed_and_stays_on_the_floor() -> None:
    env = Rover()
    env.reset(seed=0)
    env._x = np.array([1.0, 3.9])
    np.testing.assert_allclose(env.step(np.array([0.5, 1.0]))[0], [1.15, 4.0])
    np.testing.assert_allclose(env.step(np.array([-7.0, 0.0]))[0], [0.85, 4.0])   # |u| saturates at 1


def test_double_integrator_by_hand() -> None:
    env = DoubleIntegrator(dt=0.1)
    x0 = env.reset(seed=3)[0]
    assert np.all((x0[:2] >= 11.5) & (x0[:2] <= 13.5)) and np.all(x0[2:] == 0)
    x1 = env.step(np.array([1.0, -2.0]))[0]
    np.testing.assert_allclose(x1, [x0[0], x0[1], 0.1, -0.1])
    x2 = env.step(np.zeros(2))[0]
    np.testing.assert_allclose(x2, [x0[0] + 0.01, x0[1] - 0.01, 0.1, -0.1])


def test_cartpole_is_gymnasiums_cartpole_with_a_continuous_force() -> None:
    """Gymnasium's CartPole-v1 pushed by ±10 N is the same as u = ±1 here, step for step."""
    ours, theirs = ContinuousCartPole(), gymnasium.make("CartPole-v1").unwrapped
    theirs.reset(seed=0)
    x = np.array([0.1, -0.2, 0.05, 0.3])
    ours.reset(seed=0)
    ours._x, theirs.state = x.copy(), x.copy()
    for push in [1, 0, 0, 1, 0, 1, 1, 0]:
        mine = ours.step(np.array([1.0 if push else -1.0]))[0]
        np.testing.assert_allclose(mine, theirs.step(push)[0], rtol=1e-6, atol=1e-6)


def test_cartpole_never_ends_an_episode_itself() -> None:
    env = ContinuousCartPole()
    env.reset(seed=1)
    for _ in range(200):   # the pole falls far past gymnasium's 12°
        _, _, terminated, truncated, _ = env.step(np.ones(1))
        assert not (terminated or truncated)
    assert abs(env._x[2]) > 0.21


@pytest.mark.parametrize("env_id", sorted(PLANTS))
def test_seeded_starts_are_reproducible_and_differ_by_seed(env_id: str) -> None:
    a, b = gymnasium.make(env_id), gymnasium.make(env_id)
    np.testing.assert_array_equal(a.reset(seed=7)[0], b.reset(seed=7)[0])
    assert not np.array_equal(a.reset(seed=7)[0], a.reset(seed=8)[0])


@pytest.mark.parametrize("env_id", sorted(PLANTS))
def test_registered_and_passes_gymnasiums_checker(env_id: str) -> None:
    assert env_id in stlc.ENVS
    env = gymnasium.make(env_id)
    assert type(env.unwrapped) is PLANTS[env_id]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")   # the checker's notes on unbounded boxes
        check_env(env.unwrapped, skip_render_check=True)


@pytest.mark.parametrize("cls", sorted(PLANTS.values(), key=lambda c: c.__name__))
def test_reset_options_are_refused_not_ignored(cls: type) -> None:
    with pytest.raises(ValueError, match="no reset options"):
        cls().reset(seed=0, options={"state": [0, 0]})


def test_what_the_plants_declare() -> None:
    assert declared_arena(Rover) == (0.0, 4.0, 0.0, 4.0)
    assert declared_arena(DoubleIntegrator) == (10.0, 15.0, 10.0, 15.0)
    assert declared_signal_ranges(ContinuousCartPole)[2] == [-0.4, 0.4]
    assert not np.isfinite(DoubleIntegrator().observation_space.high).any()   # scaled from the spec


def test_cartpole_dynamics_by_hand() -> None:
    """At rest and upright, 10 N accelerates the cart by F/(M+m)·(1 + …) and tips the pole back."""
    x = cartpole_dynamics(np.zeros(4), 10.0, dt=1.0)
    temp = 10.0 / 1.1
    alpha = -temp / (0.5 * (4 / 3 - 0.1 / 1.1))
    np.testing.assert_allclose(x, [0.0, temp - 0.05 * alpha / 1.1, 0.0, alpha])


def test_the_modules_examples_run() -> None:
    import doctest

    import stlc.env.bench_plants as module

    result = doctest.testmod(module)
    assert result.attempted > 0 and result.failed == 0
