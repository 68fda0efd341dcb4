"""BAD-INPUTS rows 17-18: precise ValueErrors at construction, never a confusing failure later."""
from __future__ import annotations

import re

import gymnasium
import numpy as np
import pytest
from gymnasium import spaces

import stlc
from stlc.env.robot import TwoWheeledRobot, TwoWheeledRobotBatch
from stlc.env.taud_mdp import TauDMDP
from stlc.env.vector import TauDMDPVectorEnv
from stlc.errors import SpecError

from plants import Integrator

OUTSIDE_FRAGMENT = "signal x, y, theta\nspec G[0,10] (x >= 0 U[0,900] y >= 1)\n"   # too large to unroll


def make(spec, *args, **kw):
    return TauDMDP(TwoWheeledRobot(), spec, *args, **kw)


@pytest.mark.parametrize("args,message", [
    ((-1, 0, 2, 3), "d_sc must be >= 0, got -1"),
    ((0, -2, 2, 3), "d_ca must be >= 0, got -2"),
    ((0, 0, -1, 3), "d_sc_max must be >= 0, got -1"),
    ((0, 0, 2, -1), "d_ca_max must be >= 0, got -1"),
    ((3, 0, 2, 3), "d_sc = 3 exceeds d_sc_max = 2"),
    ((0, 6, 2, 5), "d_ca = 6 exceeds d_ca_max = 5"),
    ((0, (1, 6), 2, 5), r"d_ca = \(1, 6\) exceeds d_ca_max = 5"),
    (((2, 1), 0, 2, 3), r"d_sc range is reversed: \(2, 1\)"),
    ((1.5, 0, 2, 3), "d_sc must be an int, got 1.5"),
    ((True, 0, 2, 3), "d_sc must be an int, got True"),
    (((0, 1, 2), 0, 2, 3), r"d_sc must be an int or a \(lo, hi\) pair"),
    ((None, 0, 2, 3), "d_sc and d_ca are required"),
])
def test_delay_arguments(small_robot_spec, args, message):
    with pytest.raises(ValueError, match=message):
        make(small_robot_spec, *args)


def test_spec_outside_the_fragment_shows_the_checkers_reasons():
    spec = stlc.loads(OUTSIDE_FRAGMENT)
    with pytest.raises(SpecError) as err:
        make(spec, 0, 0, 0, 0)
    assert isinstance(err.value, ValueError)
    assert str(err.value) == str(_fragment_error(spec))


def _fragment_error(spec):
    try:
        spec.checked.require_fragment()
    except SpecError as e:
        return e
    raise AssertionError("the spec should be outside the fragment")


def test_signal_count_must_match_the_observation(small_robot_spec):
    with pytest.raises(ValueError, match=r"observation has 1 components but the spec declares 3 "
                                         r"signals \(x, y, theta\)"):
        TauDMDP(Integrator(), small_robot_spec, 0, 0, 0, 0)


def test_non_box_spaces_are_refused(small_robot_spec):
    with pytest.raises(ValueError, match=re.escape("action space must be a gymnasium.spaces.Box, got Discrete")):
        TauDMDP(gymnasium.make("CartPole-v1"), small_robot_spec, 0, 0, 0, 0)
    env = TwoWheeledRobot()
    env.observation_space = spaces.Box(-1, 1, shape=(3, 1))
    with pytest.raises(ValueError, match=r"observation space must be 1-D, got shape \(3, 1\)"):
        TauDMDP(env, small_robot_spec, 0, 0, 0, 0)


@pytest.mark.parametrize("kw,message", [
    (dict(beta=0.0), "beta must be a finite number > 0, got 0.0"),
    (dict(beta=float("inf")), "beta must be a finite number > 0"),
    (dict(obs_scale=(0.0, 0.0)), "obs_scale scale must be nonzero"),
    (dict(obs_scale=([1.0, 2.0], 1.0)), "obs_scale shift must be a scalar or have 3 entries"),
    (dict(obs_scale=2.0), r"obs_scale must be a \(shift, scale\) pair"),
    (dict(idle_action=[0.0]), r"idle_action must have the action shape \(2,\)"),
    (dict(idle_action=[2.0, 0.0]), r"idle_action \[2.0, 0.0\] is outside the action space"),
    (dict(delay_model="sometimes"), "delay_model must be None, 'episode', 'step' or a DelayModel"),
    (dict(spec_margin=-0.1, spec_margin_mode="bonus"), "spec_margin must be >= 0"),
    (dict(spec_margin=-0.1), "would loosen the spec it learns"),
])
def test_other_arguments(small_robot_spec, kw, message):
    with pytest.raises(ValueError, match=message):
        make(small_robot_spec, 0, 0, 0, 0, **kw)


def test_zero_input_outside_the_action_space_asks_for_idle_action(integrator_spec):
    plant = Integrator()
    plant.action_space = spaces.Box(1.0, 2.0, shape=(1,), dtype=np.float64)
    with pytest.raises(ValueError, match=r"zero input .* is outside the action space .*; pass idle_action="):
        TauDMDP(plant, integrator_spec, 0, 0, 0, 0)
    TauDMDP(plant, integrator_spec, 0, 0, 0, 0, idle_action=[1.5])


def test_custom_delay_model_owns_the_delays(small_robot_spec):
    class Fixed:
        def sample(self, rng, steps):
            return np.ones((steps, 2), dtype=np.int64)

    with pytest.raises(ValueError, match="delay_model supplies the delays; pass d_sc=None and d_ca=None"):
        make(small_robot_spec, 1, 1, 2, 3, delay_model=Fixed())
    make(small_robot_spec, None, None, 2, 3, delay_model=Fixed()).reset(seed=0)


def test_spec_of_the_wrong_type():
    with pytest.raises(TypeError, match=re.escape("spec must be a CompiledSpec, a path to a .stl file or spec text")):
        make(42, 0, 0, 0, 0)


def test_vector_env_validates_alike(small_robot_spec):
    with pytest.raises(ValueError, match="d_ca = 6 exceeds d_ca_max = 5"):
        TauDMDPVectorEnv(TwoWheeledRobotBatch(2), small_robot_spec, 0, 6, 2, 5)
    with pytest.raises(ValueError, match="num_envs must be >= 1, got 0"):
        TwoWheeledRobotBatch(0)


@pytest.mark.parametrize("short_by, refused", [(None, False), (1, True), (0, False), (-500, False)])
def test_a_time_limit_shorter_than_the_horizon_is_refused(small_robot_spec, short_by, refused):
    """A plant that truncates every episode before step T leaves nothing to judge (every episode
    a failure, whatever the agent does): said at construction, with the way out."""
    T = small_robot_spec.horizon
    plant = TwoWheeledRobot() if short_by is None else \
        gymnasium.wrappers.TimeLimit(TwoWheeledRobot(), T - short_by)
    if refused:
        with pytest.raises(ValueError, match=rf"ends every episode after {T - 1} steps .* T = {T}.*"
                                             rf"max_episode_steps={T}"):
            TauDMDP(plant, small_robot_spec, 0, 0, 0, 0)
    else:
        TauDMDP(plant, small_robot_spec, 0, 0, 0, 0)
