"""The lines a training run prints before its first step: what it trains on, and how to change it.

Each says one decision stlc made for the user (the margins and their units, how the horizon
ends an episode, the warm-up, the shaping, the observations' scaling) and names the setting
that changes it, so a run on a new plant explains itself before it spends any time.
"""
from __future__ import annotations

from typing import Any

from stlc.training.margin_room import room_warning
from stlc.training.obs_scaling import describe_obs_scale
from stlc.training.spec_units import describe as describe_units


def start_of_run_lines(spec: Any, cfg: Any, envs: Any, run_info: dict[str, Any], step: int) -> list[str]:
    """The start-of-run report of a run at ``step`` (0, or where a resume picks up)."""
    lines: list[str] = []
    if spec is not None and (cfg.spec_margin or cfg.spec_time_margin):
        lines.append(agent_spec_line(spec, cfg))
        units = describe_units(spec, cfg)
        if units:
            lines.append(units)
        box = getattr(envs, "plant_observation_space", None)
        crowded = room_warning(spec, cfg, box) if box is not None else None
        if crowded:
            lines.append(crowded)
    if spec is not None and cfg.horizon_end == "auto":
        lines.append(horizon_line(int(spec.horizon), cfg))
    if spec is not None and run_info.get("time_left_from") == "auto" and cfg.time_left_for(spec):
        lines.append(time_left_line(spec))
    if step < cfg.learning_starts:
        lines.append(f"the first {cfg.learning_starts:,} steps are random warm-up (learning_starts): "
                     + ("nothing is learned in this run's " if cfg.steps <= cfg.learning_starts
                        else "learning starts after them; this run has ") + f"{cfg.steps:,} steps")
    if getattr(envs, "shaped", False):
        lines.append(shaping_line(cfg))
    if "obs_scale_from" in run_info and spec is not None:
        lines.append(describe_obs_scale(run_info["obs_scale"], run_info["obs_scale_from"], spec.signals))
    return lines


def agent_spec_line(spec: Any, cfg: Any) -> str:
    """What the agent learns when the margins tighten the spec (printed at the start of a run)."""
    from stlc.syntax.printer import printed
    from stlc.training.spec_units import tightened_as_written

    how = ("beside the spec (half the reward for each; flags of both)" if cfg.spec_margin_mode == "bonus"
           else "instead of the spec")
    units = " of each predicate's span" if cfg.signal_ranges() is not None else ""
    return (f"the agent learns the spec tightened by spec_margin = {cfg.spec_margin}{units}, spec_time_margin = "
            f"{cfg.spec_time_margin} {how}: {_rounded(printed(tightened_as_written(spec, cfg)))}; success is judged "
            "on the spec as written")


def _rounded(text: str) -> str:
    """Computed constants to 12 significant digits in a message (3.72, not 3.7199999999999998)."""
    import re

    return re.sub(r"\d+\.\d{13,}", lambda m: format(float(m.group()), ".12g"), text)


def horizon_line(horizon: int, cfg: Any) -> str:
    """How ``horizon_end = "auto"`` ends this spec's episodes (printed at the start of a run)."""
    end = cfg.horizon_end_for(horizon)
    limit = 1.0 / (1.0 - cfg.gamma)
    how = ("≤ 1/(1 − γ) = {:g}: an episode ends there as a termination (nothing after T is rewarded)"
           if end == "terminal" else "> 1/(1 − γ) = {:g}: an episode ends there as a time limit, "
           "bootstrapped (the paper's)").format(limit)
    return f"the spec's horizon T = {horizon} {how}; horizon_end = auto, set it to terminal or truncate"


def time_left_line(spec: Any) -> str:
    """Why ``time_left = "auto"`` puts the time in this run's state (printed at the start of a run)."""
    return (f"one window decides the episode (τ = {spec.tau}, T = {spec.horizon}): its deadlines are "
            "absolute steps, so the state holds the time left, (T − k)/T; time_left = auto, set it to "
            "true or false")


def shaping_line(cfg: Any) -> str:
    """How the training reward is shaped (printed at the start of a run; evaluation is unshaped)."""
    named = "auto → unmet" if cfg.reward_shaping == "auto" else cfg.reward_shaping
    what = (f"the window's robustness, size {cfg.shaping_scale}" if cfg.shaping_potential() == "window" else
            f"the newest state's distance to each sub-formula the window lacks (∧ as {cfg.shaping_and}), "
            f"{cfg.shaping_scale} per sub-formula")
    form = "r + γΦ(z') − Φ(z)" if cfg.shaping_discount == "gamma" else "r + Φ(z') − Φ(z) (shaping_discount = none)"
    return (f"training reward shaped (reward_shaping = {named}): {form}, Φ from {what}, "
            f"saturating at a robustness of {cfg.shaping_rho_scale}"
            + (" (of a predicate's span)" if cfg.signal_ranges() is not None else "")
            + "; evaluation and success use the "
            "spec's own reward")
