"""``load_policy(RUN_DIR)``: one seed's trained actor from a run folder, with what it was trained on.

The weights come from a verified checkpoint (safetensors, never unpickled); the spec is the run's
own copy, refused if it no longer has the sha256 recorded at training time, so the flags the
controller computes are the ones the actor learned from.  Acting is numpy only.

    >>> # policy = stlc.load_policy("runs/robot", checkpoint="best", seed=0)
    >>> # policy.act(obs)                 # ẑ as the τd-MDP shows it -> the deterministic action
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from stlc.errors import TraceError, UsageError
from stlc.policy.core import Actor


@dataclass(frozen=True)
class Policy:
    """The deterministic policy of one seed of one checkpoint, and the τd-MDP it acts in."""

    actor: Actor
    spec: Any
    """The run's CompiledSpec."""
    spec_text: str
    config: Any
    """The run's TrainConfig (delays, preprocess, past_actions, ...)."""
    obs_scale: Any
    run_dir: Path
    checkpoint: str
    step: int
    seed: int
    env_id: str

    @property
    def obs_dim(self) -> int:
        return self.actor.obs_dim

    @property
    def act_dim(self) -> int:
        return self.actor.act_dim

    def act(self, obs: Any) -> np.ndarray:
        """Deterministic action(s) tanh(mu) in the action bounds for ẑ (obs_dim,) or (N, obs_dim)."""
        try:
            return self.actor(obs)
        except TraceError as err:
            width = np.shape(obs)[-1] if np.ndim(obs) else None
            if width is None or width == self.obs_dim:
                raise
            raise TraceError(f"{err}: this policy reads the state of its run's τd-MDP ({self.obs_dim} "
                             f"entries; {self.agent_spec.M} flags with spec_margin = "
                             f"{self.config.spec_margin}, mode {self.config.spec_margin_mode!r}); "
                             "build that env with policy.make_env(), or feed raw plant samples to "
                             "policy.controller()") from None

    def make_env(self, plant: Any = None) -> Any:
        """The τd-MDP this policy was evaluated in (the run's delays, bounds, flags, margins and
        observation scaling; the spec's own reward) around ``plant`` — by default a new plant of
        the run's env id with its options — so that ``act`` reads what it was trained on."""
        from stlc.training.envs import EnvFactory, for_evaluation, wrap

        if plant is None:   # a plant stlc cannot rebuild (its module gone) is a UsageError here
            from stlc.training.plant_source import from_run_json

            factory = EnvFactory(self.env_id)
            try:
                plant = factory.make_plant(factory.env_options(self.config))
            except UsageError as exc:
                raise from_run_json(exc) from None
        return wrap(plant, self.spec, for_evaluation(self.config), self.obs_scale)

    @property
    def agent_spec(self) -> Any:
        """The spec whose flags the agent reads: the run's spec tightened by its margins."""
        return self.config.agent_spec(self.spec)

    def controller(self) -> Any:
        """A :class:`~stlc.policy.controller.Controller` that builds ẑ from plant samples itself."""
        from stlc.policy.controller import Controller

        cfg = self.config
        return Controller(self.actor, self.agent_spec, d=cfg.d_sc_max + cfg.d_ca_max,
                          preprocess=cfg.preprocess, past_actions=cfg.past_actions,
                          obs_scale=self.obs_scale,
                          horizon=int(self.spec.horizon) if cfg.time_left_for(self.spec) else 0)


def _checkpoint(run: Path, which: Any) -> Any:
    from stlc.training import checkpoint

    which = str(which)
    if which == "latest":
        found = checkpoint.load_latest(run)   # a corrupt newest one names the last good one
        if found is None:
            raise UsageError(f"{run}: no complete checkpoint in {checkpoint.checkpoints_dir(run)}")
        return found
    return checkpoint.load(checkpoint.resolve(run, which))


def _spec(run: Path, info: dict[str, Any]) -> tuple[Any, str]:
    from stlc.training.run_dir import sha256_text, spec_file
    from stlc.training.run_setup import load_spec

    where = spec_file(run, info)
    spec, text = load_spec(where)
    if sha256_text(text) != info.get("spec_sha256"):
        raise UsageError(f"{where} has changed since {run} was trained (sha256 differs)")
    return spec, text


def _layers(weights: dict[str, Any], index: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """The deterministic policy's layers: the averaged actor where the run kept one
    (``actor_average > 0``, what its evaluations ran), else the actor."""
    net = "actor_average" if "actor_average.w0" in weights else "actor"
    layers: list[tuple[np.ndarray, np.ndarray]] = []
    while f"{net}.w{len(layers)}" in weights:
        i = len(layers)
        w, b = weights[f"{net}.w{i}"], weights[f"{net}.b{i}"]
        layers.append((w[index].detach().cpu().numpy().astype(np.float32),
                       b[index].detach().cpu().numpy().astype(np.float32)))
    if not layers:
        raise UsageError("the checkpoint holds no actor weights (actor.w0 missing)")
    return layers


def load_policy(run_dir: str | Path, checkpoint: str | int = "best", seed: int | None = None) -> Policy:
    """The deterministic policy of ``seed`` (default: the run's first) at ``checkpoint``.

    ``checkpoint`` is "best", "latest" or a step number; errors are :class:`UsageError` s naming
    what is available.  "best" is the evaluation with the best *mean* success over the run's
    seeds (one ``best/`` per run), so for one seed of a several-seed run a step number or a
    one-seed run (a sweep trial) may be the better choice.
    """
    from stlc.training import checkpoint as ckpt
    from stlc.training.run_dir import check_config_of_checkpoint, read_config, read_run_json

    run = Path(run_dir)
    info, cfg = read_run_json(run), read_config(run)
    seeds = [int(s) for s in info.get("seeds", [0])]
    chosen = seeds[0] if seed is None else seed
    if isinstance(chosen, bool) or not isinstance(chosen, (int, np.integer)) or chosen not in seeds:
        raise UsageError(f"seed {seed!r}: the run's seeds are {seeds}")
    ck = _checkpoint(run, checkpoint)
    ckpt.check_compatible(ck.meta, {k: info[k] for k in (
        "spec_sha256", "env_id", "observation_space", "action_space", "seeds") if k in info},
        ck.path.name, "load")
    check_config_of_checkpoint(ck.meta, cfg, run, ck.path.name)
    spec, text = _spec(run, info)
    space = info["action_space"]
    actor = Actor(_layers(ck.weights, seeds.index(int(chosen))),
                  np.asarray(space["low"], dtype=np.float64), np.asarray(space["high"], dtype=np.float64),
                  TraceError)
    if actor.obs_dim != int(info["obs_dim"]) or actor.act_dim != int(info["act_dim"]):
        raise UsageError(f"{ck.path.name}: actor sizes ({actor.obs_dim} -> {actor.act_dim}) differ from "
                         f"run.json ({info['obs_dim']} -> {info['act_dim']})")
    scale = info.get("obs_scale")
    return Policy(actor, spec, text, cfg, None if scale is None else tuple(scale), run,
                  ck.path.name, ck.step, int(chosen), str(info["env_id"]))
