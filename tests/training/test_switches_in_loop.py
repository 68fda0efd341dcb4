"""Each candidate switch of the config (n_step, alpha_min, reward_shaping, critic_privileged,
critic_layernorm, critic_input, actor_average, spec_margin and its bonus mode, policy_delay,
noise_beta) end to end in the real loop: it trains, and train(n) + resume(n) == train(2n).

The robot runs a shrunk paper spec (T = 12 steps, lock-step vector env); BandEnv (the serial
path, episodes of 10 steps) checks the switches that do not need a spec.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

import stlc
from stlc.training import checkpoint
from stlc.training.envs import EnvFactory
from stlc.training.loop import train
from tests.paper_config import paper_config
from tests.short_spec import SHORT_ROBOT_SPEC

from test_loop_fakes import BandEnv

SPEC = SHORT_ROBOT_SPEC
CFG = paper_config(steps=48, hidden=16, buffer_size=100, batch_size=8, learning_starts=6,
                  eval_every=24, eval_episodes=2, checkpoint_every=24, threads=1, d_sc=1, d_ca=1,
                  d_sc_max=2, d_ca_max=2)

SWITCHES: dict[str, dict[str, Any]] = {
    "n_step": {"n_step": 3},
    "n_step_plain_sequential": {"n_step": 2, "learner": "plain", "update_order": "sequential"},
    "alpha_min": {"alpha_min": 0.9, "target_entropy": -20.0, "lr": 0.01},
    "reward_shaping": {"reward_shaping": "robustness", "shaping_rho_scale": 5.0, "n_step": 2},
    "reward_shaping_unmet": {"reward_shaping": "unmet", "shaping_scale": 2.0, "critic_input": "plant",
                             "policy_delay": 2, "updates_per_step": 2, "update_order": "sequential"},
    "critic_privileged": {"critic_privileged": True, "learner": "plain", "delay_model": "episode"},
    "critic_privileged_sequential": {"critic_privileged": True, "learner": "plain", "n_step": 3,
                                     "update_order": "sequential", "delay_model": "step"},
    "critic_layernorm": {"critic_layernorm": True, "learner": "plain", "updates_per_step": 2},
    "critic_input_plant": {"critic_input": "plant"},
    "actor_average": {"actor_average": 0.05},
    "actor_average_plain": {"actor_average": 0.05, "learner": "plain", "update_order": "sequential"},
    "critic_input_plant_plain": {"critic_input": "plant", "learner": "plain", "n_step": 3,
                                 "update_order": "sequential"},
    "critic_input_plant_step_delays": {"critic_input": "plant", "delay_model": "step", "n_step": 2},
    "critic_input_plant_episode_delays": {"critic_input": "plant", "delay_model": "episode"},
    "spec_margin": {"spec_margin": 0.2, "spec_time_margin": 1, "critic_input": "plant"},
    "spec_margin_bonus": {"spec_margin": 0.2, "spec_time_margin": 1, "spec_margin_mode": "bonus",
                          "critic_input": "plant"},
    "policy_delay": {"policy_delay": 2, "updates_per_step": 2, "update_order": "sequential",
                     "critic_input": "plant", "actor_average": 0.05},
    "policy_delay_plain": {"policy_delay": 3, "updates_per_step": 2, "update_order": "sequential",
                           "learner": "plain"},
    "noise_beta": {"noise_beta": 1.0, "critic_input": "plant", "n_step": 2},
    "noise_beta_plain": {"noise_beta": 2.0, "learner": "plain", "update_order": "sequential"},
}
BAND_SWITCHES = ("n_step", "n_step_plain_sequential", "alpha_min", "critic_layernorm", "noise_beta_plain")


def _run(out: Path, half: bool, env: str, changes: dict[str, Any], **kw: Any) -> Any:
    """48 steps (or 24) of the robot, 40 (or 20) of BandEnv: both end on an episode boundary."""
    if env == "band":
        cfg = CFG.replace(steps=20 if half else 40, eval_every=20, checkpoint_every=20, **changes)
        return train(BandEnv, None, cfg, out, seeds=[0, 1], progress="none", **kw)  # type: ignore[arg-type]
    cfg = CFG.replace(steps=24 if half else 48, **changes)
    return train(EnvFactory(), stlc.loads(SPEC), cfg, out, seeds=[0, 1], progress="none", **kw)


def _last(out: Path) -> checkpoint.Checkpoint:
    return checkpoint.load(checkpoint.list_steps(out)[-1])


CASES = [(name, "robot") for name in SWITCHES] + [(name, "band") for name in BAND_SWITCHES]


@pytest.mark.parametrize("name, env", CASES)
def test_switch_trains_and_resumes_exactly(tmp_path: Path, name: str, env: str) -> None:
    changes = SWITCHES[name]
    full = _run(tmp_path / "full", False, env, changes)
    _run(tmp_path / "half", True, env, changes)
    resumed = _run(tmp_path / "half", False, env, changes, resume=True)
    assert full.status == resumed.status == "done"
    a, b = _last(tmp_path / "full"), _last(tmp_path / "half")
    assert a.weights.keys() == b.weights.keys() and int(a.weights["updates"]) > 25
    for key in a.weights:
        assert torch.equal(a.weights[key], b.weights[key]), key
        assert torch.isfinite(a.weights[key].double()).all(), key
    assert all(torch.equal(a.rng[k], b.rng[k]) for k in a.rng)
    if "alpha_min" in changes:   # the floor binds: α would fall (entropy far above the target)
        torch.testing.assert_close(a.weights["log_alpha"], torch.full((2,), math.log(0.9)))


def test_a_privileged_critic_is_refused_on_the_fast_learner(tmp_path: Path) -> None:
    from stlc.errors import UsageError

    with pytest.raises(UsageError, match="critic_privileged is built on the plain learner only"):
        _run(tmp_path / "fast", True, "robot", {"critic_privileged": True})
    with pytest.raises(UsageError, match="critic_layernorm is built on the plain learner only"):
        _run(tmp_path / "fast_ln", True, "band", {"critic_layernorm": True})
    with pytest.raises(UsageError, match="critic_privileged needs the τd-MDP built by stlc"):
        _run(tmp_path / "band", True, "band", {"critic_privileged": True, "learner": "plain"})
    with pytest.raises(UsageError, match=r'(?s)critic_input = "plant" needs the τd-MDP built by stlc.*'
                                         r'hint: .*set critic_input = "observation"'):
        _run(tmp_path / "band_plant", True, "band", {"critic_input": "plant"})


def test_a_privileged_run_widens_the_critic_only(tmp_path: Path) -> None:
    _run(tmp_path / "run", True, "robot", SWITCHES["critic_privileged"])
    w = _last(tmp_path / "run").weights
    obs_dim = 3 + 2 + 4 * 2                      # ẑ: x, 2 flags, d = 4 past actions
    assert w["actor.w0"].shape[-1] == obs_dim and w["critic.w0"].shape[-1] == obs_dim + 7 + 2


def test_serial_envs_carry_the_privileged_vectors() -> None:
    import numpy as np

    from stlc.training.envs import batch_factory

    spec = stlc.loads("signal c, s, w\nspec F[0,5] G[0,2] c >= 0.9\n")
    cfg = paper_config(critic_privileged=True, learner="plain", d_sc=1, d_ca=1, d_sc_max=2, d_ca_max=2)
    batch = batch_factory(EnvFactory("Pendulum-v1", obs_scale=None), spec, cfg)(2)
    assert batch.privileged_dim == 3 + 1 + 2
    batch.reset([0, 1])
    first = batch.privileged()
    res = batch.step(np.zeros((2, 1)))
    assert first.shape == res.privileged.shape == (2, 6)
    plant = [e.unwrapped.state for e in batch.envs]           # Pendulum's (θ, θ̇) → c, s, w
    np.testing.assert_allclose(res.privileged[:, :3], [[np.cos(th), np.sin(th), w] for th, w in plant], rtol=1e-5)
    np.testing.assert_allclose(res.privileged[:, -2:], 0.5)


@pytest.mark.parametrize("name", ["critic_input_plant", "critic_input_plant_plain", "critic_privileged",
                                  "critic_layernorm", "reward_shaping", "actor_average"])
def test_a_run_with_the_switch_evaluates_afresh_as_it_did_in_training(tmp_path: Path, name: str) -> None:
    """``stlc eval``'s evaluate_run rebuilds the learner the run used (its critic's width) and the
    evaluation envs (the spec's reward, no privileged vectors): the last checkpoint's success and
    returns equal the run's own last evaluation."""
    import csv

    from stlc.training.evaluate import evaluate_run

    spec = tmp_path / "spec.stl"
    spec.write_text(SPEC, encoding="utf-8")
    cfg = CFG.replace(**SWITCHES[name])
    train(EnvFactory(), stlc.load(spec), cfg, tmp_path / "run", seeds=[0, 1], progress="none",
          run_info={"env_id": "stlc/TwoWheeledRobot-v0"}, spec_text=SPEC)
    with open(tmp_path / "run" / "progress.csv", encoding="utf-8") as fh:
        rows = [r for r in csv.DictReader(fh) if int(r["step"]) == cfg.steps]
    got = evaluate_run(tmp_path / "run", "latest", record=False)
    assert [float(r["success_rate"]) for r in rows] == got.result.success.mean(axis=1).tolist()
    np.testing.assert_allclose([float(r["return_mean"]) for r in rows], got.result.returns.mean(axis=1), rtol=1e-5)


def test_a_run_with_margins_says_what_the_agent_learns(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cfg = CFG.replace(steps=24, spec_margin=0.25, spec_time_margin=1)
    train(EnvFactory(), stlc.loads(SPEC), cfg, tmp_path / "r", seeds=[0], progress="log")
    err = capsys.readouterr().err
    assert ("the agent learns the spec tightened by spec_margin = 0.25, spec_time_margin = 1 instead of the "
            "spec: G[0,10] (F[1,2]") in err
    assert "success is judged on the spec as written" in err
    train(EnvFactory(), stlc.loads(SPEC), cfg.replace(spec_margin_mode="bonus"), tmp_path / "b", seeds=[0],
          progress="log")
    assert ("spec_time_margin = 1 beside the spec (half the reward for each; flags of both): G[0,10] "
            "(F[1,2]") in capsys.readouterr().err
    train(EnvFactory(), stlc.loads(SPEC), cfg, tmp_path / "quiet", seeds=[0], progress="none")
    assert "the agent learns" not in capsys.readouterr().err


@pytest.mark.parametrize("env, resolved", [("robot", "plant"), ("band", "observation")])
def test_auto_critic_input_is_the_plant_where_stlc_builds_the_taud_mdp(tmp_path: Path, env: str,
                                                                       resolved: str) -> None:
    """``auto`` trains exactly as the value it resolves to, and the run's config.toml says which."""
    from stlc.training.run_dir import read_config

    _run(tmp_path / "auto", True, env, {"critic_input": "auto"})
    _run(tmp_path / "explicit", True, env, {"critic_input": resolved})
    assert read_config(tmp_path / "auto").critic_input == resolved
    a, b = _last(tmp_path / "auto").weights, _last(tmp_path / "explicit").weights
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
    _run(tmp_path / "auto", False, env, {"critic_input": "auto"}, resume=True)   # resolves the same again


def test_auto_critic_input_leaves_a_privileged_critic_alone() -> None:
    cfg = CFG.replace(critic_input="auto", critic_privileged=True, learner="plain")
    assert cfg.wants_privileged()
    assert cfg.resolve_critic_input(9).critic_input == "observation"
    assert CFG.replace(critic_input="auto").resolve_critic_input(9).critic_input == "plant"
    assert CFG.replace(critic_input="auto").resolve_critic_input(0).critic_input == "observation"
    assert CFG.replace(critic_input="plant").resolve_critic_input(0).critic_input == "plant"


@pytest.mark.parametrize("env, resolved", [("robot", "unmet"), ("band", "none")])
def test_auto_shaping_is_unmet_where_stlc_builds_the_taud_mdp(tmp_path: Path, env: str, resolved: str) -> None:
    """``reward_shaping = "auto"`` (the default) trains exactly as ``unmet`` on a τd-MDP that stlc
    builds and as ``none`` on a ready-made env, which has no spec to shape with (no error)."""
    _run(tmp_path / "auto", False, env, {"reward_shaping": "auto"})
    _run(tmp_path / "explicit", False, env, {"reward_shaping": resolved})
    a, b = _last(tmp_path / "auto").weights, _last(tmp_path / "explicit").weights
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


def test_a_shaped_run_says_so_and_a_ready_made_env_does_not(tmp_path: Path,
                                                           capsys: pytest.CaptureFixture[str]) -> None:
    cfg = CFG.replace(steps=24, reward_shaping="auto")
    train(EnvFactory(), stlc.loads(SPEC), cfg, tmp_path / "r", seeds=[0], progress="log")
    assert ("training reward shaped (reward_shaping = auto → unmet): r + γΦ(z') − Φ(z), Φ from the newest "
            "state's distance to each sub-formula the window lacks (∧ as") in capsys.readouterr().err
    train(BandEnv, None, cfg.replace(steps=20, eval_every=20, checkpoint_every=20), tmp_path / "band",  # type: ignore[arg-type]
          seeds=[0], progress="log")
    assert "training reward shaped" not in capsys.readouterr().err
