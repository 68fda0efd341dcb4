"""Training configuration: one frozen dataclass; its defaults are the best measured combination.

The defaults are the paper's SAC (Sections IV–V: networks, learning rate, γ, β, …) with the
changes that beat it on the paper's task (``examples/beyond_paper``): the authors' warm-up and
update order, the plant critic, two critic steps per actor step, the slowly averaged actor, a
buffer that keeps every step, the reward shaped toward what the window lacks with a bonus for room,
4-step returns and pink exploration noise.  The presets ``paper`` and ``authors`` pin the paper's
algorithm.

Loadable from TOML (``[train]`` table or top level) and overridable from the
command line; the resolved config is saved with every run as ``config.toml``.  Each field's
paper value and the measurement behind its default: docs/config.md.
"""
from __future__ import annotations

import dataclasses
import math
import sys
from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from stlc.errors import UsageError

if sys.version_info >= (3, 11):
    import tomllib
else:  # Python 3.10: the same parser as the tomli backport (a declared dependency there)
    import tomli as tomllib


@dataclass(frozen=True)
class TrainConfig:
    """SAC on the τd-MDP (paper, Algorithm 2 and Sec. V), in six groups: the paper's SAC, the task,
    stlc's method, the run, its execution, and experimental switches (off).  One or two lines per
    field here; the paper's values and the evidence for each default: docs/config.md#<field>."""

    # ── The paper's SAC (Algorithm 2, Sec. V) ──────────────────────────────────────────────────
    hidden: int = 128
    """Units in each of the two hidden layers of actor and critics (paper: 256; stlc: 128, the same
    env steps to success at 2.1× the env-steps/s)."""
    buffer_size: int = 300_000
    """Replay buffer capacity (paper: 1e5; stlc: 3e5, so a 300k-step run forgets nothing)."""
    batch_size: int = 64
    """Mini-batch size I (paper: 64)."""
    lr: float = 3e-4
    """Adam learning rate of actor, critics and temperature (paper: 3e-4)."""
    tau_soft: float = 0.01
    """Soft target update rate ξ (paper: 0.01)."""
    gamma: float = 0.99
    """Discount factor γ (paper: 0.99)."""
    target_entropy: float | None = None
    """Entropy target H_0; None: −dim(U) (paper: −2 for the robot)."""
    alpha_init: float = 1.0
    """Initial entropy temperature α_0 (paper: 1)."""
    beta: float = 100.0
    """β of the STL reward R_z, the sharpness of its soft min/max (paper: 100)."""
    preprocess: bool = True
    """The preprocessed state ẑ (flags of Definition 2) instead of the raw window z."""
    past_actions: bool = True
    """Past actions a^d in the state (the τd-MDP); False: the τ-MDP ablation."""

    # ── The task and its delays ────────────────────────────────────────────────────────────────
    d_sc: int = 3
    """True sensor-to-controller delay, in steps (unknown to the agent)."""
    d_ca: int = 4
    """True controller-to-actuator delay, in steps (unknown to the agent)."""
    d_sc_max: int = 5
    """Known bound on d_sc."""
    d_ca_max: int = 5
    """Known bound on d_ca."""
    delay_model: str = "fixed"
    """``fixed``: d_sc and d_ca (the paper); ``episode``: drawn from [0, bound] at each reset;
    ``step``: redrawn every decision, the newest packet wins (``stlc.env.delays``)."""
    env_options: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    """Keyword arguments of the plant (``gym.make(env, **env_options)``), over the plant's own
    ``stlc_env_options`` for the preset; config.toml keeps what the plant got."""
    reset_options: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    """Options of every reset (``env.reset(options=…)``), i.e. the task's initial states, e.g.
    ``{x_init = 0.3, y_init = 0.5}`` for Pendulum-v1, ``{state = [x, y, θ]}`` for the robot."""
    obs_scale: str = "auto"
    """What the agent sees, (x − shift)/scale: ``auto`` (the plant's declared scaling, else its finite
    bounds onto [−1, 1], else the spec's constants), ``plant``, ``none``, or ``"SHIFT;SCALE"``."""

    # ── stlc's method: the defaults' additions, each adopted on a measurement ──────────────────
    learning_starts: int = 10_000
    """Random-action steps before updates begin (paper text: 0; the authors' code and stlc: 10,000)."""
    update_order: str = "sequential"
    """``joint``: one Adam step on all losses (Algorithm 2's line); ``sequential``: critic, then actor,
    then α (the authors' code, SB3; stlc, which ``policy_delay`` needs)."""
    alpha_loss: str = "log_alpha"
    """``alpha``: J = α·(−log π − H_0) (the paper); ``log_alpha``: J = log α·(…) (the authors' code, SB3,
    stlc): the same fixed point."""
    updates_per_step: int = 2
    """Gradient updates per environment step (paper: 1; stlc: 2, with ``policy_delay = 2``)."""
    policy_delay: int = 2
    """Actor and α step on every ``policy_delay``-th update only, the critics on every one (TD3's
    delayed update; paper: 1; stlc: 2)."""
    critic_input: str = "auto"
    """``observation``: the critics read ẑ (the paper); ``plant``: the plant's state and flags where the
    action applies (BPQL's β-critic); ``auto`` (stlc): ``plant`` where stlc builds the τd-MDP."""
    n_step: int = 4
    """n-step returns, truncated at episode ends (paper: 1; stlc: 4)."""
    actor_average: float = 0.0001
    """Polyak rate of the averaged actor that evaluation and export use, exploration keeps the live one
    (paper: 0, the live actor; stlc: 1e-4, ≈ 10k updates)."""
    noise_beta: float = 1.0
    """Colour of the exploration noise, power ∝ 1/f^β per episode: 0 white (the paper), 1 pink (stlc),
    2 red (``stlc.training.exploration``)."""
    spec_margin: float = 0.02
    """Robustness margin the agent's flags and reward are tightened by, in ``spec_units`` (0: the spec
    itself, the paper); success and ρ are always judged on the spec as written."""
    spec_units: Any = "auto"
    """Units of the margins and the shaping: ``auto`` (each predicate's span over the signals' ranges,
    resolved into ``[[low, high], …]`` at the start), ``none`` (the spec's own, the paper), or a list."""
    spec_margin_mode: str = "bonus"
    """``replace``: learn the tightened spec only; ``bonus`` (stlc): the reward is the mean of the spec's
    R_z and its tightening's, a window that keeps the spec earns half."""
    reward_shaping: str = "auto"
    """Potential-based shaping of the training reward: ``none`` (the paper), ``robustness``
    (experimental: lost), ``unmet`` (the pull toward what the window lacks), ``auto`` (stlc: unmet)."""
    shaping_scale: float = 1.0
    """Size of the shaping potential per sub-formula."""
    shaping_rho_scale: float = 0.4
    """Robustness at which a sub-formula's pull saturates, in ``spec_units`` (0.4 of its span)."""
    shaping_and: str = "sum"
    """How the ``unmet`` potential combines sub-formulae under ∧: ``sum`` (stlc) or ``min``
    (experimental: lost); ∨ is always max."""
    shaping_discount: str = "none"
    """``gamma``: γΦ(z′) − Φ(z), policy-invariant (Ng et al. 1999); ``none`` (stlc, chosen on the benchmark,
    its paper-task confirmation running): Φ(z′) − Φ(z), plus a lasting cost (1 − γ)·Φ(z′) of what is missing."""
    horizon_end: str = "auto"
    """The step at the spec's horizon T: ``terminal`` (not bootstrapped), ``truncate`` (the paper), or
    ``auto`` (stlc: ``terminal`` where T ≤ 1/(1 − γ), else ``truncate``)."""
    plant_termination: str = "failure"
    """A plant's own ``terminated``: ``failure`` (stlc: the last reward adds γ/(1 − γ)·R_z(unmet)), or
    ``end`` (the paper, whose plant never terminates)."""
    time_left: bool | str = "auto"
    """(T − k)/T in the agent's and plant critic's state (Pardo et al. 2018): ``true``, ``false``, ``auto``
    (stlc: on where one window decides the episode, its deadlines absolute steps; off elsewhere)."""

    # ── Run and evaluation ─────────────────────────────────────────────────────────────────────
    steps: int = 300_000
    """Environment steps to train for (paper: 6e5)."""
    eval_every: int = 10_000
    """Evaluate the deterministic policy every this many steps (paper: 10,000)."""
    eval_episodes: int = 100
    """Fixed initial states per evaluation (paper: 100)."""
    eval_seed: int = 12345
    """Seed of the evaluation's initial states (the same at every evaluation)."""
    checkpoint_every: int = 50_000
    """Checkpoint at the first episode boundary past each multiple of this (also at the end, on Ctrl-C)."""
    keep_checkpoints: int = 3
    """Newest checkpoints kept (``best`` is kept besides them)."""
    tensorboard: bool = False
    """Also log each evaluation to DIR/tensorboard (the ``stlc[tensorboard]`` extra)."""
    preset: str = ""
    """The preset these values started from (``paper``, ``authors``; empty: stlc's defaults)."""

    # ── Execution: where and how fast; what is learned stays the same ──────────────────────────
    device: str = "cpu"
    """Torch device: cpu or cuda."""
    threads: int = 0
    """torch.set_num_threads; 0: the faster of 1 and all cores, timed at the start (run.json keeps it)."""
    flush_denormal: bool = True
    """Flush subnormal floats to zero while training (x86 is up to ~100× slower on them); may change
    on resume."""
    learner: str = "fast"
    """``fast``: the batched SAC with hand-written gradients; ``plain``: the autograd reference
    (slower, easiest to change); the same update, tested equal."""

    # ── Experimental: never screened or lost; off, kept so committed results reload ────────────
    alpha_min: float = 0.0
    """Floor on α (log α clamped after each step); lost in the screen (0 of 3 seeds)."""
    critic_privileged: bool = False
    """Asymmetric critics reading the simulator's privileged vector (Pinto et al. 2018); never
    screened, plain learner only."""
    critic_layernorm: bool = False
    """LayerNorm after the critics' hidden layers (DroQ); never screened, plain learner only."""
    spec_time_margin: int = 0
    """Slack in time, in steps, of the agent's spec (F[ts+k,te], G[ts−k,te]); lost (it delayed learning)."""

    def delays(self) -> dict[str, Any]:
        """The τd-MDP's delay arguments for this config (see :attr:`delay_model`)."""
        if self.delay_model == "fixed":
            return {"d_sc": self.d_sc, "d_ca": self.d_ca, "delay_model": None}
        ranges = {"d_sc": (0, self.d_sc_max), "d_ca": (0, self.d_ca_max)}
        return {**ranges, "delay_model": "step" if self.delay_model == "step" else None}

    def wants_privileged(self) -> bool:
        """Whether training needs the τd-MDP's privileged vectors (``info["privileged"]``)."""
        return self.critic_privileged or self.critic_input in ("plant", "auto")

    def resolve_critic_input(self, privileged_dim: int) -> TrainConfig:
        """``critic_input = "auto"`` made definite for envs whose privileged vectors are
        ``privileged_dim`` wide (0: a ready-made env, which reports none); other values unchanged."""
        if self.critic_input != "auto":
            return self
        plant = privileged_dim > 0 and not self.critic_privileged
        return self.replace(critic_input="plant" if plant else "observation")

    def shaping_potential(self) -> str | None:
        """The shaping potential a τd-MDP that stlc builds uses (``stlc.env.shaping``): ``window``,
        ``unmet`` (also what ``auto`` is there), or None for the bare R_z."""
        return {"none": None, "robustness": "window"}.get(self.reward_shaping, "unmet")

    def shaping_gamma(self) -> float:
        """The discount of the shaping's potential difference (``shaping_discount``)."""
        return self.gamma if self.shaping_discount == "gamma" else 1.0

    def failure_discount(self) -> float | None:
        """γ where a plant's termination is a lasting failure (``plant_termination``), else None."""
        return self.gamma if self.plant_termination == "failure" else None

    def horizon_end_for(self, horizon: int) -> str:
        """``horizon_end`` made definite for a spec of horizon T (``auto``: see the field)."""
        if self.horizon_end != "auto":
            return self.horizon_end
        within = horizon * (1.0 - self.gamma) <= 1.0 + 1e-9    # T ≤ 1/(1 − γ), 1 − 0.99 rounded up
        return "terminal" if within else "truncate"

    def time_left_for(self, spec: Any) -> bool:
        """``time_left`` made definite for ``spec`` (``auto``: see the field)."""
        from stlc.env.first_window import resolve_time_left

        return resolve_time_left(self.time_left, int(spec.tau), int(spec.horizon))

    def signal_ranges(self) -> Any:
        """The resolved ``spec_units`` as the τd-MDP takes them: (low, high) per signal, or None for
        the spec's own units (``none``; ``auto`` before a run has resolved it, which
        :func:`stlc.training.spec_units.resolve` does)."""
        return None if isinstance(self.spec_units, str) else [tuple(r) for r in self.spec_units]

    def units_spec(self, spec: Any) -> Any:
        """``spec`` in the units of the margins (``spec_units``): what the margins tighten."""
        return spec.normalized(self.signal_ranges())

    def agent_spec(self, spec: Any) -> Any:
        """The spec the agent learns under this config: ``spec`` tightened by the margins."""
        return self.units_spec(spec).tightened(self.spec_margin, self.spec_time_margin, self.spec_margin_mode)

    def resolved_target_entropy(self, act_dim: int) -> float:
        return float(-act_dim) if self.target_entropy is None else float(self.target_entropy)

    def replace(self, **changes: Any) -> TrainConfig:
        return validate(dataclasses.replace(self, **changes))

    def to_dict(self) -> dict[str, Any]:
        out = {k: v for k, v in dataclasses.asdict(self).items() if v is not None}
        for name in TABLE_FIELDS:
            out[name] = dict(getattr(self, name))
        return out


TABLE_FIELDS = ("env_options", "reset_options")
"""The config fields that are tables: a later layer (a preset, a file, a variant) merges into them
key by key instead of replacing them."""

PRESETS: dict[str, dict[str, Any]] = {
    "paper": {"hidden": 256, "buffer_size": 100_000, "batch_size": 64, "lr": 3e-4, "tau_soft": 0.01,
              "gamma": 0.99, "target_entropy": None, "alpha_init": 1.0, "beta": 100.0,
              "spec_margin": 0.0, "spec_units": "none", "spec_time_margin": 0, "spec_margin_mode": "replace",
              "learning_starts": 0, "updates_per_step": 1, "policy_delay": 1, "update_order": "joint",
              "alpha_loss": "alpha", "env_options": {}, "obs_scale": "plant", "delay_model": "fixed",
              "n_step": 1, "alpha_min": 0.0, "reward_shaping": "none", "shaping_discount": "gamma",
              "critic_privileged": False,
              "critic_layernorm": False, "critic_input": "observation", "actor_average": 0.0,
              "noise_beta": 0.0, "horizon_end": "truncate", "time_left": False, "plant_termination": "end",
              "preprocess": True, "past_actions": True},
    "authors": {"learning_starts": 10_000, "update_order": "sequential",
                "alpha_loss": "log_alpha", "env_options": {}},
}
"""Named starting points.  ``paper``: the text of Sections IV–V (Algorithm 2, Eq. (example)); it
pins every field of the algorithm (all but :data:`RUN_SETTINGS`), so it stays the paper's whatever
stlc's defaults become.  ``authors``: what their published code runs (pondbooks/STL_SAC_NCSs_Ver2),
on top of ``paper`` (:data:`PRESET_BASES`): a 10,000-step random warm-up, the sequential SB3-style
update with the loss on log α (and, the robot's own option for this preset, its heading wrapped
to [−π, π))."""
PRESET_BASES: dict[str, str] = {"authors": "paper"}
"""The preset each preset is laid over (none: stlc's defaults)."""
RUN_SETTINGS = frozenset({
    "steps", "eval_every", "eval_episodes", "eval_seed", "checkpoint_every", "keep_checkpoints",
    "d_sc", "d_ca", "d_sc_max", "d_ca_max", "device", "threads",
    "flush_denormal", "tensorboard", "reset_options", "learner", "shaping_scale",
    "shaping_rho_scale", "shaping_and", "preset"})
"""The fields a preset leaves to the user: the run's length, evaluation and checkpoints, the task
(the delays and their bounds, the initial states), the execution (device, threads, the learner:
both run the same update) and the shaping's sizes (inert while a preset's ``reward_shaping`` is
``none``)."""
_CHOICES = {"update_order": ("joint", "sequential"), "alpha_loss": ("alpha", "log_alpha"),
            "delay_model": ("fixed", "episode", "step"), "reward_shaping": ("none", "robustness", "unmet", "auto"),
            "shaping_and": ("min", "sum"), "shaping_discount": ("gamma", "none"),
            "learner": ("fast", "plain"), "critic_input": ("observation", "plant", "auto"),
            "spec_margin_mode": ("replace", "bonus"), "horizon_end": ("truncate", "terminal", "auto"),
            "plant_termination": ("failure", "end")}


_POSITIVE_INT = ("steps", "hidden", "buffer_size", "batch_size", "updates_per_step", "policy_delay", "n_step",
                 "eval_every", "eval_episodes", "checkpoint_every", "keep_checkpoints")
_NONNEG_INT = ("learning_starts", "d_sc", "d_ca", "d_sc_max", "d_ca_max", "threads",
               "spec_time_margin")


def validate(cfg: TrainConfig) -> TrainConfig:
    """Reject impossible values with messages that name the field."""
    for name in _POSITIVE_INT:
        if getattr(cfg, name) <= 0:
            raise UsageError(f"config: {name} must be > 0, got {getattr(cfg, name)}")
    for name in _NONNEG_INT:
        if getattr(cfg, name) < 0:
            raise UsageError(f"config: {name} must be >= 0, got {getattr(cfg, name)}")
    for name in ("lr", "beta", "alpha_init", "shaping_scale", "shaping_rho_scale"):
        value = getattr(cfg, name)
        if not (math.isfinite(value) and value > 0):
            raise UsageError(f"config: {name} must be a positive finite number, got {value}")
    if not 0 < cfg.tau_soft <= 1:
        raise UsageError(f"config: tau_soft must be in (0, 1], got {cfg.tau_soft}")
    if not 0 <= cfg.gamma < 1:
        raise UsageError(f"config: gamma must be in [0, 1), got {cfg.gamma}")
    if cfg.d_sc > cfg.d_sc_max:
        raise UsageError(f"config: d_sc = {cfg.d_sc} exceeds its bound d_sc_max = {cfg.d_sc_max}")
    te = cfg.target_entropy
    if te is not None and (isinstance(te, bool) or not isinstance(te, (int, float)) or not math.isfinite(te)):
        raise UsageError(f"config: target_entropy must be a finite number (or absent: −dim U), got {te!r}")
    for switch in ("critic_privileged", "critic_layernorm"):
        if getattr(cfg, switch, False) and cfg.learner != "plain":
            raise UsageError(f"config: {switch} is built on the plain learner only: "
                             "set learner = \"plain\" (the fast SACAgent has no such critic)")
    for name, choices in _CHOICES.items():
        if getattr(cfg, name) not in choices:
            raise UsageError(f"config: {name} must be one of {', '.join(choices)}; "
                             f"got {getattr(cfg, name)!r}")
    if cfg.preset and cfg.preset not in PRESETS:
        raise UsageError(f"config: unknown preset {cfg.preset!r}; known presets: {', '.join(PRESETS)}")
    for name in TABLE_FIELDS:
        table = getattr(cfg, name)
        if not isinstance(table, Mapping) or not all(isinstance(k, str) for k in table):
            raise UsageError(f"config: {name} must be a table of name = value, got {table!r}")
        for key, value in table.items():
            if not _toml_able(value):
                raise UsageError(f"config: {name}.{key} must be a boolean, number, string or a list or "
                                 f"table of those (what config.toml can hold), got {value!r}")
    if cfg.d_ca > cfg.d_ca_max:
        raise UsageError(f"config: d_ca = {cfg.d_ca} exceeds its bound d_ca_max = {cfg.d_ca_max}")
    if not (math.isfinite(cfg.alpha_min) and 0 <= cfg.alpha_min <= cfg.alpha_init):
        raise UsageError(f"config: alpha_min must be in [0, alpha_init = {cfg.alpha_init}], got {cfg.alpha_min}")
    if not (math.isfinite(cfg.noise_beta) and 0 <= cfg.noise_beta <= 2):
        raise UsageError(f"config: noise_beta must be in [0, 2] (0 white, 1 pink, 2 red), got {cfg.noise_beta}")
    if not (math.isfinite(cfg.actor_average) and 0 <= cfg.actor_average < 1):
        raise UsageError(f"config: actor_average must be in [0, 1) (0: off), got {cfg.actor_average}")
    if cfg.critic_input == "plant" and cfg.critic_privileged:
        raise UsageError("config: critic_input = \"plant\" and critic_privileged are two different critics; "
                         "choose one")
    if not (math.isfinite(cfg.spec_margin) and cfg.spec_margin >= 0):
        raise UsageError(f"config: spec_margin must be a finite number >= 0 (0: the spec itself), "
                         f"got {cfg.spec_margin}")
    if cfg.policy_delay > 1 and cfg.update_order != "sequential":
        raise UsageError(f"config: policy_delay = {cfg.policy_delay} needs update_order = \"sequential\" "
                         "(the joint update steps the actor and the critics as one)")
    if cfg.n_step > cfg.buffer_size:
        raise UsageError(f"config: n_step = {cfg.n_step} exceeds buffer_size = {cfg.buffer_size}")
    if cfg.batch_size > cfg.buffer_size:
        raise UsageError(f"config: batch_size = {cfg.batch_size} exceeds buffer_size = {cfg.buffer_size} "
                         "(a batch would repeat rows of a buffer smaller than itself)")
    return cfg


def preset(name: str) -> TrainConfig:
    """The config of a named preset (see :data:`PRESETS`)."""
    if name not in PRESETS:
        raise UsageError(f"unknown preset {name!r}; known presets: {', '.join(PRESETS)}")
    if name in PRESET_BASES:
        base = preset(PRESET_BASES[name])
    else:  # a preset's own tables are whole: the defaults' keys do not leak into them
        empty: dict[str, Any] = {t: {} for t in TABLE_FIELDS if t in PRESETS[name]}
        base = dataclasses.replace(TrainConfig(), **empty)
    return _overlay({**PRESETS[name], "preset": name}, base)


def from_mapping(values: Mapping[str, Any], base: TrainConfig | None = None) -> TrainConfig:
    """Overlay ``values`` on ``base`` (default config), checking names and types.

    A ``preset`` key first replaces ``base`` by that preset, then the other keys apply on top,
    so a saved config.toml (preset name plus every resolved field) reloads to itself.
    """
    if values.get("preset"):
        if not isinstance(values["preset"], str):
            raise UsageError(f"config: preset must be a name, got {values['preset']!r}")
        base = preset(values["preset"])
        values = {k: v for k, v in values.items() if k != "preset"}
    return _overlay(values, base or TrainConfig())


def _plain_scalar(value: Any) -> Any:
    """numpy scalars and arrays (``np.float64(1e-3)``, an initial state ``np.array([1, 2, .5])``
    from a user's script) as the Python numbers and lists they are, tuples as lists, so the saved
    config.toml is TOML (not ``array([1. , 2. , 0.5])``) and reloads equal to the config."""
    if type(value).__module__ == "numpy" and hasattr(value, "tolist"):
        return value.tolist()
    if isinstance(value, Mapping):
        return {k: _plain_scalar(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain_scalar(v) for v in value]
    return value


def _spec_units(value: Any) -> Any:
    """``spec_units`` checked: ``auto``, ``none`` or a list of [low, high] pairs, low < high, finite."""
    if value in ("auto", "none"):
        return value
    ok = isinstance(value, list) and value and all(
        isinstance(r, list) and len(r) == 2 and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                    and math.isfinite(v) for v in r) and r[0] < r[1]
        for r in value)
    if not ok:
        raise UsageError(f"config: spec_units must be \"auto\", \"none\" or a list of [low, high] pairs "
                         f"(one per signal, low < high), got {value!r}")
    return [[float(lo), float(hi)] for lo, hi in value]


def _time_left(value: Any) -> bool | str:
    """``time_left`` checked: true, false or ``auto``."""
    if isinstance(value, bool) or value == "auto":
        return value   # type: ignore[no-any-return]
    raise UsageError(f"config: time_left must be true, false or \"auto\", got {value!r}")


_OWN_CHECK = {"spec_units": _spec_units, "time_left": _time_left}
"""Fields whose values are not of their default's type alone: each checks its own."""


def _typed(name: str, value: Any, default: Any) -> Any:
    """``value`` checked against the type of the field's ``default`` (an int where a float is, too)."""
    if isinstance(default, bool) and not isinstance(value, bool):
        raise UsageError(f"config: {name} must be true or false, got {value!r}")
    if isinstance(default, int) and not isinstance(default, bool):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        if not isinstance(value, int) or isinstance(value, bool):
            raise UsageError(f"config: {name} must be an integer, got {value!r}")
    if isinstance(default, float) and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if isinstance(default, str) and not isinstance(value, str):
        raise UsageError(f"config: {name} must be a string, got {value!r}")
    return value


def _toml_able(value: Any) -> bool:
    """Whether config.toml can hold ``value``: booleans, numbers, strings, lists and tables of those."""
    if isinstance(value, (bool, int, float, str)):
        return True
    if isinstance(value, list):
        return all(_toml_able(v) for v in value)
    return isinstance(value, Mapping) and all(isinstance(k, str) and _toml_able(v) for k, v in value.items())


def _overlay(values: Mapping[str, Any], base: TrainConfig) -> TrainConfig:
    known = {f.name: f for f in fields(TrainConfig)}
    changes: dict[str, Any] = {}
    for key, value in values.items():
        name = key.replace("-", "_")
        value = _plain_scalar(value)
        if name not in known:
            close = ", ".join(sorted(known))
            raise UsageError(f"config: unknown key {key!r}; known keys: {close}")
        own = _OWN_CHECK.get(name)   # fields of more than one type check themselves
        value = own(value) if own else _typed(name, value, getattr(base, name))
        if name in TABLE_FIELDS:
            if not isinstance(value, Mapping):
                raise UsageError(f"config: {name} must be a table of name = value, got {value!r}")
            value = {**getattr(base, name), **value}
        changes[name] = value
    return validate(dataclasses.replace(base, **changes))


def read_toml(path: str | Path, kind: str = "config file") -> dict[str, Any]:
    """A TOML file as a dict; a missing or malformed file is a message naming it."""
    path = Path(path)
    try:
        data: dict[str, Any] = tomllib.loads(path.read_text(encoding="utf-8"))
        return data
    except FileNotFoundError:
        raise UsageError(f"{kind} {path} not found") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise UsageError(f"{kind} {path} is not valid TOML: {exc}") from None


def load_toml(path: str | Path, base: TrainConfig | None = None) -> TrainConfig:
    """Read a TOML config (top-level keys or a ``[train]`` table)."""
    data = read_toml(path)
    return from_mapping(data.get("train", data), base)


def toml_value(raw: str) -> Any:
    """One ``--set KEY=VALUE`` value: TOML when it parses (``64``, ``true``, ``"x"``), else the
    bare word as a string, so ``--set device=cuda`` needs no quotes."""
    try:
        return tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        return raw


def toml_text(value: Any) -> str:
    """One value as TOML: booleans, numbers, strings, lists and inline tables of those."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{_toml_key(k)} = {toml_text(v)}" for k, v in value.items()) + "}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_text(v) for v in value) + "]"
    if isinstance(value, float) and not math.isfinite(value):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
    return repr(value)


def _toml_key(key: str) -> str:
    bare = key and all(c.isascii() and (c.isalnum() or c in "_-") for c in key)
    return key if bare else toml_text(key)


def dump_toml(cfg: TrainConfig) -> str:
    """The resolved config as TOML text (saved with each run)."""
    lines = ["[train]"]
    for key, value in cfg.to_dict().items():
        lines.append(f"{key} = {toml_text(value)}")
    return "\n".join(lines) + "\n"
