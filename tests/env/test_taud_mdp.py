"""The wrapper against the compiled spec on recorded trajectories, episode bookkeeping, seeding,
and gymnasium's own checker."""
from __future__ import annotations

import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import stlc
from stlc.env.robot import TwoWheeledRobot
from stlc.env.taud_mdp import TauDMDP
from stlc.errors import TraceError
from tests.short_spec import REACHABLE_ROBOT, ROBOT_SPEC, ROOT

from plants import Integrator, RecordStates, window


def rollout(env, seed, steps=None, policy=None):
    rng = np.random.default_rng(seed)
    obs, info = env.reset(seed=seed)
    out = {"obs": [obs], "rewards": [], "infos": [info], "ends": []}
    k = 0
    while steps is None or k < steps:
        a = policy(k, obs) if policy else rng.uniform(-1, 1, size=env.action_space.shape)
        obs, r, term, trunc, info = env.step(a)
        out["obs"].append(obs)
        out["rewards"].append(r)
        out["infos"].append(info)
        out["ends"].append((term, trunc))
        k += 1
        if term or trunc:
            break
    return out


def toward(k, obs):
    """Full speed ahead on a slowly swinging heading: a deterministic policy that travels far."""
    return np.array([1.0, np.sin(k / 7.0)], dtype=np.float32)


@pytest.mark.parametrize("preprocess", [True, False])
def test_reward_and_flags_equal_the_compiled_spec_on_the_recorded_window(small_robot_spec, preprocess):
    spec = small_robot_spec
    rec = RecordStates(TwoWheeledRobot())
    env = TauDMDP(rec, spec, d_sc=(0, 2), d_ca=(0, 3), d_sc_max=2, d_ca_max=3, preprocess=preprocess,
                  beta=3.0)
    tau = spec.tau
    for seed in range(3):
        run = rollout(env, seed, policy=toward if seed else None)
        assert len(run["rewards"]) == spec.horizon
        for k, r in enumerate(run["rewards"]):
            w = window(rec.states, k + 1, tau)[None]
            assert r == float(spec.reward(w, beta=3.0)[0])
            obs = run["obs"][k + 1]
            if preprocess:
                np.testing.assert_allclose(obs[3:3 + len(spec.subformulas)], spec.flags(w)[0], atol=1e-7)
                np.testing.assert_allclose(obs[:3], rec.states[k + 1], rtol=1e-6)
            else:
                np.testing.assert_allclose(obs[:tau * 3], w[0].ravel(), rtol=1e-6, atol=1e-6)


def test_is_success_and_robustness_equal_the_compiled_spec_on_the_trajectory(reachable_spec):
    rec = RecordStates(TwoWheeledRobot())
    env = TauDMDP(rec, reachable_spec, d_sc=(0, 1), d_ca=(0, 1), d_sc_max=1, d_ca_max=1)
    outcomes = set()
    for seed in range(12):
        run = rollout(env, seed, policy=toward if seed % 2 else None)
        final = run["infos"][-1]
        traj = np.array(rec.states)
        assert traj.shape == (reachable_spec.horizon + 1, 3)
        assert final["is_success"] == bool(reachable_spec.satisfied(traj))
        assert final["robustness"] == pytest.approx(float(reachable_spec.robustness(traj)), abs=1e-12)
        outcomes.add(final["is_success"])
    assert outcomes == {True, False}, "the test should see both outcomes"



def test_trajectory_is_a_copy_of_the_true_plant_states_so_far(reachable_spec):
    rec = RecordStates(TwoWheeledRobot())
    env = TauDMDP(rec, reachable_spec, d_sc=1, d_ca=1, d_sc_max=1, d_ca_max=1)
    assert env.trajectory.shape == (0, 3)                      # nothing recorded before a reset
    rollout(env, 0, steps=5)
    np.testing.assert_array_equal(env.trajectory, np.array(rec.states))
    env.trajectory[:] = np.nan                                  # a copy: the record is untouched
    run = rollout(env, 1)
    np.testing.assert_array_equal(env.trajectory, np.array(rec.states))
    assert run["infos"][-1]["robustness"] == float(reachable_spec.robustness(env.trajectory))

def test_episode_is_T_steps_then_truncated(small_robot_spec):
    env = TauDMDP(TwoWheeledRobot(), small_robot_spec, 1, 1, 1, 1)
    run = rollout(env, 0)
    T = small_robot_spec.horizon
    assert len(run["ends"]) == T
    assert run["ends"][:-1] == [(False, False)] * (T - 1) and run["ends"][-1] == (False, True)
    assert "robustness" not in run["infos"][-2] and "robustness" in run["infos"][-1]
    with pytest.raises(gymnasium.error.ResetNeeded):
        env.step(np.zeros(2))


def test_inner_env_ending_early_ends_the_episode(integrator_spec):
    env = TauDMDP(Integrator(end_after=4), integrator_spec, 0, 0, 0, 0)
    run = rollout(env, 0, policy=lambda k, o: np.ones(1))
    assert len(run["ends"]) == 4 and run["ends"][-1] == (True, False)
    assert np.isnan(run["infos"][-1]["robustness"]) and run["infos"][-1]["is_success"] is False


def test_rewards_g_type_values(integrator_spec):
    env = TauDMDP(Integrator(), integrator_spec, 0, 0, 0, 0, beta=2.0)
    run = rollout(env, 0, policy=lambda k, o: np.ones(1))
    assert set(run["rewards"]) <= {-1.0, -np.exp(-2.0)}
    assert run["rewards"][-1] == pytest.approx(-np.exp(-2.0))     # x reaches 5 and stays above


def test_nan_plant_state_names_the_step(integrator_spec):
    env = TauDMDP(Integrator(poison_at=3), integrator_spec, 0, 0, 0, 0)
    env.reset(seed=0)
    env.step(np.ones(1))
    env.step(np.ones(1))
    with pytest.raises(TraceError, match=r"not finite at time step t = 3: signal 'x' = nan"):
        env.step(np.ones(1))


def test_nan_action_is_refused(integrator_spec):
    env = TauDMDP(Integrator(), integrator_spec, 0, 0, 0, 0)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action at step k = 0 is not finite"):
        env.step(np.array([np.nan]))


@pytest.mark.parametrize("delay_model", [None, "step"])
def test_same_seed_same_episode_delays_included(small_robot_spec, delay_model):
    def make():
        return TauDMDP(gymnasium.make("stlc/TwoWheeledRobot-v0"), small_robot_spec, (0, 2), (0, 3), 2, 3,
                       delay_model=delay_model)
    a, b = rollout(make(), 11), rollout(make(), 11)
    c = rollout(make(), 12)
    for key in ("obs", "rewards"):
        np.testing.assert_array_equal(np.array(a[key]), np.array(b[key]))
    assert a["infos"] == b["infos"]
    assert not np.array_equal(np.array(a["obs"]), np.array(c["obs"]))


def test_delays_vary_between_episodes_and_reseeding_repeats_them(small_robot_spec):
    env = TauDMDP(TwoWheeledRobot(), small_robot_spec, (0, 2), (0, 3), 2, 3)
    first = [env.reset(seed=5)[1]] + [env.reset()[1] for _ in range(15)]
    again = [env.reset(seed=5)[1]] + [env.reset()[1] for _ in range(15)]
    assert first == again
    assert len({(i["d_sc"], i["d_ca"]) for i in first}) > 3


def test_wrapping_does_not_change_the_plants_noise_stream(small_robot_spec):
    rec = RecordStates(TwoWheeledRobot())
    env = TauDMDP(rec, small_robot_spec, (0, 2), (0, 3), 2, 3)
    rollout(env, 9, policy=lambda k, o: np.zeros(2))
    bare = TwoWheeledRobot()
    xs = [bare.reset(seed=9)[0]] + [bare.step(np.zeros(2))[0] for _ in range(small_robot_spec.horizon)]
    np.testing.assert_array_equal(np.array(xs), np.array(rec.states))


def test_spec_as_path_text_or_compiled(small_robot_spec):
    for spec in (str(ROBOT_SPEC), ROBOT_SPEC, REACHABLE_ROBOT, stlc.loads(REACHABLE_ROBOT)):
        env = TauDMDP(TwoWheeledRobot(), spec, 0, 0, 0, 0)
        assert env.reset(seed=0)[0].shape == env.observation_space.shape


def check_quietly(env):
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*infinity.*")
        warnings.filterwarnings("ignore", message=".*different from the unwrapped.*")
        check_env(env, skip_render_check=True)


@pytest.mark.parametrize("preprocess", [True, False])
def test_check_env_on_the_wrapped_robot(robot_spec, preprocess):
    env = TauDMDP(gymnasium.make("stlc/TwoWheeledRobot-v0"), robot_spec, (0, 5), (0, 5), 5, 5,
                  preprocess=preprocess)
    check_quietly(env)


def test_check_env_with_per_step_delays(small_robot_spec):
    check_quietly(TauDMDP(TwoWheeledRobot(), small_robot_spec, (0, 2), (0, 3), 2, 3, delay_model="step"))


def pendulum_spec_path():
    found = sorted((ROOT / "specs").glob("pendulum*.stl"))
    assert found, "specs/pendulum*.stl is missing"
    return found[0]


def test_check_env_on_wrapped_pendulum():
    spec = stlc.load(str(pendulum_spec_path()))
    assert spec.signals == ("cos_th", "sin_th", "thdot") and spec.horizon < 200
    env = TauDMDP(gymnasium.make("Pendulum-v1"), spec, (0, 1), (0, 2), 1, 2)
    check_quietly(env)
    run = rollout(env, 0)
    assert len(run["rewards"]) == spec.horizon and run["ends"][-1] == (False, True)
    assert isinstance(run["infos"][-1]["is_success"], bool)
