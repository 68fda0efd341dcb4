"""One training run in progress: the body of :func:`stlc.training.loop.train`.

Kept apart from ``loop.py`` so that the public entry point stays one screen; see
that module for the algorithm and the checkpoint/resume contract.
"""
from __future__ import annotations

from collections import deque
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch

from stlc.config import TrainConfig
from stlc.errors import UsageError
from stlc.training import checkpoint
from stlc.training.control import CHECK_EVERY, NonFiniteError, StopFlag, TrainResult, now
from stlc.training.critic_rows import CriticRows
from stlc.training.denormals import flushing
from stlc.training.divergence import DivergenceWatch
from stlc.training.env_batch import TRAIN_STREAM, EnvBatch, episode_seed
from stlc.training.envs import batch_factory, describe_space, for_evaluation
from stlc.training.evaluate import evaluate
from stlc.training.exploration import ExplorationNoise, WhiteNoise, exploration_noise
from stlc.training.loop_state import LoopState, UpdateStats
from stlc.training.reporting import Reporter
from stlc.training.run_dir import ProgressLog, read_run_json, sha256_text, write_run_files
from stlc.training.session_io import identity_of, note, restore, resume_command, save_checkpoint
from stlc.training.start_report import start_of_run_lines
from stlc.training.threads import cpu_model


class Session:
    """Agent, buffer, envs and counters of one run, opened fresh or from a checkpoint."""

    def __init__(self, env_factory: Any, spec: Any, config: TrainConfig, out: Path,
                 seeds: list[int], run_info: dict[str, Any],
                 make_agent: Callable[..., Any] | None, make_buffer: Callable[..., Any] | None,
                 spec_text: str | None = None,
                 stop_when: Callable[[], bool] | None = None) -> None:
        from stlc.training.envs import seed_list

        self.cfg, self.out, self.seeds, self.spec = config, out, seed_list(seeds), spec
        self.S = len(self.seeds)
        self.make_batch = batch_factory(env_factory, spec, config)
        self.make_eval_batch = batch_factory(env_factory, spec, for_evaluation(config))  # R_z, actor only
        self.run_info = dict(run_info)
        self.make_agent, self.make_buffer = make_agent, make_buffer
        self.spec_text, self.stop_when = spec_text, stop_when
        self.envs: EnvBatch | None = None
        self.eval_envs: EnvBatch | None = None
        self.state = LoopState.fresh(self.seeds)
        self.stats = UpdateStats()
        self.progress = ProgressLog(out / "progress.csv")
        self.last_ckpt: Path | None = None
        self.divergence = DivergenceWatch(config, out, self.seeds, getattr(spec, "horizon", None))
        self.ep_len = np.zeros(self.S, dtype=np.int64)
        self.ep_return = np.zeros(self.S)
        self.recent: deque[float] = deque(maxlen=10 * self.S)
        self.train_time = 0.0
        self.last_eval_step = 0
        self.finite_at = 0  # the last step at which every update output was checked finite
        self.wall_base, self.t_open = 0.0, now()
        self.stop_requested = False
        self.finished = False   # a resume found the run at its steps already: nothing to train
        self.priv_dim = 0                    # the critic's extra width
        self.critic: CriticRows | None = None   # the rows the critic learns from (open: the config's)
        self.noise: ExplorationNoise = WhiteNoise()   # the training actions' exploration (open: the config's)

    # ------------------------------------------------------------------ setup
    def open(self, resume: bool) -> None:
        if self.cfg.threads:
            torch.set_num_threads(self.cfg.threads)
        self.envs = envs = self.make_batch(self.S)
        self.cfg = self.cfg.resolve_critic_input(int(getattr(envs, "privileged_dim", 0)))
        obs_space, act_space = envs.single_observation_space, envs.single_action_space
        if not (np.all(np.isfinite(act_space.low)) and np.all(np.isfinite(act_space.high))):
            raise UsageError("the action space must be bounded (finite low/high) for SAC")
        self.obs_dim, self.act_dim = int(np.prod(obs_space.shape)), int(np.prod(act_space.shape))
        self.critic = CriticRows(self.cfg, envs, self.S, self.obs_dim, self.act_dim,
                                 custom_agent=self.make_agent is not None)
        self.priv_dim = self.critic.dim
        self.low, self.high = act_space.low.astype(np.float32), act_space.high.astype(np.float32)
        self.noise = exploration_noise(self.cfg, self.act_dim, self.S)
        spec_text = getattr(getattr(getattr(self.spec, "checked", None), "module", None), "source", "")
        self.run_info.setdefault("spec_sha256", sha256_text(spec_text or ""))
        self.run_info.setdefault("env_id", "<callable>")
        self.identity = identity_of(self.run_info, describe_space(obs_space),
                                    describe_space(act_space), self.seeds)
        self.agent = self._agent()
        self.buffer = self._buffer()
        threads = self._choose_threads(resume)
        if resume:
            restore(self)
            self.last_eval_step = self.finite_at = self.state.step
            self.recent.extend(self.state.recent_returns)
            self.wall_base, self.t_open = self.state.wall_time_s, now()
            if self.state.step > self.cfg.steps:
                raise UsageError(f"the checkpoint is at step {self.state.step}, beyond steps = "
                                 f"{self.cfg.steps}; pass a larger --steps to continue")
            if self.state.step == self.cfg.steps:   # nothing to do: leave the run's files as they are
                self.finished = True
                note(f"{self.out}: already finished at step {self.state.step} (steps = {self.cfg.steps}); "
                     "nothing to train — pass a larger --steps to train on")
                return
        info = {**self.run_info, **self.identity, "obs_dim": self.obs_dim, "act_dim": self.act_dim,
                "threads": threads, "flush_denormal": flushing(), "cpu": cpu_model()}
        if resume:  # keep the command that started the run; list the resumes after it
            first = read_run_json(self.out)
            info["command"] = first.get("command", info.get("command"))
            info["resumed_by"] = [*first.get("resumed_by", []), self.run_info.get("command")]
            info.update(self.divergence.resumed(first, self.state.step))
            if "peak_rss_mib" in first:             # the larger of the sessions' peaks is kept at the end
                info["peak_rss_mib"] = first["peak_rss_mib"]
            before = first.get("cpu")
            if before and not before.endswith(info["cpu"]):   # moved machines: both CPUs, in order
                info["cpu"] = f"{before}, then {info['cpu']}"
        write_run_files(self.out, self.cfg, info, self.spec_text)

    def _choose_threads(self, resume: bool = False) -> dict[str, Any]:
        """``threads = 0``: time a throwaway agent at 1 thread and at all cores (threads.py); a
        resumed run keeps the choice its start made (the same reduction order throughout)."""
        if self.cfg.threads:
            return {"threads": self.cfg.threads, "how": "config"}
        kept = read_run_json(self.out).get("threads") if resume else None
        if isinstance(kept, dict) and isinstance(kept.get("threads"), int) and kept["threads"] > 0:
            torch.set_num_threads(kept["threads"])
            return {**kept, "how": f"{kept.get('how', 'measured')}, kept on resume"
                    if "kept on resume" not in str(kept.get("how")) else kept["how"]}
        if self.make_agent is not None:  # injected fakes (tests) have nothing to time
            return {"threads": torch.get_num_threads(), "how": "not measured (custom agent)"}
        from stlc.training.threads import choose_threads

        probe, batch = self._agent(), self._probe_batch()
        return choose_threads(lambda: probe.update(batch), device=self.cfg.device)

    def _probe_batch(self) -> Any:
        """A random mini-batch of the run's shapes, for timing only."""
        from stlc.sac.buffer import ReplayBuffer

        gen = np.random.default_rng(0)
        p = self.priv_dim
        buf = ReplayBuffer(self.cfg.batch_size, self.obs_dim, self.act_dim, n_seeds=self.S, seed=0, priv_dim=p)
        for _ in range(self.cfg.batch_size):
            priv = {"priv": gen.standard_normal((self.S, p)), "next_priv": gen.standard_normal((self.S, p))}
            buf.add(gen.standard_normal((self.S, self.obs_dim)).astype(np.float32),
                    gen.uniform(self.low, self.high, (self.S, self.act_dim)).astype(np.float32),
                    gen.standard_normal(self.S).astype(np.float32),
                    gen.standard_normal((self.S, self.obs_dim)).astype(np.float32),
                    np.zeros(self.S, dtype=bool), **(priv if p else {}))
        return buf.sample(self.cfg.batch_size)

    def _agent(self) -> Any:
        from stlc.sac import build_learner

        return build_learner(self.obs_dim, self.act_dim, self.low, self.high, self.cfg, self.seeds,
                             self.priv_dim, make=self.make_agent)

    def _buffer(self) -> Any:
        make = self.make_buffer
        if make is None:
            from stlc.sac.buffer import ReplayBuffer

            make = ReplayBuffer
        extra: dict[str, Any] = {"n_step": self.cfg.n_step, "gamma": self.cfg.gamma} if self.cfg.n_step > 1 else {}
        if self.priv_dim:
            extra["priv_dim"] = self.priv_dim
        return make(self.cfg.buffer_size, self.obs_dim, self.act_dim, n_seeds=self.S,
                    seed=self.seeds, **extra)

    def close(self) -> None:
        for envs in (self.envs, self.eval_envs):
            if envs is not None:
                envs.close()

    # ------------------------------------------------------------------ loop
    def run(self, flag: StopFlag, progress: str | bool | None) -> TrainResult:
        st, cfg = self.state, self.cfg
        if self.finished:
            return TrainResult(self.out, st.step, "done", self.last_ckpt)
        rep = Reporter(progress, cfg.steps, st.step, self.S,
                       tensorboard_dir=self.out / "tensorboard" if cfg.tensorboard else None)
        flag.note = rep.message
        if rep.mode != "none":
            for line in start_of_run_lines(self.spec, cfg, self.envs, self.run_info, st.step):
                rep.message(line)
        try:
            obs = self._reset_lanes(np.ones(self.S, dtype=bool))
            while st.step < cfg.steps and not ((flag.requested or self.stop_requested)
                                               and not self.ep_len.any()):
                t0 = now()
                obs = self._step(obs)
                self.train_time += now() - t0
                self._after_step(rep)
            return self._finish(rep, interrupted=st.step < cfg.steps, stopped_by=flag.signum)
        except ValueError:  # TraceError included: a NaN policy surfaces as a bad action/state
            self._check_finite()
            raise
        finally:
            rep.close()

    def _reset_lanes(self, mask: np.ndarray) -> np.ndarray:
        assert self.envs is not None
        seeds = [episode_seed(self.seeds[i], TRAIN_STREAM, self.state.episode[i])
                 for i in np.flatnonzero(mask)]
        obs = self.envs.reset(seeds, mask=None if mask.all() else mask)
        lanes = np.flatnonzero(mask)
        self.noise.reset(mask, [self.seeds[i] for i in lanes], [self.state.episode[i] for i in lanes])
        assert self.critic is not None
        self.critic.reset(self.envs, every_lane=bool(mask.all()))
        return obs

    def _act(self, obs: np.ndarray) -> np.ndarray:
        if self.state.step < self.cfg.learning_starts:
            return np.stack([r.uniform(self.low, self.high).astype(np.float32)
                             for r in self.state.action_rngs])
        noise = self.noise.sample(self.ep_len)
        return np.asarray(self.agent.act(obs, noise=noise) if noise is not None else self.agent.act(obs),
                          dtype=np.float32)

    def _step(self, obs: np.ndarray) -> np.ndarray:
        """One env step of all S lanes, then ``updates_per_step`` gradient updates."""
        assert self.envs is not None
        action = self._act(obs)
        res = self.envs.step(action)
        self._store(obs, action, res)
        spec_reward = res.reward if res.spec_reward is None else res.spec_reward  # unshaped
        self.ep_return += self.cfg.gamma ** self.ep_len * spec_reward
        self.ep_len += 1
        self.state.step += 1
        next_obs = res.obs
        done = res.done
        if done.any():
            self.recent.extend(self.ep_return[done].tolist())
            self.ep_return[done], self.ep_len[done] = 0.0, 0
            for i in np.flatnonzero(done):
                self.state.episode[i] += 1
            next_obs = res.obs.copy()
            next_obs[done] = self._reset_lanes(done)
        if self.state.step >= self.cfg.learning_starts and len(self.buffer) >= self.cfg.batch_size:
            for _ in range(self.cfg.updates_per_step):
                self.stats.add(self.agent.update(self.buffer.sample(self.cfg.batch_size)))
        return next_obs

    def _store(self, obs: np.ndarray, action: np.ndarray, res: Any) -> None:
        """Put step k's transition in the replay buffer (``critic_input = "plant"``: the row of
        decision k − D, relabelled to the state at which its action was applied; under changing
        delays the row of the decision applied in the last step)."""
        reward = res.reward.astype(np.float32)
        self.divergence.see_rewards(reward)
        assert self.critic is not None
        for row_obs, act, rew, next_obs, terminated, truncated, priv, next_priv in self.critic.rows(
                obs, action, reward, res):
            extra: dict[str, Any] = {"truncated": truncated} if self.cfg.n_step > 1 else {}
            if priv is not None:
                extra.update(priv=priv, next_priv=next_priv)
            self.buffer.add(row_obs, act, rew, next_obs, terminated, **extra)

    def _after_step(self, rep: Reporter) -> None:
        step, cfg = self.state.step, self.cfg
        if step % CHECK_EVERY == 0:
            self._check_finite()
            if self.stop_when is not None and not self.stop_requested and self.stop_when():
                self.stop_requested = True
                rep.message("stop requested: finishing the current episode to save a checkpoint")
            rep.tick(step, {"recent_return": float(np.mean(self.recent)) if self.recent else None,
                            "success_rate": self.state.last_success,
                            "alpha": self.stats.latest_alpha()})
        if step % cfg.eval_every == 0:
            self._evaluate(rep)
        boundary = not self.ep_len.any()
        due = step // cfg.checkpoint_every > (self._ckpt_step() // cfg.checkpoint_every)
        if boundary and due:
            self._checkpoint(rep)

    def _ckpt_step(self) -> int:
        """Step of the newest checkpoint written or resumed from (0 before the first)."""
        return 0 if self.last_ckpt is None else (checkpoint.step_of(self.last_ckpt) or 0)

    def wall_time(self) -> float:
        """Seconds of training in this folder, across resumes (time lost to a crash excluded)."""
        return self.wall_base + (now() - self.t_open)

    def _finish(self, rep: Reporter, interrupted: bool, stopped_by: int | None = None) -> TrainResult:
        if not interrupted and self.last_eval_step != self.state.step:
            self._evaluate(rep)
        if self._ckpt_step() != self.state.step or self.last_ckpt is None:
            self._checkpoint(rep)
        self._record_memory(rep)
        if interrupted:
            rep.message(f"stopped at step {self.state.step}; checkpoint {self.last_ckpt}\n"
                        f"resume with: {resume_command(self.out)}")
        return TrainResult(self.out, self.state.step, "interrupted" if interrupted else "done",
                           self.last_ckpt, stopped_by if interrupted else None)

    def _record_memory(self, rep: Reporter) -> None:
        """run.json's ``peak_rss_mib``: this process's peak resident memory (buffer included)."""
        from stlc.training.memory import record_peak
        from stlc.training.run_dir import read_run_json, write_run_json

        info = record_peak(dict(read_run_json(self.out)))
        if "peak_rss_mib" in info:
            write_run_json(self.out, info)
            if rep.mode != "none":
                rep.message(f"peak memory {info['peak_rss_mib']:.0f} MiB (run.json: peak_rss_mib)")

    # ------------------------------------------------------------------ checks, eval, save
    def _check_finite(self) -> None:
        bad = self.stats.first_bad()
        if bad is None:
            self.finite_at = self.state.step
            return
        key, s = bad
        last = f"the last good checkpoint is {self.last_ckpt}" if self.last_ckpt \
            else "no checkpoint was written"
        # checks run every CHECK_EVERY steps and at each evaluation and checkpoint, so the
        # last one passed bounds when it went bad better than CHECK_EVERY does
        raise NonFiniteError(
            f"training diverged: {key} became non-finite (NaN/inf) for seed {self.seeds[s]} "
            f"by step {self.state.step} (still finite at step {self.finite_at}); stopping; {last}")

    def _evaluate(self, rep: Reporter) -> None:
        self._check_finite()
        cfg, st = self.cfg, self.state
        if self.eval_envs is None:
            self.eval_envs = self.make_eval_batch(self.S * cfg.eval_episodes)
        result = evaluate(self.agent, self.eval_envs, n_seeds=self.S, episodes=cfg.eval_episodes,
                          gamma=cfg.gamma, eval_seed=cfg.eval_seed)
        rate = (st.step - self.last_eval_step) / max(self.train_time, 1e-9)
        st.wall_time_s = self.wall_time()
        losses = self.stats.columns(self.S)
        rows = [{"step": st.step, "seed": seed, **result.summary(i), **losses[i],
                 "wall_time_s": st.wall_time_s, "steps_per_s": rate}
                for i, seed in enumerate(self.seeds)]
        self.progress.append(rows)
        rep.evaluation(st.step, rows)
        self.divergence.after_evaluation(st.step, rows, self.stats, rep.message)
        self.stats.reset()
        self.train_time, self.last_eval_step = 0.0, st.step
        st.last_success = float(result.success.mean())
        score = [st.last_success, float(result.returns.mean())]
        if st.best is None or score > st.best:
            st.best = score
            save_checkpoint(self, "best", with_buffer=False)

    def _checkpoint(self, rep: Reporter) -> None:
        self._check_finite()
        self.state.recent_returns = list(self.recent)
        self.last_ckpt = save_checkpoint(self, f"ckpt_{self.state.step}", with_buffer=True)
        checkpoint.prune(self.out, self.cfg.keep_checkpoints, keep_also=self.divergence.kept)

