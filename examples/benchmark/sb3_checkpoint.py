"""Checkpoints of an SB3 SAC baseline trial, so that a stopped grid goes on with a trial instead of
starting it again: an SB3 trial of the benchmark is up to an hour of one core, and sessions stop.

Only tensors and arrays are written: ``state.pt`` (state dicts and counters, loaded with
``weights_only=True``) and ``buffer.npz`` (the replay buffer's filled rows and numpy's global RNG,
loaded with ``allow_pickle=False``).  SB3's own ``model.save`` embeds cloudpickled objects, and a
checkpoint loader never unpickles arbitrary objects.

What a resume does not restore: the episode that was under way (the env starts the next one, the
one stlc's training would start after it: :class:`baseline_envs.TrainingResets` keeps its count)
and Python's ``random`` (SB3's SAC does not draw from it after its first steps).
"""
from __future__ import annotations

import io
import pickle
from pathlib import Path
from typing import Any

import numpy as np

FOLDER = "sb3_checkpoint"
"""Not stlc's ``checkpoints``: a folder of that name marks a trial as stlc's, finished only at its newest
ckpt_<step> (stlc.sweep.trial.is_finished), so collect and resume would take a finished baseline for
an unfinished one."""
STATE, BUFFER = "state.pt", "buffer.npz"
_BUFFER_FIELDS = ("observations", "next_observations", "actions", "rewards", "dones", "timeouts")


class CorruptCheckpoint(RuntimeError):
    """A checkpoint that cannot be read back; the message names the file and the problem."""


def _refused(where: Path, problem: str) -> CorruptCheckpoint:
    return CorruptCheckpoint(f"{where}: {problem}; delete {where} to start the trial again")


def _first_line(exc: BaseException) -> str:
    """The first line of an exception's message (torch's run to many), or its type's name."""
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


def save(model: Any, folder: Path, episodes: int, extra: dict[str, float]) -> None:
    """Write the trial's checkpoint under ``folder/sb3_checkpoint`` (each file replaced atomically, the
    buffer first, so a state file never points past the buffer beside it)."""
    import torch

    where = folder / FOLDER
    where.mkdir(parents=True, exist_ok=True)
    rb = model.replay_buffer
    filled = rb.buffer_size if rb.full else rb.pos
    _, keys, pos, has_gauss, gauss = np.random.get_state()   # ("MT19937", ...)
    arrays = {name: getattr(rb, name)[:filled] for name in _BUFFER_FIELDS}
    arrays.update(pos=np.array(rb.pos), full=np.array(rb.full), rng_keys=keys,
                  rng_rest=np.array([pos, has_gauss], dtype=np.int64), rng_gauss=np.array(gauss),
                  num_timesteps=np.array(model.num_timesteps))
    _write(where / BUFFER, lambda f: np.savez(f, **arrays))
    state = {"num_timesteps": int(model.num_timesteps), "n_updates": int(model._n_updates),
             "episode_num": int(model._episode_num), "episodes": int(episodes),
             "policy": model.policy.state_dict(),
             "actor_optimizer": model.actor.optimizer.state_dict(),
             "critic_optimizer": model.critic.optimizer.state_dict(),
             "log_ent_coef": model.log_ent_coef.detach().clone(),
             "ent_coef_optimizer": model.ent_coef_optimizer.state_dict(),
             "torch_rng": torch.get_rng_state(), "extra": {k: float(v) for k, v in extra.items()}}
    _write(where / STATE, lambda f: torch.save(state, f))


def restore(model: Any, folder: Path) -> dict[str, Any] | None:
    """Load ``folder``'s checkpoint into a freshly built ``model``; its counters (``num_timesteps``,
    ``episodes``, ``extra``), or None where there is none.  Raises :class:`CorruptCheckpoint`."""
    import torch

    where = folder / FOLDER
    if not (where / STATE).is_file():
        return None
    try:
        state = torch.load(where / STATE, map_location="cpu", weights_only=True)
        with np.load(where / BUFFER, allow_pickle=False) as data:
            arrays = {name: data[name] for name in data.files}
    except pickle.UnpicklingError:   # weights_only refused a global: never load it another way
        raise _refused(where, f"{STATE} holds objects other than tensors, numbers and containers, which "
                              "are never unpickled") from None
    except Exception as exc:   # torch and numpy raise many kinds for a truncated or foreign file
        raise _refused(where, f"cannot read the SB3 checkpoint ({type(exc).__name__}: {_first_line(exc)})") from None
    if int(arrays["num_timesteps"]) != state["num_timesteps"]:
        raise _refused(where, f"{BUFFER} is at step {int(arrays['num_timesteps'])}, {STATE} at "
                              f"{state['num_timesteps']}")
    rb = model.replay_buffer
    for name in _BUFFER_FIELDS:
        rows = arrays[name]
        if rows.shape[1:] != getattr(rb, name).shape[1:] or len(rows) > rb.buffer_size:
            raise _refused(where, f"the buffer's {name} has shape {rows.shape}, this trial's "
                                  f"{getattr(rb, name).shape}")
        getattr(rb, name)[: len(rows)] = rows
    rb.pos, rb.full = int(arrays["pos"]), bool(arrays["full"])
    try:   # another SB3 version or network: the state dicts' keys or shapes differ
        model.policy.load_state_dict(state["policy"])
        model.actor.optimizer.load_state_dict(state["actor_optimizer"])
        model.critic.optimizer.load_state_dict(state["critic_optimizer"])
        with torch.no_grad():
            model.log_ent_coef.copy_(state["log_ent_coef"])
        model.ent_coef_optimizer.load_state_dict(state["ent_coef_optimizer"])
    except (KeyError, RuntimeError, ValueError) as exc:
        raise _refused(where, f"{STATE} does not fit this trial's SAC ({_first_line(exc)})") from None
    model.num_timesteps, model._n_updates = state["num_timesteps"], state["n_updates"]
    model._episode_num = state["episode_num"]
    torch.set_rng_state(state["torch_rng"])
    rest = arrays["rng_rest"]
    np.random.set_state(("MT19937", arrays["rng_keys"], int(rest[0]), int(rest[1]), float(arrays["rng_gauss"])))
    return {"num_timesteps": state["num_timesteps"], "episodes": state["episodes"], "extra": state["extra"]}


def drop_buffer(folder: Path) -> None:
    """A finished trial keeps its final networks (state.pt) and drops the replay buffer (tens of MB)."""
    (folder / FOLDER / BUFFER).unlink(missing_ok=True)


def _write(path: Path, serialise: Any) -> None:
    """``serialise(file)`` into memory, then stlc's atomic write (temp file, fsync, replace)."""
    from stlc.training.run_dir import write_atomic

    buffer = io.BytesIO()
    serialise(buffer)
    write_atomic(path, buffer.getvalue())
