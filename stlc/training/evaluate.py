"""The paper's two indices (Sec. V), computed the same way at every evaluation.

Each of the S seeds' deterministic policies runs ``episodes`` episodes from the same
fixed initial states (reset seeds drawn from ``eval_seed``), all S·E envs stepped
together with one batched policy forward per step:

* **learning curve**: the mean over episodes of the discounted return Σ_k γ^k r_k;
* **success rate**: the fraction of episodes whose final ``info["is_success"]`` is true.

The final ``info["robustness"]`` (ρ of the plant's trajectory) is kept for
``stlc eval``'s distribution.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from stlc.training.env_batch import EVAL_STREAM, EnvBatch, episode_seed


@dataclass
class EvalResult:
    """Per-episode outcomes, shaped (S, E); ``trajectories`` (S·E plant paths) when recorded."""

    returns: np.ndarray
    success: np.ndarray
    robustness: np.ndarray
    trajectories: list[np.ndarray] | None = None

    def summary(self, seed_index: int) -> dict[str, float]:
        """progress.csv's evaluation columns for one seed."""
        rob = self.robustness[seed_index]
        return {
            "return_mean": float(self.returns[seed_index].mean()),
            "return_std": float(self.returns[seed_index].std()),
            "success_rate": float(self.success[seed_index].mean()),
            "robustness_mean": float(np.nanmean(rob)) if np.isfinite(rob).any() else float("nan"),
        }


def eval_seeds(eval_seed: int, episodes: int) -> list[int]:
    """The fixed reset seeds of the evaluation episodes (the same at every evaluation)."""
    return [episode_seed(eval_seed, EVAL_STREAM, j) for j in range(episodes)]


_TAKES_BATCHES: dict[type, bool] = {}


def act_batched(agent: Any, obs: np.ndarray, n_seeds: int) -> np.ndarray:
    """Deterministic actions for (S·E, obs_dim) observations laid out seed-major.

    One forward ``agent.act((S, E, obs_dim))`` when the agent accepts a batch per seed;
    an agent whose ``act`` takes only (S, obs_dim) gets one call per episode column.
    """
    per_seed = obs.reshape(n_seeds, -1, obs.shape[-1])
    episodes = per_seed.shape[1]
    if _TAKES_BATCHES.get(type(agent), True):
        try:
            act = np.asarray(agent.act(per_seed, deterministic=True))
            if act.shape[:2] == (n_seeds, episodes):
                _TAKES_BATCHES[type(agent)] = True
                return act.reshape(obs.shape[0], -1)
        except (ValueError, RuntimeError, IndexError):
            pass
        _TAKES_BATCHES[type(agent)] = False
    cols = [np.asarray(agent.act(per_seed[:, j], deterministic=True)) for j in range(episodes)]
    return np.stack(cols, axis=1).reshape(obs.shape[0], -1)


def evaluate(agent: Any, envs: EnvBatch, *, n_seeds: int, episodes: int, gamma: float,
             eval_seed: int, record: bool = False, max_steps: int = 10**7) -> EvalResult:
    """Run ``episodes`` evaluation episodes per seed on ``envs`` (S·E envs, seed-major)."""
    n = n_seeds * episodes
    if envs.num_envs != n:
        raise ValueError(f"evaluate: need {n} envs ({n_seeds} seeds x {episodes}), "
                         f"got {envs.num_envs}")
    obs = envs.reset(eval_seeds(eval_seed, episodes) * n_seeds)
    active = np.ones(n, dtype=bool)
    returns = np.zeros(n)
    success = np.zeros(n, dtype=bool)
    robustness = np.full(n, np.nan)
    discount = 1.0
    for _ in range(max_steps):
        res = envs.step(act_batched(agent, obs, n_seeds), active)
        returns += np.where(active, discount * res.reward, 0.0)
        discount *= gamma
        finished = active & res.done
        success[finished] = res.success[finished]
        robustness[finished] = res.robustness[finished]
        active &= ~res.done
        obs = res.obs
        if not active.any():
            break
    shape = (n_seeds, episodes)
    return EvalResult(returns.reshape(shape), success.reshape(shape),
                      robustness.reshape(shape), envs.trajectories() if record else None)


@dataclass
class CheckpointEval:
    """``stlc eval``'s view of one checkpoint: its outcomes and what it was trained on."""

    result: EvalResult
    checkpoint: str
    step: int
    seeds: list[int]
    spec: Any
    env_id: str


def _learner_of(weights: dict[str, Any], cfg: Any, obs_dim: int, act_dim: int, act_space: Any,
                seeds: list[int]) -> Any:
    """The learner a checkpoint was written by, with its critic's width (a privileged or plant
    critic reads more or other inputs than ẑ), so its whole state loads."""
    from stlc.sac import build_learner

    width = int(weights["critic.w0"].shape[-1]) if "critic.w0" in weights else obs_dim + act_dim
    priv_dim = width - act_dim - (obs_dim if cfg.critic_input == "observation" else 0)
    return build_learner(obs_dim, act_dim, act_space.low, act_space.high, cfg, seeds, max(priv_dim, 0))


def evaluate_run(run_dir: str | Path, which: str = "latest", *, episodes: int | None = None,
                 spec_path: str | None = None, eval_seed: int | None = None,
                 record: bool = True) -> CheckpointEval:
    """Evaluate checkpoint ``which`` (latest, best or a step) of a run folder afresh.

    The spec is re-read from where ``run.json`` says (or ``spec_path``) and must have the
    sha256 recorded at training time, so the regions and rewards are the ones trained on.
    """
    from stlc.errors import UsageError
    from stlc.training import checkpoint
    from stlc.training.envs import EnvFactory, batch_factory, for_evaluation
    from stlc.training.plant_source import from_run_json
    from stlc.training.run_dir import check_config_of_checkpoint, read_config, read_run_json, sha256_text, spec_file
    from stlc.training.run_setup import load_spec

    run = Path(run_dir)
    info, cfg = read_run_json(run), read_config(run)
    ck = checkpoint.load_latest(run) if which == "latest" else None  # names the last good one
    ck = ck or checkpoint.load(checkpoint.resolve(run, which))
    checkpoint.check_compatible(ck.meta, {k: info[k] for k in (
        "spec_sha256", "env_id", "observation_space", "action_space", "seeds")}, ck.path.name, "load")
    check_config_of_checkpoint(ck.meta, cfg, run, ck.path.name)
    where = spec_path or spec_file(run, info)
    spec, text = load_spec(where)
    if sha256_text(text) != info["spec_sha256"]:
        if spec_path is not None:
            raise UsageError(f"{where} is not the spec {run} was trained on (sha256 differs); leave "
                             "out --spec to use the run's own copy, spec.stl")
        raise UsageError(f"{where} has changed since {run} was trained "
                         "(sha256 differs); pass --spec with the original spec file")
    seeds, episodes = list(info["seeds"]), episodes or cfg.eval_episodes
    try:
        envs = batch_factory(EnvFactory(info["env_id"]), spec, for_evaluation(cfg))(len(seeds) * episodes)
    except UsageError as exc:   # the user named no plant here: the id is run.json's
        raise from_run_json(exc) from None
    act_space = envs.single_action_space
    agent = _learner_of(ck.weights, cfg, int(info["obs_dim"]), int(info["act_dim"]), act_space, seeds)
    agent.load_state_dict(ck.weights)
    try:
        result = evaluate(agent, envs, n_seeds=len(seeds), episodes=episodes, gamma=cfg.gamma,
                          eval_seed=cfg.eval_seed if eval_seed is None else eval_seed,
                          record=record)
    finally:
        envs.close()
    return CheckpointEval(result, ck.path.name, ck.step, seeds, spec, info["env_id"])
