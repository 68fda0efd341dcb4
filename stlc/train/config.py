"""Training configuration: one frozen dataclass, the paper's values as defaults.

Loadable from TOML (``[train]`` table or top level) and overridable from the
command line; the resolved config is saved with every run as ``config.toml``.
"""
from __future__ import annotations

import dataclasses
import math
import sys
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any, Mapping

from stlc.errors import UsageError

if sys.version_info >= (3, 11):
    import tomllib
else:  # Python 3.10: the same parser as the tomli backport (a declared dependency there)
    import tomli as tomllib


@dataclass(frozen=True)
class TrainConfig:
    """SAC on the τd-MDP (paper, Algorithm 2 and Sec. V)."""

    steps: int = 600_000
    """Environment steps to train for (paper: 6e5)."""
    hidden: int = 256
    """Units in each of the two hidden layers of actor and critics."""
    buffer_size: int = 100_000
    """Replay buffer capacity (paper: 1e5)."""
    batch_size: int = 64
    """Mini-batch size I (paper: 64)."""
    lr: float = 3e-4
    """Adam learning rate for actor, critics and temperature."""
    tau_soft: float = 0.01
    """Soft target update rate ξ."""
    gamma: float = 0.99
    """Discount factor γ."""
    target_entropy: float | None = None
    """Entropy target H_0; None means −dim(U) (paper: −2 for the robot)."""
    alpha_init: float = 1.0
    """Initial entropy temperature α_0."""
    beta: float = 100.0
    """STL reward parameter β."""
    learning_starts: int = 0
    """Random-action steps before updates begin (paper text: 0; authors' code: 10,000)."""
    updates_per_step: int = 1
    """Gradient updates per environment step."""
    eval_every: int = 10_000
    """Evaluate the deterministic policy every this many steps (paper: 10,000)."""
    eval_episodes: int = 100
    """Fixed initial states per evaluation (paper: 100)."""
    eval_seed: int = 12345
    """Seed of the fixed evaluation initial states (same at every evaluation)."""
    checkpoint_every: int = 50_000
    """Checkpoint at the first episode boundary past each multiple of this (also at the end, on Ctrl-C)."""
    keep_checkpoints: int = 3
    """Newest checkpoints kept (``best`` is kept besides them)."""
    d_sc: int = 3
    """True sensor-to-controller delay (unknown to the agent)."""
    d_ca: int = 4
    """True controller-to-actuator delay (unknown to the agent)."""
    d_sc_max: int = 5
    """Known bound on d_sc."""
    d_ca_max: int = 5
    """Known bound on d_ca."""
    preprocess: bool = True
    """Use the preprocessed state ẑ (flags) instead of the raw window z."""
    past_actions: bool = True
    """Include past actions a^d (τd-MDP); False gives the τ-MDP ablation."""
    device: str = "cpu"
    """Torch device: cpu or cuda."""
    threads: int = 0
    """torch.set_num_threads; 0 keeps torch's default."""
    tensorboard: bool = False
    """Also log each evaluation to DIR/tensorboard (needs the `stlc[tensorboard]` extra)."""

    def resolved_target_entropy(self, act_dim: int) -> float:
        return float(-act_dim) if self.target_entropy is None else float(self.target_entropy)

    def replace(self, **changes: Any) -> "TrainConfig":
        return validate(dataclasses.replace(self, **changes))

    def to_dict(self) -> dict[str, Any]:
        return {k: v for k, v in dataclasses.asdict(self).items() if v is not None}


_POSITIVE_INT = ("steps", "hidden", "buffer_size", "batch_size", "updates_per_step",
                 "eval_every", "eval_episodes", "checkpoint_every", "keep_checkpoints")
_NONNEG_INT = ("learning_starts", "d_sc", "d_ca", "d_sc_max", "d_ca_max", "threads")


def validate(cfg: TrainConfig) -> TrainConfig:
    """Reject impossible values with messages that name the field."""
    for name in _POSITIVE_INT:
        if getattr(cfg, name) <= 0:
            raise UsageError(f"config: {name} must be > 0, got {getattr(cfg, name)}")
    for name in _NONNEG_INT:
        if getattr(cfg, name) < 0:
            raise UsageError(f"config: {name} must be >= 0, got {getattr(cfg, name)}")
    for name in ("lr", "beta", "alpha_init"):
        value = getattr(cfg, name)
        if not (math.isfinite(value) and value > 0):
            raise UsageError(f"config: {name} must be a positive finite number, got {value}")
    if not 0 < cfg.tau_soft <= 1:
        raise UsageError(f"config: tau_soft must be in (0, 1], got {cfg.tau_soft}")
    if not 0 <= cfg.gamma < 1:
        raise UsageError(f"config: gamma must be in [0, 1), got {cfg.gamma}")
    if cfg.d_sc > cfg.d_sc_max:
        raise UsageError(f"config: d_sc = {cfg.d_sc} exceeds its bound d_sc_max = {cfg.d_sc_max}")
    if cfg.d_ca > cfg.d_ca_max:
        raise UsageError(f"config: d_ca = {cfg.d_ca} exceeds its bound d_ca_max = {cfg.d_ca_max}")
    return cfg


def from_mapping(values: Mapping[str, Any], base: TrainConfig | None = None) -> TrainConfig:
    """Overlay ``values`` on ``base`` (default config), checking names and types."""
    base = base or TrainConfig()
    known = {f.name: f for f in fields(TrainConfig)}
    changes: dict[str, Any] = {}
    for key, value in values.items():
        name = key.replace("-", "_")
        if name not in known:
            close = ", ".join(sorted(known))
            raise UsageError(f"config: unknown key {key!r}; known keys: {close}")
        default = getattr(base, name)
        if isinstance(default, bool) and not isinstance(value, bool):
            raise UsageError(f"config: {name} must be true or false, got {value!r}")
        if isinstance(default, int) and not isinstance(default, bool):
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            if not isinstance(value, int) or isinstance(value, bool):
                raise UsageError(f"config: {name} must be an integer, got {value!r}")
        if isinstance(default, float) and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        changes[name] = value
    return validate(dataclasses.replace(base, **changes))


def load_toml(path: str | Path, base: TrainConfig | None = None) -> TrainConfig:
    """Read a TOML config (top-level keys or a ``[train]`` table)."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise UsageError(f"config file {path} not found") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise UsageError(f"config file {path} is not valid TOML: {exc}") from None
    return from_mapping(data.get("train", data), base)


def toml_value(raw: str) -> Any:
    """One ``--set KEY=VALUE`` value: TOML when it parses (``64``, ``true``, ``"x"``), else the
    bare word as a string, so ``--set device=cuda`` needs no quotes."""
    try:
        return tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        return raw


def dump_toml(cfg: TrainConfig) -> str:
    """The resolved config as TOML text (saved with each run)."""
    lines = ["[train]"]
    for key, value in cfg.to_dict().items():
        if isinstance(value, bool):
            text = "true" if value else "false"
        elif isinstance(value, str):
            text = '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
        else:
            text = repr(value)
        lines.append(f"{key} = {text}")
    return "\n".join(lines) + "\n"
