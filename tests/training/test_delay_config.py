"""``delay_model`` in the config reaches both the generic wrapper and the lock-step robot."""
from __future__ import annotations

import numpy as np
import pytest

import stlc
from stlc.config import from_mapping
from stlc.errors import UsageError
from stlc.training.envs import EnvFactory, batch_factory
from tests.paper_config import paper_config
from tests.short_spec import SHORT_ROBOT_SPEC

SPEC = SHORT_ROBOT_SPEC


def test_fixed_delays_are_the_paper_s() -> None:
    assert paper_config().delays() == {"d_sc": 3, "d_ca": 4, "delay_model": None}


@pytest.mark.parametrize("model, per_step", [("episode", None), ("step", "step")])
def test_random_delays_span_zero_to_the_bounds(model: str, per_step: str | None) -> None:
    cfg = paper_config(d_sc_max=2, d_ca_max=5, delay_model=model)
    assert cfg.delays() == {"d_sc": (0, 2), "d_ca": (0, 5), "delay_model": per_step}


def test_an_unknown_delay_model_is_refused() -> None:
    with pytest.raises(UsageError, match="delay_model must be one of fixed, episode, step"):
        from_mapping({"delay_model": "random"})


@pytest.mark.parametrize("env_id", ["stlc/TwoWheeledRobot-v0", "Pendulum-v1"])
def test_per_episode_delays_vary_over_resets(env_id: str) -> None:
    spec = stlc.loads(SPEC if env_id.startswith("stlc") else
                      "signal c, s, w\nspec F[0,5] G[0,2] c >= 0.9\n")
    cfg = paper_config(d_sc=0, d_ca=0, d_sc_max=3, d_ca_max=3, delay_model="episode")
    factory = EnvFactory(env_id, obs_scale=None)
    batch = batch_factory(factory, spec, cfg)(8)
    batch.reset(list(range(8)))
    engines = [getattr(getattr(e, "engine", None), "delays", None)
               for e in getattr(batch, "envs", [])] or [batch.vec.engine.delays]
    drawn = np.concatenate([np.atleast_1d(np.asarray(d.d_sc)).ravel() for d in engines])
    assert drawn.min() >= 0 and drawn.max() <= 3 and len(set(drawn.tolist())) > 1
    batch.close()


def test_a_run_trains_and_resumes_under_per_step_delays(tmp_path) -> None:
    from stlc.training.loop import train

    spec = stlc.loads(SPEC)
    cfg = paper_config(steps=24, hidden=16, batch_size=8, buffer_size=100, eval_every=12,
                      eval_episodes=2, checkpoint_every=12, threads=1, d_sc=0, d_ca=0,
                      d_sc_max=2, d_ca_max=2, delay_model="step")
    full = train(EnvFactory(), spec, cfg, tmp_path / "full", progress="none")
    half = train(EnvFactory(), spec, cfg.replace(steps=12), tmp_path / "half", progress="none")
    resumed = train(EnvFactory(), spec, cfg, tmp_path / "half", resume=True, progress="none")
    assert full.status == half.status == resumed.status == "done"
    cut = lambda p: [line.split(",")[:9] for line in (p / "progress.csv").read_text().splitlines()]  # noqa: E731
    assert cut(tmp_path / "full") == cut(tmp_path / "half")


def test_numpy_scalars_become_plain_numbers_in_the_saved_config() -> None:
    import tomllib

    from stlc.config import dump_toml

    cfg = from_mapping({"lr": np.float64(1e-3), "hidden": np.int64(32),
                        "env_options": {"noise_std": np.float32(0.5)}})
    text = dump_toml(cfg)
    assert "np." not in text and from_mapping(tomllib.loads(text)["train"]) == cfg


@pytest.mark.parametrize("value", ["auto", True, float("nan")])
def test_target_entropy_must_be_a_number(value) -> None:
    with pytest.raises(UsageError, match="target_entropy must be a finite number"):
        from_mapping({"target_entropy": value})


def test_plain_only_critics_are_refused_with_the_fast_learner_at_config_time() -> None:
    with pytest.raises(UsageError, match="critic_layernorm is built on the plain learner only"):
        from_mapping({"critic_layernorm": True})
    assert from_mapping({"critic_layernorm": True, "learner": "plain"}).critic_layernorm


def test_non_ascii_env_option_names_are_quoted() -> None:
    import tomllib

    from stlc.config import dump_toml

    cfg = from_mapping({"env_options": {"é": 1}})
    assert from_mapping(tomllib.loads(dump_toml(cfg))["train"]) == cfg
