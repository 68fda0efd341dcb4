"""Saving a :class:`~stlc.training.session.Session` to a checkpoint and resuming it.

What must match for a resume (else it is refused, showing the difference): the
run's identity (spec sha256, env id, observation/action spaces, seeds, stlc
version) and every config field except those in :data:`RESUMABLE`.
"""
from __future__ import annotations

import shlex
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import torch

from stlc import __version__
from stlc.errors import UsageError
from stlc.training import checkpoint
from stlc.training.control import NonFiniteError
from stlc.training.loop_state import LoopState
from stlc.training.run_dir import RESUMABLE, config_differences, read_run_json


def identity_of(run_info: Mapping[str, Any], obs_space: dict[str, Any],
                act_space: dict[str, Any], seeds: list[int]) -> dict[str, Any]:
    """The fields a checkpoint must share with the run that loads it."""
    return {"stlc_version": __version__, "spec_sha256": run_info["spec_sha256"],
            "env_id": run_info["env_id"], "observation_space": obs_space,
            "action_space": act_space, "seeds": list(seeds)}


def resume_command(out: Path) -> str:
    return f"stlc train --resume {shlex.quote(str(out))}"


def _require_finite(weights: Mapping[str, torch.Tensor], step: int) -> None:
    """Never write a checkpoint whose weights hold NaN/inf (one host sync per save)."""
    floats = [t for t in weights.values() if torch.is_floating_point(t)]
    if floats and not bool(torch.stack([torch.isfinite(t).all() for t in floats]).all()):
        bad = next(k for k, t in weights.items()
                   if torch.is_floating_point(t) and not bool(torch.isfinite(t).all()))
        raise NonFiniteError(f"training diverged: weight {bad} is non-finite at step {step}; "
                             "not writing a checkpoint (the previous ones stay intact)")


def save_checkpoint(s: Any, name: str, *, with_buffer: bool) -> Path:
    """Write checkpoint ``name`` of session ``s`` (``best``: weights only)."""
    st = s.state
    weights = s.agent.state_dict()
    _require_finite(weights, st.step)
    st.wall_time_s = s.wall_time()
    meta = {**s.identity, "format": checkpoint.FORMAT, "step": st.step,
            "episode_boundary": not s.ep_len.any(), "config": s.cfg.to_dict(),
            "loop": st.to_json(s.ep_len > 0), "stats": s.stats.to_json()}
    return checkpoint.save(s.out, name, meta=meta, weights=weights, rng=s.agent.rng_state(),
                           buffer=s.buffer.state_dict() if with_buffer else None)


def _check_config(saved: Mapping[str, Any], now: Mapping[str, Any], name: str) -> None:
    """Refuse a resume whose algorithm differs (:func:`~stlc.training.run_dir.config_differences`)."""
    diffs = config_differences(saved, now, name)
    if diffs:
        raise UsageError(f"config differs from the run being resumed ({name}):\n"
                         + "\n".join(diffs)
                         + f"\nhint: only {', '.join(sorted(RESUMABLE))} may change on resume")


def note(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


def restore(s: Any) -> None:
    """Load the newest good checkpoint into ``s``: agent, buffer, RNGs, counters, stats."""
    checkpoint.check_compatible(read_run_json(s.out), s.identity, "run.json")
    checkpoint.recover_replaced(checkpoint.checkpoints_dir(s.out))
    ck = checkpoint.load_latest(s.out)
    if ck is None:
        note(f"{s.out}: no complete checkpoint yet; starting again from step 0")
        _cut_progress(s, 0)
        return
    checkpoint.check_compatible(ck.meta, s.identity, ck.path.name)
    _check_config(ck.meta.get("config", {}), s.cfg.to_dict(), ck.path.name)
    if ck.buffer is None:
        raise checkpoint.CorruptCheckpoint(f"{ck.path.name} is corrupt (no replay buffer)")
    s.agent.load_state_dict(ck.weights)
    s.agent.set_rng_state(ck.rng)
    s.buffer.load_state_dict(ck.buffer)
    s.state = LoopState.from_json(ck.meta["loop"])
    s.stats.load_json(ck.meta.get("stats", {}), s.cfg.device)
    s.state.best = _best_on_disk(s.out, s.state.best)
    s.last_ckpt = ck.path
    _cut_progress(s, s.state.step)
    if not ck.meta.get("episode_boundary", True):
        note(f"{ck.path.name} was taken mid-episode: the resumed run starts new episodes")
    note(f"resuming {s.out} from {ck.path.name} (step {s.state.step})")


def _cut_progress(s: Any, step: int) -> None:
    """progress.csv cut back to ``step``; a note if lines that could not be read were dropped."""
    torn = s.progress.truncate_after(step)
    if torn is not None:
        note(f"{s.progress.path}: dropped lines that could not be read (torn or edited); "
             f"the file as it was is kept in {torn}")


def _best_on_disk(out: Path, best: list[float] | None) -> list[float] | None:
    """best/ may come from after the checkpoint: never let a replay overwrite it with worse."""
    path = checkpoint.checkpoints_dir(out) / "best"
    try:
        on_disk: list[float] | None = checkpoint.load(path).meta["loop"]["best"]
    except (UsageError, KeyError, TypeError):
        return best
    if best is None or (on_disk is not None and on_disk > best):
        return on_disk
    return best
