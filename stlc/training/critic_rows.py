"""What the critic learns from: the replay rows of each env step, for the config's critic input.

Three critics, one object built from the config and the envs, so the session's loop only asks
for this step's rows: ``observation`` (the paper: the agent's own transition), a critic that
also reads the privileged vector (``critic_privileged``: the transition plus the true state), and
``plant`` (the default: the row of decision k − D relabelled to the state at which its action was
applied, :mod:`stlc.training.applied_state`).
"""
from __future__ import annotations

from typing import Any

import numpy as np

from stlc.errors import UsageError
from stlc.training.applied_state import Row


class CriticRows:
    """``rows(obs, action, reward, res)``: the rows one env step gives (possibly none, late ones
    first for the plant critic); ``dim``: the width of the critic's extra input (0: none)."""

    def __init__(self, config: Any, envs: Any, n_lanes: int, obs_dim: int, act_dim: int,
                 custom_agent: bool = False) -> None:
        self.dim = _privileged_dim(config, envs, custom_agent)
        self.applied: Any = None
        if config.critic_input == "plant":
            from stlc.env.privileged import DELAY_ENTRIES
            from stlc.training.applied_state import AppliedInputRows, AppliedStateRows

            self.dim -= DELAY_ENTRIES   # the critic reads the plant's state and flags, not the delays
            if config.delay_model == "fixed":
                self.applied = AppliedStateRows(n_lanes, config.d_sc + config.d_ca, obs_dim, act_dim, self.dim)
            else:   # delays that change: credit the decision the τd-MDP reports as applied
                self.applied = AppliedInputRows(n_lanes, config.d_sc_max + config.d_ca_max, obs_dim,
                                                act_dim, self.dim)
        self.priv: np.ndarray | None = None   # the lanes' current privileged vectors

    def reset(self, envs: Any, every_lane: bool) -> None:
        """After the lanes' reset: their privileged vectors; a fresh start of every lane (or a
        resume) drops the plant critic's pending rows."""
        if self.dim:
            self.priv = envs.privileged()
        if self.applied is not None and every_lane:
            self.applied.clear()

    def rows(self, obs: np.ndarray, action: np.ndarray, reward: np.ndarray, res: Any) -> list[Row | tuple[Any, ...]]:
        """This step's rows, each (obs, act, rew, next_obs, terminated, truncated, priv, next_priv)
        with priv None where the critic reads no privileged vector."""
        if self.applied is not None:
            rows: list[Row | tuple[Any, ...]] = list(self.applied.push(
                obs, action, reward, res.obs, res.terminated, res.truncated, self.priv, res.privileged, res.applied))
            self.priv = res.privileged
            return rows
        if self.dim:
            row = (obs, action, reward, res.obs, res.terminated, res.truncated, self.priv, res.privileged)
            self.priv = res.privileged          # rows of finished lanes are replaced at their reset
            return [row]
        return [(obs, action, reward, res.obs, res.terminated, res.truncated, None, None)]


def _privileged_dim(config: Any, envs: Any, custom_agent: bool) -> int:
    """The privileged vectors' width (``critic_privileged``, ``critic_input = "plant"``); 0 when the
    critic needs none; the plain-only switches checked."""
    for switch in ("critic_privileged", "critic_layernorm"):
        if getattr(config, switch) and config.learner != "plain" and not custom_agent:
            raise UsageError(f"{switch} is built on the plain learner only: set learner = \"plain\" "
                             "(the fast SACAgent has no such critic)")
    if not config.wants_privileged():
        return 0
    dim = int(getattr(envs, "privileged_dim", 0))
    if dim == 0:
        switch, off = (("critic_privileged", "critic_privileged = false") if config.critic_privileged
                       else ("critic_input = \"plant\"", "critic_input = \"observation\""))
        raise UsageError(f"{switch} needs the τd-MDP built by stlc (a plant and a spec); "
                         f"these envs report no privileged vector\nhint: give train() the plant "
                         f"and the spec, or set {off} (the critic on the agent's observation)")
    return dim
