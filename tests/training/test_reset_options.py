"""``reset_options``: the task's initial states, passed to every reset of the plant.

The reference is the plain gymnasium plant reset with the same seed and options: the τd-MDP's
recorded first plant state must be exactly that state, in the generic (serial) path and the
lock-step robot alike, in training and in evaluation.
"""
from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import tomllib
from hypothesis import given, settings, strategies as st

import stlc
from stlc import DEFAULT_ENV
from stlc.cli.main import main
from stlc.cli.train_cmd import _overrides
from stlc.config import dump_toml, from_mapping
from stlc.errors import UsageError
from stlc.sweep import sweep_file
from stlc.training.envs import EnvFactory, batch_factory, for_evaluation
from stlc.training.run_setup import check_env
from tests.paper_config import paper_config
from tests.short_spec import SHORT_ROBOT_SPEC

PENDULUM_SPEC = "signal c, s, w\nspec F[0,5] G[0,2] c >= 0.9\n"


def _sweep_file(folder: Path, spec: str, top: str, base_and_variants: str) -> Path:
    """A sweep file over ``spec`` with 1-step delays; ``base_and_variants`` continues ``[base]``."""
    (folder / "spec.stl").write_text(spec)
    path = folder / "s.toml"
    path.write_text(f'spec = "spec.stl"\n{top}steps = 10\n'
                    "[base]\nd_sc = 1\nd_ca = 1\nd_sc_max = 1\nd_ca_max = 1\n" + base_and_variants)
    return path


def _first_states(batch) -> np.ndarray:
    return np.stack([traj[0] for traj in batch.trajectories()])


@settings(max_examples=25, deadline=None)
@given(x_init=st.floats(0.0, 3.0), y_init=st.floats(0.0, 8.0),
       seeds=st.lists(st.integers(0, 2**31 - 1), min_size=1, max_size=4, unique=True))
def test_pendulum_starts_where_its_own_reset_with_those_options_puts_it(
        x_init: float, y_init: float, seeds: list[int]) -> None:
    options = {"x_init": x_init, "y_init": y_init}
    cfg = paper_config(d_sc=1, d_ca=1, d_sc_max=1, d_ca_max=1, reset_options=options)
    batch = batch_factory(EnvFactory("Pendulum-v1"), stlc.loads(PENDULUM_SPEC), cfg)(len(seeds))
    batch.reset(seeds)
    reference = gym.make("Pendulum-v1")
    expected = np.stack([reference.reset(seed=s, options=dict(options))[0] for s in seeds])
    np.testing.assert_allclose(_first_states(batch), expected, rtol=0, atol=1e-6)
    theta = np.arctan2(expected[:, 1], expected[:, 0])
    assert np.all(np.abs(theta) <= x_init + 1e-6) and np.all(np.abs(expected[:, 2]) <= y_init + 1e-6)


def test_without_options_the_plant_s_default_initial_states_are_kept() -> None:
    batch = batch_factory(EnvFactory("Pendulum-v1"), stlc.loads(PENDULUM_SPEC),
                          paper_config(d_sc=1, d_ca=1, d_sc_max=1, d_ca_max=1))(16)
    batch.reset(list(range(16)))
    reference = gym.make("Pendulum-v1")
    expected = np.stack([reference.reset(seed=s)[0] for s in range(16)])
    np.testing.assert_allclose(_first_states(batch), expected, rtol=0, atol=1e-6)


def test_the_lock_step_robot_takes_them_too() -> None:
    x0 = [1.0, 2.0, 0.5]
    cfg = paper_config(d_sc=1, d_ca=1, d_sc_max=1, d_ca_max=1, reset_options={"state": x0})
    batch = batch_factory(EnvFactory(), stlc.loads(SHORT_ROBOT_SPEC), cfg)(5)
    batch.reset(list(range(5)))
    np.testing.assert_allclose(_first_states(batch), np.tile(x0, (5, 1)))


def test_evaluation_starts_from_the_same_task() -> None:
    from stlc.training.env_batch import EVAL_STREAM, episode_seed

    options = {"x_init": 0.2, "y_init": 0.1}
    cfg = paper_config(d_sc=1, d_ca=1, d_sc_max=1, d_ca_max=1, reward_shaping="robustness",
                      critic_input="plant", reset_options=options)
    evaluation = for_evaluation(cfg)
    assert evaluation.reward_shaping == "none" and evaluation.reset_options == options
    seeds = [episode_seed(0, EVAL_STREAM, k) for k in range(3)]
    batch = batch_factory(EnvFactory("Pendulum-v1"), stlc.loads(PENDULUM_SPEC), evaluation)(3)
    batch.reset(seeds)
    reference = gym.make("Pendulum-v1")
    expected = np.stack([reference.reset(seed=s, options=dict(options))[0] for s in seeds])
    np.testing.assert_allclose(_first_states(batch), expected, rtol=0, atol=1e-6)


def test_tables_merge_key_by_key_and_round_trip_through_config_toml() -> None:
    base = from_mapping({"reset_options": {"x_init": 0.3}})
    cfg = from_mapping({"reset_options": {"y_init": 0.5}}, base)
    assert cfg.reset_options == {"x_init": 0.3, "y_init": 0.5}
    assert from_mapping(tomllib.loads(dump_toml(cfg))["train"]) == cfg


@pytest.mark.parametrize("state", [np.array([1.0, 2.0, 0.5]), [np.float64(1.0), 2.0, 0.5], (1.0, 2.0, 0.5)])
def test_a_numpy_or_tuple_initial_state_is_saved_as_toml_and_reloads_equal(state) -> None:
    cfg = from_mapping({"preset": "authors", "reset_options": {"state": state}})
    assert cfg.reset_options == {"state": [1.0, 2.0, 0.5]}
    text = dump_toml(cfg)
    assert "array" not in text and "np." not in text
    assert from_mapping(tomllib.loads(text)["train"]) == cfg


def test_a_value_config_toml_cannot_hold_is_named() -> None:
    with pytest.raises(UsageError, match=r"reset_options\.state must be a boolean, number, string"):
        from_mapping({"reset_options": {"state": None}})


def test_a_reset_options_value_that_is_not_a_table_is_named() -> None:
    with pytest.raises(UsageError, match="reset_options must be a table of name = value"):
        from_mapping({"reset_options": 0.3})


def test_a_value_the_plant_cannot_use_is_found_before_training() -> None:
    cfg = paper_config(d_sc=1, d_ca=1, d_sc_max=1, d_ca_max=1, reset_options={"x_init": "far"})
    with pytest.raises(UsageError, match=r'--env Pendulum-v1: bad reset_options \{x_init = "far"\}'):
        check_env(EnvFactory("Pendulum-v1"), stlc.loads(PENDULUM_SPEC), cfg)


def test_the_cli_flag_reaches_the_config() -> None:
    from stlc.cli.main import build_parser

    args = build_parser().parse_args(["train", "s.stl", "--reset-option", "x_init=0.3",
                                      "--reset-option", "y_init=1", "--env-option", "g=4"])
    assert _overrides(args) == {"reset_options": {"x_init": 0.3, "y_init": 1}, "env_options": {"g": 4}}


@pytest.mark.parametrize("raw", ["0.3", "far"])
def test_a_table_set_to_a_plain_value_is_a_message(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                                                   raw: str) -> None:
    spec = tmp_path / "p.stl"
    spec.write_text(PENDULUM_SPEC)
    rc = main(["train", str(spec), "--env", "Pendulum-v1", "--out", str(tmp_path / "run"),
               "--set", f"reset_options={raw}", "--steps", "10", "--progress", "none"])
    err = capsys.readouterr().err
    assert rc == 2 and "reset_options must be a table of name = value" in err and "Traceback" not in err


def test_a_misspelt_option_the_plant_ignores_gets_a_warning(capsys: pytest.CaptureFixture[str]) -> None:
    cfg = paper_config(d_sc=1, d_ca=1, d_sc_max=1, d_ca_max=1, reset_options={"x_int": 0.1})
    check_env(EnvFactory("Pendulum-v1"), stlc.loads(PENDULUM_SPEC), cfg)
    assert "reset_options {x_int = 0.1} left Pendulum-v1's initial states as they are" in capsys.readouterr().err
    check_env(EnvFactory("Pendulum-v1"), stlc.loads(PENDULUM_SPEC), cfg.replace(reset_options={"x_init": 0.1}))
    assert "warning" not in capsys.readouterr().err


def test_the_robot_refuses_an_option_it_does_not_know() -> None:
    cfg = paper_config(d_sc=1, d_ca=1, d_sc_max=1, d_ca_max=1, reset_options={"states": [1.0, 2.0, 0.5]})
    with pytest.raises(UsageError, match="unknown reset option\\(s\\) 'states'; the robot takes only 'state'"):
        check_env(EnvFactory(), stlc.loads(SHORT_ROBOT_SPEC), cfg)


def test_an_env_whose_reset_takes_no_options_still_works_without_them() -> None:
    from stlc.training.env_batch import SerialEnvs

    class SeedOnly(gym.Wrapper):
        def reset(self, *, seed=None):          # no options keyword
            return self.env.reset(seed=seed)

    batch = SerialEnvs([SeedOnly(gym.make("Pendulum-v1"))])
    assert batch.reset([3]).shape == (1, 3)


def test_a_bad_cli_value_exits_2_with_the_message(capsys: pytest.CaptureFixture[str],
                                                 tmp_path: Path) -> None:
    spec = tmp_path / "p.stl"
    spec.write_text(PENDULUM_SPEC)
    rc = main(["train", str(spec), "--env", "Pendulum-v1", "--out", str(tmp_path / "run"),
               "--reset-option", "x_init=far", "--steps", "10", "--progress", "none"])
    err = capsys.readouterr().err
    assert rc == 2 and "bad reset_options" in err and "Traceback" not in err


def test_a_sweep_variant_merges_into_the_base_table(tmp_path: Path) -> None:
    path = _sweep_file(tmp_path, PENDULUM_SPEC, 'env = "Pendulum-v1"\nseeds = "0"\n',
                       "reset_options = {x_init = 0.3}\n"
                       "[variants.a]\nreset_options = {y_init = 0.5}\n"
                       '[variants.b]\npreset = "authors"\nreset_options = {y_init = 0.5}\n')
    a, b = sweep_file.load(path).trials
    assert a.variant == "a" and a.config.reset_options == {"x_init": 0.3, "y_init": 0.5}
    assert b.config.preset == "authors" and b.config.reset_options == {"x_init": 0.3, "y_init": 0.5}


def test_the_authors_preset_runs_on_another_plant_without_the_robot_s_options() -> None:
    cfg = from_mapping({"preset": "authors", "d_sc": 1, "d_ca": 1, "d_sc_max": 1, "d_ca_max": 1,
                        "reset_options": {"x_init": 0.1}})
    assert EnvFactory("Pendulum-v1").env_options(cfg) == {}
    assert EnvFactory(DEFAULT_ENV).env_options(cfg) == {"wrap_angle": True}   # the robot's own
    check_env(EnvFactory("Pendulum-v1"), stlc.loads(PENDULUM_SPEC), cfg)   # no bad env_options
    batch = batch_factory(EnvFactory("Pendulum-v1"), stlc.loads(PENDULUM_SPEC), cfg)(2)
    batch.reset([0, 1])
    own = from_mapping({"preset": "authors", "env_options": {"g": 4.0}})
    assert EnvFactory("Pendulum-v1").env_options(own) == {"g": 4.0}     # the user's own options stay


def test_an_old_run_s_default_wrap_angle_is_not_passed_to_a_plant_that_lacks_it() -> None:
    """Runs of other plants from before plants declared their options saved the robot's
    ``wrap_angle = true`` (then stlc's default) in config.toml; they were never built with it."""
    from stlc.training.plant_source import built_options

    cfg = paper_config(env_options={"wrap_angle": True, "g": 4.0}, d_sc=1, d_ca=1, d_sc_max=1, d_ca_max=1)
    assert built_options("Pendulum-v1", cfg.env_options) == {"g": 4.0}
    assert built_options(DEFAULT_ENV, cfg.env_options) == {"wrap_angle": True, "g": 4.0}
    assert built_options("Pendulum-v1", {"wrap_angle": False}) == {"wrap_angle": False}   # not the old default
    check_env(EnvFactory("Pendulum-v1"), stlc.loads(PENDULUM_SPEC), cfg)


def test_a_list_valued_option_in_a_sweep_file_is_checked_like_any_other(tmp_path: Path) -> None:
    path = _sweep_file(tmp_path, SHORT_ROBOT_SPEC, 'seeds = "0-1"\n',
                       "[variants.pinned]\nreset_options = {state = [1.0, 2.0, 0.5]}\n"
                       "[variants.bad]\nreset_options = {state = [1.0, 2.0]}\n")
    with pytest.raises(UsageError, match=r"\[variants\.bad\]: .*bad reset_options.*must have shape \(3,\), got"):
        sweep_file.load(path)
