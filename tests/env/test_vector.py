"""The lock-step vector env equals N single τd-MDPs in gymnasium's SyncVectorEnv, autoreset included."""
from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

from stlc.env.robot import TwoWheeledRobot, TwoWheeledRobotBatch
from stlc.env.taud_mdp import TauDMDP
from stlc.env.vector import TauDMDPVectorEnv

N = 4
ARGS = ((0, 2), (0, 3), 2, 3)


def assert_same(a, b, path="info"):
    if isinstance(a, dict):
        assert set(a) == set(b), f"{path}: keys {sorted(a)} != {sorted(b)}"
        for key in a:
            assert_same(a[key], b[key], f"{path}[{key!r}]")
    elif isinstance(a, np.ndarray) and a.dtype == object:
        assert b.dtype == object and a.shape == b.shape, path
        for x, y in zip(a, b):
            assert_same(x, y, path)
    else:
        a, b = np.asarray(a), np.asarray(b)
        assert a.dtype == b.dtype, f"{path}: dtype {a.dtype} != {b.dtype}"
        np.testing.assert_allclose(a, b, rtol=1e-6, atol=1e-6, err_msg=path)


def pair(spec, mode, **kw):
    vec = TauDMDPVectorEnv(TwoWheeledRobotBatch(N), spec, *ARGS, autoreset_mode=mode, **kw)
    ref = SyncVectorEnv([lambda: TauDMDP(TwoWheeledRobot(), spec, *ARGS, **kw) for _ in range(N)],
                        autoreset_mode=mode)
    return vec, ref


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
@pytest.mark.parametrize("kw", [dict(), dict(delay_model="step"), dict(preprocess=False, past_actions=False)])
def test_vector_env_equals_n_single_envs_in_lock_step(small_robot_spec, mode, kw):
    vec, ref = pair(small_robot_spec, mode, **kw)
    assert vec.metadata["autoreset_mode"] == mode
    assert vec.single_observation_space == ref.single_observation_space
    assert vec.observation_space == ref.observation_space and vec.action_space == ref.action_space
    rng = np.random.default_rng(0)
    ov, iv = vec.reset(seed=42)
    orf, irf = ref.reset(seed=42)
    np.testing.assert_allclose(ov, orf, rtol=1e-6, atol=1e-6)
    assert_same(iv, irf)
    ends = 0
    for _ in range(int(2.5 * small_robot_spec.horizon)):
        actions = rng.uniform(-1, 1, size=(N, 2)).astype(np.float32)
        got, want = vec.step(actions), ref.step(actions)
        for name, g, w in zip(("obs", "reward", "terminated", "truncated", "info"), got, want):
            assert_same(g, w, name)
        ends += bool(got[3].all())
        assert got[3].all() == got[3].any(), "all episodes end together"
    assert ends == 2



def test_vector_trajectory_equals_the_single_envs_trajectories(small_robot_spec):
    vec, ref = pair(small_robot_spec, AutoresetMode.NEXT_STEP)
    vec.reset(seed=7)
    ref.reset(seed=7)
    for _ in range(6):
        actions = np.full((N, 2), 0.5, dtype=np.float32)
        vec.step(actions)
        ref.step(actions)
    got = vec.trajectory
    assert got.shape == (N, 7, 3)
    for i, env in enumerate(ref.envs):
        np.testing.assert_allclose(got[i], env.trajectory, rtol=1e-12)

def test_next_step_autoreset_step_ignores_actions_and_returns_first_observations(small_robot_spec):
    vec = TauDMDPVectorEnv(TwoWheeledRobotBatch(N), small_robot_spec, *ARGS)
    vec.reset(seed=0)
    for _ in range(small_robot_spec.horizon - 1):
        _, _, _, trunc, _ = vec.step(np.zeros((N, 2)))
        assert not trunc.any()
    obs, r, term, trunc, info = vec.step(np.zeros((N, 2)))
    assert trunc.all() and not term.any() and info["_robustness"].all() and "is_success" in info
    obs, r, term, trunc, info = vec.step(np.full((N, 2), np.nan))          # ignored
    assert not trunc.any() and not r.any() and set(info) == {"d_sc", "_d_sc", "d_ca", "_d_ca"}
    np.testing.assert_array_equal(obs[:, 5:], 0.0)                           # a^d back to zeros


def test_disabled_autoreset_requires_reset(small_robot_spec):
    vec = TauDMDPVectorEnv(TwoWheeledRobotBatch(2), small_robot_spec, *ARGS, autoreset_mode="Disabled")
    with pytest.raises(gymnasium.error.ResetNeeded):
        vec.step(np.zeros((2, 2)))
    vec.reset(seed=0)
    for _ in range(small_robot_spec.horizon):
        vec.step(np.zeros((2, 2)))
    with pytest.raises(gymnasium.error.ResetNeeded):
        vec.step(np.zeros((2, 2)))
    vec.reset()
    vec.step(np.zeros((2, 2)))
    with pytest.raises(ValueError, match="reset_mask'] is not supported"):
        vec.reset(options={"reset_mask": np.array([True, False])})


def test_copy_false_returns_the_internal_buffer(small_robot_spec):
    vec = TauDMDPVectorEnv(TwoWheeledRobotBatch(2), small_robot_spec, *ARGS, copy=False)
    a, _ = vec.reset(seed=0)
    b = vec.step(np.ones((2, 2)))[0]
    assert a is b
    vec = TauDMDPVectorEnv(TwoWheeledRobotBatch(2), small_robot_spec, *ARGS)
    a, _ = vec.reset(seed=0)
    assert vec.step(np.ones((2, 2)))[0] is not a


def test_vector_seeding_reproduces(small_robot_spec):
    runs = []
    for _ in range(2):
        vec = TauDMDPVectorEnv(TwoWheeledRobotBatch(3), small_robot_spec, *ARGS, delay_model="step")
        obs = [vec.reset(seed=[3, 1, 4])[0]]
        obs += [vec.step(np.full((3, 2), 0.3))[0] for _ in range(30)]
        runs.append(np.array(obs))
    np.testing.assert_array_equal(runs[0], runs[1])


def test_nan_in_a_batched_plant_names_the_env(small_robot_spec):
    class Poisoned(TwoWheeledRobotBatch):
        def step(self, u):
            x = super().step(u).copy()
            x[1, 2] = np.inf
            return x

    vec = TauDMDPVectorEnv(Poisoned(3), small_robot_spec, *ARGS)
    vec.reset(seed=0)
    with pytest.raises(ValueError, match=r"t = 1 \(env 1\): signal 'theta' = inf"):
        vec.step(np.zeros((3, 2)))
