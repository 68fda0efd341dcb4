"""The paper's robot, Eq. (example): dynamics by hand, noise and initial states, registration,
and the batched plant equal to single robots seeded alike."""
from __future__ import annotations

import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import stlc.env
from stlc.env.robot import DT, INIT_HIGH, INIT_LOW, NOISE_CHUNK, TwoWheeledRobot, TwoWheeledRobotBatch, robot_dynamics


def test_dynamics_by_hand():
    x = np.array([1.0, 2.0, np.pi / 3])
    out = robot_dynamics(x, np.array([0.5, -1.0]), np.array([0.01, 0.02, 0.03]))
    expected = [1 + 0.1 * 0.5 * 0.5 + 0.01, 2 + 0.1 * 0.5 * np.sqrt(3) / 2 + 0.02, np.pi / 3 - 0.1 + 0.03]
    np.testing.assert_allclose(out, expected, rtol=1e-15)


def test_inputs_saturate_at_the_action_bounds():
    x = np.zeros(3)
    np.testing.assert_array_equal(robot_dynamics(x, np.array([5.0, -9.0]), np.zeros(3)), [DT, 0, -DT])


def test_heading_wraps_only_when_asked():
    x, u, w = np.array([0, 0, np.pi - 0.05]), np.array([0.0, 1.0]), np.zeros(3)
    assert robot_dynamics(x, u, w)[2] == pytest.approx(np.pi + 0.05)
    assert robot_dynamics(x, u, w, wrap_angle=True)[2] == pytest.approx(-np.pi + 0.05)


def test_initial_states_fill_the_papers_region():
    plant = TwoWheeledRobotBatch(4000)
    x0 = plant.reset(seed=0)
    assert np.all(x0 >= INIT_LOW) and np.all(x0 <= INIT_HIGH)
    np.testing.assert_allclose(x0.mean(axis=0), (INIT_LOW + INIT_HIGH) / 2, atol=0.05)
    np.testing.assert_allclose(x0.min(axis=0), INIT_LOW, atol=0.01)
    np.testing.assert_allclose(x0.max(axis=0), INIT_HIGH, atol=0.01)


def test_noise_is_0_01_standard_normal():
    plant = TwoWheeledRobotBatch(500)
    x = plant.reset(seed=1)
    steps = np.stack([x] + [plant.step(np.zeros((500, 2))) for _ in range(40)])
    w = np.diff(steps, axis=0).reshape(-1, 3)
    np.testing.assert_allclose(w.std(axis=0), 0.01, rtol=0.03)
    np.testing.assert_allclose(w.mean(axis=0), 0.0, atol=3e-4)


def test_registered_and_makeable():
    env = gymnasium.make(stlc.env.ROBOT_ID)
    assert isinstance(env.unwrapped, TwoWheeledRobot)
    assert env.action_space.low.tolist() == [-1, -1] and env.action_space.high.tolist() == [1, 1]
    x, _ = env.reset(seed=0)
    assert x.shape == (3,)


def test_importing_stlc_stays_light():
    import subprocess
    import sys
    code = "import sys, stlc; assert 'gymnasium' not in sys.modules and 'torch' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_check_env_on_the_robot():
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*infinity.*")
        check_env(TwoWheeledRobot(), skip_render_check=True)


def test_options_state_pins_the_initial_state():
    env = TwoWheeledRobot()
    x, _ = env.reset(seed=0, options={"state": [4.0, 4.0, 0.0]})
    np.testing.assert_array_equal(x, [4.0, 4.0, 0.0])


@pytest.mark.parametrize("wrap_angle", [False, True])
def test_batch_robot_i_equals_single_robot_seeded_seed_plus_i(wrap_angle):
    n, steps = 5, NOISE_CHUNK + 40                      # crosses a noise refill
    batch = TwoWheeledRobotBatch(n, wrap_angle=wrap_angle)
    singles = [TwoWheeledRobot(wrap_angle=wrap_angle) for _ in range(n)]
    rng = np.random.default_rng(0)
    for episode in range(2):
        seed = 100 if episode == 0 else None
        xb = batch.reset(seed=seed)
        xs = np.stack([env.reset(seed=None if seed is None else seed + i)[0] for i, env in enumerate(singles)])
        np.testing.assert_array_equal(xb, xs)
        for _ in range(steps):
            u = rng.uniform(-1, 1, size=(n, 2))
            xb = batch.step(u)
            xs = np.stack([env.step(u[i])[0] for i, env in enumerate(singles)])
            np.testing.assert_allclose(xb, xs, rtol=1e-13, atol=1e-13)


def test_batch_seed_list_and_length_check():
    batch = TwoWheeledRobotBatch(3)
    a = batch.reset(seed=[7, 8, 9])
    b = batch.reset(seed=7)
    np.testing.assert_array_equal(a, b)
    with pytest.raises(ValueError, match="num_envs = 3 entries, got 2"):
        batch.reset(seed=[1, 2])
