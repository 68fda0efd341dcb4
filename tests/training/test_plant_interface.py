"""What a plant declares (``stlc.env.plant_interface``) and how the generic path uses it: the robot
through it trains as it always did, another plant gets the same treatment, old runs still load."""
from __future__ import annotations

import re
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

import stlc
from stlc import DEFAULT_ENV
from stlc.config import PRESET_BASES, from_mapping, preset
from stlc.env.plant_interface import batched_form, declared_arena, declared_env_options, declared_obs_scale
from stlc.env.robot import TwoWheeledRobot, TwoWheeledRobotBatch
from stlc.env.vector import TauDMDPVectorEnv
from stlc.training.env_batch import SerialEnvs, VectorEnvs
from stlc.training.envs import EnvFactory, batch_factory, env_factory
from tests.paper_config import paper_config
from tests.short_spec import SHORT_ROBOT_SPEC

ROOT = Path(__file__).resolve().parents[2]
CFG = dict(d_sc=1, d_ca=1, d_sc_max=1, d_ca_max=1)


def test_the_robot_declares_its_batch_scaling_arena_and_options() -> None:
    assert declared_obs_scale(TwoWheeledRobot) == ([2.5, 2.5, 0.0], 1.0)
    assert declared_arena(TwoWheeledRobot) == (0.0, 5.0, 0.0, 5.0)
    assert isinstance(batched_form(TwoWheeledRobot)(4, wrap_angle=True), TwoWheeledRobotBatch)
    wraps = {name: declared_env_options(TwoWheeledRobot, name, PRESET_BASES) for name in ("", "authors", "paper")}
    assert wraps == {"": {"wrap_angle": True}, "authors": {"wrap_angle": True}, "paper": {}}
    assert declared_env_options(gym.Env, "authors", PRESET_BASES) == {}   # declares nothing


@pytest.mark.parametrize("name, wrap", [("", True), ("authors", True), ("paper", False)])
def test_the_robot_s_batch_is_the_paper_s_vector_env_step_for_step(name: str, wrap: bool) -> None:
    """Same plant options, scaling (x − [2.5, 2.5, 0])/1 and lock-step vector env as before the
    interface: the observations agree bit for bit."""
    spec = stlc.loads(SHORT_ROBOT_SPEC)
    cfg = (preset(name) if name else from_mapping({})).replace(**CFG, reward_shaping="none",
                                                               critic_input="observation")
    ours = batch_factory(EnvFactory(DEFAULT_ENV), spec, cfg)(3)
    assert isinstance(ours, VectorEnvs) and ours.vec.plant.wrap_angle is wrap
    theirs = VectorEnvs.of_plant(lambda: TwoWheeledRobotBatch(3, wrap_angle=wrap), spec, cfg,
                                 ([2.5, 2.5, 0.0], 1.0))
    assert isinstance(theirs.vec, TauDMDPVectorEnv)
    rng = np.random.default_rng(0)
    np.testing.assert_array_equal(ours.reset([5, 6, 7]), theirs.reset([5, 6, 7]))
    for _ in range(12):
        u = rng.uniform(-1, 1, (3, 2)).astype(np.float32)
        np.testing.assert_array_equal(ours.step(u).obs, theirs.step(u).obs)


class Dots(gym.Env):
    """Two integrators on a bounded square, declaring a batched form and an arena."""

    stlc_arena = (-1.0, 1.0, -1.0, 1.0)

    def __init__(self, gain: float = 1.0) -> None:
        self.observation_space = spaces.Box(-1.0, 1.0, (2,), np.float64)
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.gain, self.x = gain, np.zeros(2)

    @classmethod
    def stlc_batched(cls, n: int, **options: float) -> DotsBatch:
        return DotsBatch(n, **options)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.x = self.np_random.uniform(-0.5, 0.5, 2)
        return self.x.copy(), {}

    def step(self, u):
        self.x = np.clip(self.x + 0.1 * self.gain * np.asarray(u), -1, 1)
        return self.x.copy(), 0.0, False, False, {}


class DotsBatch:
    def __init__(self, num_envs: int, gain: float = 1.0) -> None:
        self.num_envs, self.gain = num_envs, gain
        self.observation_space = spaces.Box(-1.0, 1.0, (2,), np.float64)
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.x = np.zeros((num_envs, 2))

    def reset(self, seed=None, options=None):
        self.x = np.random.default_rng(seed if isinstance(seed, int) else 0).uniform(-0.5, 0.5, (self.num_envs, 2))
        return self.x.copy()

    def step(self, u):
        self.x = np.clip(self.x + 0.1 * self.gain * np.asarray(u), -1, 1)
        return self.x


def test_any_plant_that_declares_a_batch_gets_the_vector_env_and_its_box_scaling() -> None:
    spec = stlc.loads("signal p, q\nspec G[0,4] F[0,2] p >= 0.5\n")
    factory = env_factory(Dots)
    assert factory.env_id == f"{__name__}:Dots"
    cfg = from_mapping({**CFG, "env_options": {"gain": 2.0}})
    batch = batch_factory(factory, spec, cfg)(2)
    assert isinstance(batch, VectorEnvs) and batch.vec.plant.gain == 2.0
    plant = factory.make_plant({"gain": 2.0})
    assert factory.resolved_obs_scale(spec, cfg, plant)[0] == ([0.0, 0.0], [1.0, 1.0])
    serial = batch_factory(EnvFactory("Pendulum-v1"), stlc.loads("signal c, s, w\nspec F[0,5] G[0,2] c >= 0.9\n"),
                           from_mapping(CFG))(2)
    assert isinstance(serial, SerialEnvs)


@pytest.mark.parametrize("run", ["examples/paper_section5/results/pendulum/tau_mdp/seed0",
                                 "examples/paper_section5/results/authors/proposed/seed0"])
def test_an_old_committed_run_rebuilds_its_plant_and_scaling(run: str) -> None:
    """config.toml from before obs_scale and plant options: ``env_options = {wrap_angle = true}``
    on Pendulum-v1 (stlc's old default, never passed to it) and no obs_scale (read as the paper
    preset's "plant": the robot's declared scaling, nothing for Pendulum-v1, as they ran)."""
    from stlc.training.envs import for_evaluation
    from stlc.training.obs_scaling import as_json
    from stlc.training.run_dir import read_config, read_run_json
    from stlc.training.run_setup import load_spec

    folder = ROOT / run
    info, cfg = read_run_json(folder), read_config(folder)
    assert dict(cfg.env_options) == {"wrap_angle": True} and cfg.obs_scale == "plant"
    spec = load_spec(folder / "spec.stl")[0]
    factory = EnvFactory(info["env_id"])
    plant = factory.make_plant(factory.env_options(cfg))
    assert as_json(factory.resolved_obs_scale(spec, cfg, plant)[0]) == info["obs_scale"]
    batch = batch_factory(factory, spec, for_evaluation(cfg))(2)
    assert batch.reset([0, 1]).shape[0] == 2


def test_a_resumed_sweep_sees_no_change_in_the_old_trials_plants_or_scaling() -> None:
    from stlc.sweep import sweep_file
    from stlc.sweep.trial import config_mismatches

    sweep = sweep_file.load(ROOT / "examples/paper_section5/beyond.toml")
    trials = [t for t in sweep.trials if t.variant.startswith("pendulum/") and t.seed == 0]
    problems = config_mismatches(trials, ROOT / "examples/paper_section5/results")
    assert trials and not [p for p in problems if "obs_scale" in p or "env_options" in p]


def test_no_generic_module_names_the_robot() -> None:
    """Only the robot's module and the env registry name it, docstring examples included (those of
    the generic wrappers run on a generic plant: the next test)."""
    allowed = {"stlc/env/robot.py", "stlc/__init__.py", "stlc/env/__init__.py"}
    hits = []
    for path in sorted((ROOT / "stlc").rglob("*.py")):
        name = path.relative_to(ROOT).as_posix()
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            if name not in allowed and re.search(r"TwoWheeledRobot|ROBOT_ID|ROBOT_SHIFT", line):
                hits.append(f"{name}:{number}: {line.strip()}")
    assert not hits, "\n".join(hits)


@pytest.mark.parametrize("module", ["stlc.env.taud_mdp", "stlc.env.vector"])
def test_the_wrappers_examples_run_on_a_generic_plant(module: str) -> None:
    import doctest
    import importlib

    result = doctest.testmod(importlib.import_module(module), optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0


def test_the_paper_config_keeps_the_plant_s_scaling() -> None:
    assert paper_config().obs_scale == "plant"
