"""The benchmark's SB3 baselines (issue 30, deliverable 3): SAC from stable-baselines3 on every task.

    pip install -e '.[bench]'                     # stable-baselines3, an optional extra
    python examples/benchmark/baselines.py --out ~/sweeps/bench           # every task × method × seeds 0-2
    python examples/benchmark/baselines.py --smoke --tasks rover_reach_avoid --out /tmp/bl
    python examples/benchmark/baselines.py --out ~/sweeps/bench --address 127.0.0.1:6390   # beside long_sweeps.sh
    stlc sweep --report ~/sweeps/bench            # reads these trials beside stlc's (bench.toml)

Two methods, each trained for the task's budget under the task's delays (tasks.toml) and evaluated
as stlc evaluates (:func:`stlc.training.evaluate.evaluate`: the 100 fixed initial states of
``eval_seeds(12345, 100)``, deterministic actions, every budget/20 steps, success = the τd-MDP's
``info["is_success"]`` on the spec as written):

* ``sb3_taud``: SB3's SAC on the τd-MDP env stlc's default evaluates on (``Task.make_env()``: ẑ =
  [x_k, flags, past actions], reward R_z), trained on that same env: no shaping.
* ``sb3_delayed``: SB3's SAC shown only the plant sample decision k has, x_k (scaled as stlc
  scales it), with no flags and no past actions, rewarded STLGym-style with the robustness of the
  spec's inner formula φ on the window ending at the new sample, clipped to [−1, 1] (ρ in units of
  each predicate's span, ``spec_units``: baseline_envs.py).

Each trial is ``OUT/<task>/<method>/seed<k>/`` with stlc's ``progress.csv`` (its own writer),
``config.toml`` ([train]: the env's stlc config with SB3's values where stlc has the field;
[sb3]: SAC's arguments; [baseline]: what the agent observes and is rewarded with), ``run.json``
and ``spec.stl``.  A trial whose progress.csv reaches its budget is skipped; an unfinished one goes
on from its newest checkpoint (written at every evaluation, arrays and tensors only:
sb3_checkpoint.py), or starts again where it has none.  Trials run on Ray, one a core, when it is
installed; serially otherwise.
"""
from __future__ import annotations

import argparse
import fnmatch
import json
import os
import platform
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import sb3_checkpoint
from baseline_envs import training_env
from make_sweep import variant
from tasks import Task, load_tasks, task

from stlc.config import TrainConfig, dump_toml, from_mapping, toml_text
from stlc.errors import UsageError

METHODS = {
    "sb3_taud": ("ẑ_k = [x_k, flags, past actions] of stlc's τd-MDP (Task.make_env())",
                 "R_z, the τd-MDP's own reward (no shaping)"),
    "sb3_delayed": ("x_k alone: the newest plant sample the controller has, scaled as stlc scales it",
                    "clip(ρ(x^τ, φ), −1, 1): φ's robustness on the window ending at the new sample, "
                    "in units of each predicate's span"),
}
"""method → (what it observes, what it is rewarded with), as run.json and config.toml say."""
SB3_SAC = {"batch_size": 64}
"""SAC's arguments beyond SB3's defaults (2 × 256 units, lr 3e-4, τ 0.005, γ 0.99, auto α from 1,
100 random steps): the paper's batch of 64 (SB3: 256), as stlc's SAC; and a replay buffer of the
budget (SB3: 10⁶), which never fills either way."""
SB3_AS_STLC = {"hidden": 256, "batch_size": 64, "lr": 3e-4, "tau_soft": 0.005, "gamma": 0.99,
               "alpha_init": 1.0, "alpha_min": 0.0, "learning_starts": 100, "updates_per_step": 1,
               "policy_delay": 1, "update_order": "sequential", "alpha_loss": "log_alpha", "n_step": 1,
               "reward_shaping": "none", "critic_privileged": False, "critic_layernorm": False,
               "critic_input": "observation", "actor_average": 0.0, "noise_beta": 0.0, "threads": 1}
"""SB3's SAC in stlc's config fields, for config.toml's [train] (the env's fields stay stlc's default)."""
SMOKE = {"steps": 300, "eval_every": 150, "eval_episodes": 2}


@dataclass(frozen=True)
class Trial:
    """One run: a task, a method (:data:`METHODS`), a seed; ``smoke``: :data:`SMOKE`'s tiny budget."""

    task: Task
    method: str
    seed: int
    smoke: bool = False

    @property
    def name(self) -> str:
        return f"{self.task.name}/{self.method}/seed{self.seed}"

    def config(self) -> TrainConfig:
        """The stlc config of the trial's env (stlc's default, the task's delays, SB3's SAC fields)."""
        from stlc.training.envs import EnvFactory
        from stlc.training.spec_units import resolve_for

        run = {k: v for k, v in variant(self.task, {}, "0").items() if k in ("steps", "eval_every")}
        fields = {**SB3_AS_STLC, **run, **(SMOKE if self.smoke else {}),
                  "buffer_size": min(1_000_000, SMOKE["steps"] if self.smoke else run["steps"])}
        if self.method == "sb3_delayed":
            fields["past_actions"] = False
        config = from_mapping(self.task.config(**fields))
        factory = EnvFactory(self.task.env)
        return resolve_for(factory, spec_of(self.task), factory.resolved(config))


def spec_of(t: Task) -> Any:
    from stlc.training.run_setup import load_spec

    return load_spec(t.spec)[0]


class Actor:
    """An SB3 policy as stlc's evaluation calls it, ``act(obs, deterministic)`` on any leading
    shape, reading the first ``keep`` entries of each observation (None: all)."""

    def __init__(self, model: Any, keep: int | None) -> None:
        self.model, self.keep = model, keep

    def act(self, obs: np.ndarray, deterministic: bool = True) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float32)
        flat = obs.reshape(-1, obs.shape[-1])[:, : self.keep]
        action, _ = self.model.predict(flat, deterministic=deterministic)
        return np.asarray(action).reshape(*obs.shape[:-1], -1)


def evaluations(trial: Trial, config: TrainConfig, spec: Any, model: Any, folder: Path, env: Any,
                resumed: dict[str, Any] | None) -> Any:
    """The SB3 callback that evaluates every ``eval_every`` steps (after that step's update) into
    progress.csv, with α and the losses SB3's logger holds (means since the last evaluation), then
    checkpoints the trial; ``env``: the training env (its episode count is checkpointed);
    ``resumed``: :func:`sb3_checkpoint.restore`'s counters where the trial goes on from one."""
    from stable_baselines3.common.callbacks import BaseCallback

    from stlc.training.envs import EnvFactory, batch_factory, for_evaluation
    from stlc.training.evaluate import evaluate
    from stlc.training.run_dir import ProgressLog

    keys = {"alpha": "train/ent_coef", "critic_loss": "train/critic_loss", "actor_loss": "train/actor_loss"}

    class Evaluations(BaseCallback):   # type: ignore[misc]
        def _on_training_start(self) -> None:
            self.envs = batch_factory(EnvFactory(trial.task.env), spec, for_evaluation(config))(config.eval_episodes)
            self.actor = Actor(model, len(spec.signals) if trial.method == "sb3_delayed" else None)
            self.log, self.last = ProgressLog(folder / "progress.csv"), 0
            self.start = self.mark = time.perf_counter()
            if resumed is not None:   # the wall time goes on from the checkpoint's
                self.last = resumed["num_timesteps"]
                self.start -= resumed["extra"].get("wall_time_s", 0.0)
            self.sums, self.count = dict.fromkeys(keys, 0.0), 0

        def _on_step(self) -> bool:
            return True

        def _on_rollout_start(self) -> None:   # after the previous step's update
            self.note_losses()
            if self.num_timesteps % config.eval_every == 0 and self.num_timesteps > self.last:
                self.evaluate()

        def note_losses(self) -> None:
            values = self.model.logger.name_to_value
            if keys["critic_loss"] in values:
                self.count += 1
                for column, key in keys.items():
                    self.sums[column] = values[key] if column == "alpha" else self.sums[column] + values[key]

        def evaluate(self) -> None:
            rate = (self.num_timesteps - self.last) / max(time.perf_counter() - self.mark, 1e-9)
            result = evaluate(self.actor, self.envs, n_seeds=1, episodes=config.eval_episodes,
                              gamma=config.gamma, eval_seed=config.eval_seed)
            losses = {c: (v if c == "alpha" else v / self.count) if self.count else float("nan")
                      for c, v in self.sums.items()}
            wall = time.perf_counter() - self.start
            self.log.append([{"step": self.num_timesteps, "seed": trial.seed, **result.summary(0), **losses,
                              "wall_time_s": wall, "steps_per_s": rate}])
            if self.num_timesteps < config.steps:
                sb3_checkpoint.save(model, folder, env.episode, {"wall_time_s": wall})
            self.sums, self.count = dict.fromkeys(keys, 0.0), 0
            self.last, self.mark = self.num_timesteps, time.perf_counter()

        def finish(self) -> None:
            self.note_losses()
            if self.num_timesteps > self.last:
                self.evaluate()
            self.envs.close()

    return Evaluations()


def run_trial(trial: Trial, out: Path) -> str:
    """Train and evaluate one trial into ``out/<task>/<method>/seed<k>``; a line saying how it went."""
    import stable_baselines3
    import torch
    from stable_baselines3 import SAC

    from stlc.sweep.trial import is_finished

    config, spec = trial.config(), spec_of(trial.task)
    folder = out / trial.name
    if is_finished(folder, config.steps):   # progress.csv reaches the budget (SB3 trials have no ckpt_<step>)
        return f"{trial.name}: done already (progress.csv reaches {config.steps} steps)"
    from stlc.training.run_dir import ProgressLog

    folder.mkdir(parents=True, exist_ok=True)
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        env = training_env(trial.task.env, trial.method, trial.seed, spec, config)
        model = SAC("MlpPolicy", env, seed=trial.seed, device="cpu", buffer_size=config.buffer_size, **SB3_SAC)
        resumed = sb3_checkpoint.restore(model, folder)
        if resumed is None:   # no checkpoint: the trial starts again
            (folder / "progress.csv").unlink(missing_ok=True)
        else:                 # the rows after the checkpoint are computed again
            ProgressLog(folder / "progress.csv").truncate_after(resumed["num_timesteps"])
            env.episode = resumed["episodes"]
        write_files(trial, config, spec, model, folder, stable_baselines3.__version__, torch.__version__)
        callback = evaluations(trial, config, spec, model, folder, env, resumed)
        model.learn(total_timesteps=config.steps - model.num_timesteps, callback=callback, log_interval=None,
                    reset_num_timesteps=resumed is None)
        callback.finish()
        env.close()
        sb3_checkpoint.drop_buffer(folder)
    finally:
        torch.set_num_threads(threads)
    since = "" if resumed is None else f" (resumed at step {resumed['num_timesteps']:,})"
    return f"{trial.name}: {config.steps} steps{since}, success {last_success(folder):.2f}"


def last_success(folder: Path) -> float:
    from stlc.training.run_dir import read_progress

    return float(read_progress(folder / "progress.csv")[-1]["success_rate"])


def write_files(trial: Trial, config: TrainConfig, spec: Any, model: Any, folder: Path,
                sb3: str, torch_version: str) -> None:
    """config.toml, spec.stl and run.json, as an stlc trial has them (no machine paths)."""
    from stlc.training.envs import describe_space
    from stlc.training.run_dir import sha256_text, write_atomic
    from stlc.training.threads import cpu_model

    observes, rewarded = METHODS[trial.method]
    sac = {"policy": "MlpPolicy", "net_arch": [256, 256], "learning_rate": float(model.learning_rate),
           "buffer_size": model.buffer_size, "learning_starts": model.learning_starts,
           "batch_size": model.batch_size, "tau": model.tau, "gamma": model.gamma,
           "train_freq": int(model.train_freq.frequency), "gradient_steps": model.gradient_steps,
           "ent_coef": "auto", "target_entropy": float(model.target_entropy), "seed": trial.seed}
    lines = [dump_toml(config), "# what SB3 trained (config.toml's [train] is the env's config)", "[sb3]"]
    lines += [f"{k} = {toml_text(v)}" for k, v in sac.items()]
    lines += ["", "[baseline]", f"method = {toml_text(trial.method)}", f"observation = {toml_text(observes)}",
              f"reward = {toml_text(rewarded)}", ""]
    write_atomic(folder / "config.toml", "\n".join(lines).encode("utf-8"))
    text = Path(trial.task.spec).read_text(encoding="utf-8")
    write_atomic(folder / "spec.stl", text.encode("utf-8"))
    info = {"method": trial.method, "task": trial.task.name, "seed": trial.seed, "seeds": [trial.seed],
            "steps": config.steps, "observation": observes, "reward": rewarded,
            "env_id": trial.task.env, "spec_sha256": sha256_text(text),
            "observation_space": describe_space(model.observation_space),
            "action_space": describe_space(model.action_space),
            "obs_dim": int(model.observation_space.shape[0]), "act_dim": int(model.action_space.shape[0]),
            "stable_baselines3": sb3, "torch": torch_version, "threads": 1, "cpu": cpu_model(),
            "platform": platform.platform(terse=True), "python": platform.python_version(),
            "command": f"python examples/benchmark/baselines.py --only {trial.name}"
                       + (" --smoke" if trial.smoke else "")}
    write_atomic(folder / "run.json", (json.dumps(info, indent=2) + "\n").encode("utf-8"))


def _run_named(name: str, method: str, seed: int, smoke: bool, out: str) -> str:
    return run_trial(Trial(task(name), method, seed, smoke), Path(out))


def run_all(trials: list[Trial], out: Path, serial: bool = False, address: str | None = None) -> list[str]:
    """Every trial, on Ray (one a core, torch on one thread) when it is installed, else in turn;
    ``address``: a running cluster's (examples/long_sweeps.sh's, so that these trials share its
    cores with stlc's sweeps instead of doubling up on them)."""
    try:
        import ray
    except ImportError:
        ray = None
    if ray is None and address is not None:
        raise SystemExit(f"--address {address} needs Ray: pip install -e '.[ray]'")
    if ray is None or serial or (len(trials) < 2 and address is None):
        return [_say(run_trial(t, out)) for t in trials]
    from stlc.sweep.engines import init_ray

    here = str(Path(__file__).resolve().parent)   # the workers import tasks.py from here
    os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (here, os.environ.get("PYTHONPATH")) if p)
    init_ray(address, _say)                        # sized to this machine, or the cluster's
    remote = ray.remote(num_cpus=1)(_run_named)
    pending = [remote.remote(t.task.name, t.method, t.seed, t.smoke, str(out)) for t in trials]
    lines, failed = [], 0
    while pending:
        ready, pending = ray.wait(pending)
        for ref in ready:
            try:
                lines.append(_say(ray.get(ref)))
            except ray.exceptions.RayTaskError as exc:   # the others go on; a rerun retries this one
                failed += 1
                _say(f"a trial failed: {exc}")
    if failed:
        raise SystemExit(f"{failed} of {len(trials)} trials failed (above); rerun to retry them")
    return lines


def _say(line: str) -> str:
    print(line, flush=True)
    return line


def selected(tasks: list[Task], seeds: list[int], only: list[str], smoke: bool) -> list[Trial]:
    trials = [Trial(t, m, s, smoke) for t in tasks if not t.missing() for m in METHODS for s in seeds]
    for pattern in only:
        if not any(fnmatch.fnmatchcase(t.name, pattern) for t in trials):
            raise SystemExit(f"--only {pattern}: matches no trial (names are <task>/<method>/seed<k>)")
    return [t for t in trials if not only or any(fnmatch.fnmatchcase(t.name, p) for p in only)]


def seed_list(text: str) -> list[int]:
    """``0-2`` or ``0,3,4``."""
    lo, dash, hi = text.partition("-")
    return list(range(int(lo), int(hi) + 1)) if dash else [int(s) for s in text.split(",")]


def main(argv: list[str] | None = None) -> list[str]:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", type=Path, required=True, help="the sweep folder: OUT/<task>/<method>/seed<k>")
    p.add_argument("--tasks", default="", help="comma-separated task names (default: all)")
    p.add_argument("--seeds", type=seed_list, default=[0, 1, 2], help="0-2 (the default) or 0,1,2")
    p.add_argument("--only", action="append", default=[], metavar="PATTERN",
                   help="trials whose name <task>/<method>/seed<k> matches, e.g. '*/sb3_delayed/*'")
    p.add_argument("--smoke", action="store_true", help="300 steps, an evaluation of 2 episodes every 150")
    p.add_argument("--serial", action="store_true", help="one trial after another, even with Ray installed")
    p.add_argument("--address", default=None,
                   help="a running Ray cluster to join, e.g. 127.0.0.1:6390 (examples/long_sweeps.sh's)")
    args = p.parse_args(argv)
    tasks = [task(n) for n in args.tasks.split(",")] if args.tasks else load_tasks()
    skipped = [t.missing() for t in tasks if t.missing()]
    for why in skipped:
        print(f"skipped {why}", file=sys.stderr)
    try:
        return run_all(selected(tasks, args.seeds, args.only, args.smoke), args.out.expanduser(), args.serial,
                       args.address)
    except (UsageError, sb3_checkpoint.CorruptCheckpoint) as exc:   # e.g. no Ray cluster at --address
        raise SystemExit(f"error: {exc}") from None


if __name__ == "__main__":
    main()
