"""``privileged=True``: info["privileged"] is the plant's state, its window's flags and the delays."""
from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import stlc
from stlc.env.robot import TwoWheeledRobotBatch
from stlc.env.taud_mdp import TauDMDP
from stlc.env.vector import TauDMDPVectorEnv
from tests.short_spec import SMALL_ROBOT_SPEC

SMALL = SMALL_ROBOT_SPEC
SHIFT = np.array([2.5, 2.5, 0.0])
TAU = 5


def expected(spec, traj: np.ndarray, d_sc: int, d_ca: int, bounds: tuple[int, int]) -> np.ndarray:
    """From the recorded true states: x_k normalised, the compiled flags of the padded window, delays."""
    k = len(traj) - 1
    window = np.stack([traj[max(j, 0)] for j in range(k - TAU + 1, k + 1)])[None]
    flags = np.asarray(spec.flags(window))[0]
    return np.concatenate([traj[-1] - SHIFT, flags, [d_sc / bounds[0], d_ca / bounds[1]]])


@pytest.mark.parametrize("preprocess", [True, False])
def test_single_env_privileged_is_the_plant_state_flags_and_delays(preprocess: bool) -> None:
    spec = stlc.loads(SMALL)
    env = TauDMDP(gymnasium.make("stlc/TwoWheeledRobot-v0", disable_env_checker=True), spec,
                  d_sc=(0, 2), d_ca=(0, 3), d_sc_max=2, d_ca_max=3, obs_scale=(SHIFT, 1.0),
                  preprocess=preprocess, privileged=True)
    assert env.privileged_dim == 3 + 2 + 2
    rng = np.random.default_rng(0)
    for seed in range(3):
        obs, info = env.reset(seed=seed)
        delays = (info["d_sc"], info["d_ca"])
        for _ in range(8):
            p = info["privileged"]
            assert p.shape == (7,) and p.dtype == np.float32
            np.testing.assert_allclose(p[:3], env.unwrapped._x - SHIFT, rtol=1e-6, atol=1e-6)  # the plant now
            np.testing.assert_allclose(p, expected(spec, env.trajectory, *delays, (2, 3)), rtol=1e-6, atol=1e-6)
            if preprocess:
                np.testing.assert_allclose(p[:5], obs[:5], rtol=1e-6)   # sample time: ẑ holds the same
            obs, _, _, _, info = env.step(rng.uniform(-1, 1, 2))


def test_vector_env_privileged_matches_each_lane() -> None:
    spec = stlc.loads(SMALL)
    vec = TauDMDPVectorEnv(TwoWheeledRobotBatch(4), spec, (0, 2), (1, 3), 2, 3, obs_scale=(SHIFT, 1.0),
                           privileged=True, autoreset_mode="Disabled")
    bare = TauDMDPVectorEnv(TwoWheeledRobotBatch(4), spec, (0, 2), (1, 3), 2, 3, obs_scale=(SHIFT, 1.0),
                            autoreset_mode="Disabled")
    obs, info = vec.reset(seed=11)
    obs0, _ = bare.reset(seed=11)
    rng = np.random.default_rng(1)
    for _ in range(10):
        p = info["privileged"]
        assert p.shape == (4, 7) and info["_privileged"].all()
        np.testing.assert_allclose(p[:, :3], vec.plant._x - SHIFT, rtol=1e-6, atol=1e-6)   # the plant now
        for i in range(4):
            want = expected(spec, vec.trajectory[i], info.get("d_sc", vec.engine.delays.d_sc)[i],
                            info.get("d_ca", vec.engine.delays.d_ca)[i], (2, 3))
            np.testing.assert_allclose(p[i], want, rtol=1e-6, atol=1e-6)
        np.testing.assert_array_equal(obs, obs0)             # the option changes nothing else
        a = rng.uniform(-1, 1, (4, 2))
        obs, _, _, _, info = vec.step(a)
        obs0, _, _, _, _ = bare.step(a)


def test_per_step_delays_reach_the_privileged_vector() -> None:
    vec = TauDMDPVectorEnv(TwoWheeledRobotBatch(3), stlc.loads(SMALL), (0, 2), (0, 2), 2, 2,
                           delay_model="step", privileged=True, autoreset_mode="Disabled")
    seen = set()
    for episode in range(2):
        _, info = vec.reset(seed=episode)
        assert not info["privileged"][:, -2:].any()    # before the first decision: zeros, not the last episode's
        for _ in range(12):
            _, _, _, _, info = vec.step(np.zeros((3, 2)))
            np.testing.assert_allclose(info["privileged"][:, -2:], np.stack([info["d_sc"], info["d_ca"]], 1) / 2)
            seen.update(info["d_sc"].tolist())
    assert len(seen) > 1


def test_off_by_default() -> None:
    env = TauDMDP(gymnasium.make("stlc/TwoWheeledRobot-v0", disable_env_checker=True), stlc.loads(SMALL),
                  d_sc=1, d_ca=1, d_sc_max=2, d_ca_max=2)
    _, info = env.reset(seed=0)
    assert env.privileged_dim == 0 and "privileged" not in info
