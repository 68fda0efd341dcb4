"""A run that diverges without a NaN says so, once, and keeps its last sound checkpoint.

A critic can blow up for a long time before anything turns NaN (BAD-INPUTS 25: critic loss
13 → 4e20 and α 1 → 2.4e6 over 60k steps, success 0.00, and the run said nothing). At each
evaluation :class:`DivergenceMonitor` compares the learner's statistics with what the reward
allows; the first evaluation where they break it prints one warning (the step, the numbers, the
usual causes), writes a ``diverging`` entry into ``run.json`` and keeps the newest checkpoint from
before it out of the rotation. NaN/inf are not handled here: the finite checks stop the run.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from stlc.training.obs_scaling import HOW_TO_SET

CRITIC_GROWTH = 1e3
"""Critic loss at this many times its first value after learning starts, and above the squared
return bound, is divergence: the 180 committed curves (examples/*/results) grow 82× at most,
to 91 at most, against a bound of 100 (|r| ≤ 1, γ = 0.99)."""
ALPHA_GROWTH = 1e3
"""α at this many times max(alpha_init, 1) is divergence: on the committed runs α never rises
above its start; a weight of a thousand on the entropy drowns any bounded reward."""
Q_FACTOR = 10.0
"""|mean Q| beyond this many times the return bound (|r|max + max α·|entropy|) / (1 − γ) is
divergence: the soft return SAC learns, with the largest reward seen in training and the largest
entropy bonus seen at an evaluation (Q still holds an early α's bonus after α has fallen)."""

OBS_SCALE_HINT = f"the run's start names the scaling it uses; {HOW_TO_SET}"
"""How a user scales a plant's observations (:mod:`stlc.training.obs_scaling` says it once)."""


@dataclass(frozen=True)
class SeedStats:
    """One seed's learner statistics over an evaluation window (None: the learner has none)."""

    critic_loss: float
    alpha: float
    q: float | None = None
    entropy: float | None = None


def entropy_bonus(s: SeedStats) -> float:
    """α·|entropy|: what each step adds to SAC's soft return beside the reward (0: unknown)."""
    bonus = abs(s.alpha * s.entropy) if s.entropy is not None else 0.0
    return bonus if math.isfinite(bonus) else 0.0


@dataclass
class Divergence:
    """What the warning says and ``run.json``'s ``diverging`` entry records."""

    step: int
    seed: int
    reasons: list[str]
    critic_loss_first: float | None
    critic_loss: float
    alpha: float
    q_mean: float | None
    q_bound: float
    r_max: float
    seeds: list[int] = field(default_factory=list)
    sound_checkpoint: str | None = None


@dataclass
class DivergenceMonitor:
    """The thresholds above over a stream of evaluations; ``fired`` once it has found one."""

    gamma: float
    alpha_init: float
    r_max: float = 0.0
    bonus_max: float = 0.0
    first_loss: dict[int, float] = field(default_factory=dict)
    fired: bool = False

    def see_rewards(self, reward: np.ndarray) -> None:
        """Widen |r|max with a step's (training, shaped) rewards."""
        m = float(np.max(np.abs(reward))) if np.size(reward) else 0.0
        if m > self.r_max and math.isfinite(m):
            self.r_max = m

    def q_bound(self, s: SeedStats) -> float:
        """|Q| a learner's soft return can reach, at least 1 (all-zero rewards so far)."""
        return max((self.r_max + max(self.bonus_max, entropy_bonus(s))) / (1.0 - self.gamma), 1.0)

    def reasons(self, index: int, s: SeedStats) -> list[str]:
        """Why seed ``index`` diverges (empty: it does not); its first loss is remembered."""
        if math.isfinite(s.critic_loss):
            self.first_loss.setdefault(index, s.critic_loss)
        self.bonus_max = max(self.bonus_max, entropy_bonus(s))
        bound, first, out = self.q_bound(s), self.first_loss.get(index), []
        if first is not None and s.critic_loss >= CRITIC_GROWTH * max(first, 1e-12) \
                and s.critic_loss > bound ** 2:
            out.append("critic loss")
        if s.alpha >= ALPHA_GROWTH * max(self.alpha_init, 1.0):
            out.append("alpha")
        if s.q is not None and abs(s.q) > Q_FACTOR * bound:
            out.append("Q")
        return out

    def check(self, step: int, stats: Sequence[SeedStats], seeds: Sequence[int]) -> Divergence | None:
        """The first evaluation that diverges, once; None at every other."""
        found = [(i, r) for i, s in enumerate(stats) if (r := self.reasons(i, s))]
        if self.fired or not found:
            return None
        self.fired = True
        i, why = found[0]
        s = stats[i]
        return Divergence(step, int(seeds[i]), why, self.first_loss.get(i), s.critic_loss, s.alpha,
                          s.q, self.q_bound(s), self.r_max, [int(seeds[j]) for j, _ in found])


def window_means(stats: Any, key: str, n_seeds: int) -> list[float | None]:
    """Per-seed mean of update output ``key`` since the last evaluation (UpdateStats' sums)."""
    keys = getattr(stats, "keys", None) or []
    if key not in keys or not getattr(stats, "count", 0) or stats.sums is None:
        return [None] * n_seeds
    row = (stats.sums[keys.index(key)] / stats.count).cpu().numpy()
    return [float(v) for v in row[:n_seeds]]


def causes(cfg: Any, horizon: int | None) -> str:
    """The usual causes, with this run's values where it has the risky one."""
    delay = (cfg.d_sc + cfg.d_ca) if cfg.delay_model == "fixed" else (cfg.d_sc_max + cfg.d_ca_max)
    short = f" (this run: T = {horizon}, delays up to {delay})" if horizon is not None else ""
    time = [f"horizon_end = \"{cfg.horizon_end}\"" if getattr(cfg, "horizon_end", "") == "truncate" else "",
            "time_left = false" if getattr(cfg, "time_left", True) is False else ""]
    this = ", ".join(t for t in time if t)
    return (f"usual causes: observations far from unit scale ({OBS_SCALE_HINT}); "
            f"an episode or spec horizon shorter than the delay bound{short}; the time left missing "
            "from the state, or the spec's horizon end bootstrapped as a truncation (config "
            "horizon_end = \"terminal\", time_left = true" + (f"; this run has {this})" if this else ")"))


def warning(d: Divergence, run: Path, why: str) -> str:
    """The one warning of a diverging run."""
    first = "-" if d.critic_loss_first is None else f"{d.critic_loss_first:.3g}"
    q = "" if d.q_mean is None else f", mean Q {d.q_mean:.3g} against a bound of {d.q_bound:.3g}"
    more = f" (diverging seeds: {', '.join(map(str, d.seeds))})" if len(d.seeds) > 1 else ""
    keep = (f"the last sound checkpoint, {d.sound_checkpoint}, is kept: stlc eval {run} --checkpoint "
            f"{d.sound_checkpoint.removeprefix('ckpt_')}" if d.sound_checkpoint
            else "no checkpoint was written before it (best/ holds the best evaluated policy)")
    return (f"warning: training is diverging at step {d.step}, seed {d.seed}{more} "
            f"({', '.join(d.reasons)}): critic loss {first} at the first evaluation after learning "
            f"started, {d.critic_loss:.3g} now; α {d.alpha:.3g}{q} (|r| ≤ {d.r_max:.3g} seen); "
            f"no NaN yet, the run goes on\n  {why}\n  {keep}")


class DivergenceWatch:
    """The monitor inside a run: fed by the session, it warns, records and names what to keep."""

    def __init__(self, cfg: Any, out: Path, seeds: Sequence[int], horizon: int | None = None) -> None:
        self.cfg, self.out, self.seeds, self.horizon = cfg, out, list(seeds), horizon
        self.monitor = DivergenceMonitor(cfg.gamma, cfg.alpha_init)
        self.sound_step = 0          # the last evaluation that was not diverging
        self.kept: str | None = None  # the checkpoint the rotation must leave (ckpt_<step>)

    def see_rewards(self, reward: np.ndarray) -> None:
        self.monitor.see_rewards(reward)

    def resumed(self, info: Mapping[str, Any], step: int) -> dict[str, Any]:
        """Pick up where the run was (first losses from progress.csv, cut back already; a warning
        given before ``step`` stays given); the run.json entries to carry over."""
        from stlc.training.run_dir import read_progress

        path = self.out / "progress.csv"
        for row in read_progress(path) if path.is_file() else []:
            loss, seed = row.get("critic_loss"), row.get("seed")
            if isinstance(loss, float) and math.isfinite(loss) and seed in self.seeds:
                self.monitor.first_loss.setdefault(self.seeds.index(seed), loss)
        self.sound_step = step
        entry = recorded(info, step)
        if entry is not None:
            self.monitor.fired, self.kept = True, entry.get("sound_checkpoint")
            return {"diverging": entry}
        return {}

    def after_evaluation(self, step: int, rows: Sequence[Mapping[str, Any]], stats: Any,
                         message: Callable[[str], None]) -> Divergence | None:
        """Check an evaluation's rows (progress.csv's) and the update stats of its window."""
        q, ent = (window_means(stats, k, len(self.seeds)) for k in ("q", "entropy"))
        seen = [SeedStats(float(r["critic_loss"]), float(r["alpha"]), q[i], ent[i])
                for i, r in enumerate(rows)]
        found = self.monitor.check(step, seen, self.seeds)
        if found is None:
            if not self.monitor.fired:
                self.sound_step = step
            return None
        found.sound_checkpoint = self.kept = self._sound_checkpoint(step)
        message(warning(found, self.out, causes(self.cfg, self.horizon)))
        self._record(found)
        return found

    def _sound_checkpoint(self, step: int) -> str | None:
        """The newest checkpoint at or before the last sound evaluation, else before this one."""
        from stlc.training.checkpoint import list_steps, step_of

        steps = [(step_of(p) or 0, p.name) for p in list_steps(self.out)]
        sound = [n for s, n in steps if s <= self.sound_step] or [n for s, n in steps if s < step]
        return sound[-1] if sound else None

    def _record(self, d: Divergence) -> None:
        from stlc.training.run_dir import read_run_json, write_run_json

        write_run_json(self.out, {**read_run_json(self.out), "diverging": asdict(d)})


def recorded(info: Mapping[str, Any], step: int) -> dict[str, Any] | None:
    """run.json's ``diverging`` entry where it was recorded at or before ``step``, else None."""
    d = info.get("diverging")
    return d if isinstance(d, dict) and int(d.get("step", step + 1)) <= step else None


def eval_note(info: Mapping[str, Any], step: int) -> str | None:
    """For ``stlc eval``/reports: a line when the run was recorded diverging at or before ``step``."""
    d = recorded(info, step)
    if d is None:
        return None
    keep = d.get("sound_checkpoint")
    return (f"note: this run was diverging from step {d['step']} ({', '.join(d.get('reasons', []))})"
            + (f"; {keep} is from before it" if keep else ""))
