"""examples/benchmark/baselines.py (issue 30, deliverable 3): SB3's SAC on the benchmark's tasks writes
trials that stlc's own readers take, evaluated on stlc's env.  Skipped without stable-baselines3
(the ``stlc[bench]`` extra).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tests.examples.example_scripts import load_example

pytest.importorskip("stable_baselines3")

baselines = load_example("examples/benchmark/baselines.py")
TASK = "rover_reach_avoid"      # the shortest horizon (T = 24)


@pytest.fixture(scope="module")
def sweep(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Both methods on the rover for 300 steps, an evaluation of 2 episodes every 150."""
    out = tmp_path_factory.mktemp("baselines")
    lines = baselines.main(["--tasks", TASK, "--seeds", "0", "--smoke", "--serial", "--out", str(out)])
    assert len(lines) == 2, lines
    return out


@pytest.mark.slow
@pytest.mark.parametrize("method", list(baselines.METHODS))
def test_the_trial_writes_stlcs_progress_csv(sweep: Path, method: str) -> None:
    from stlc.training.run_dir import PROGRESS_COLUMNS, read_config, read_progress, read_run_json

    trial = sweep / TASK / method / "seed0"
    header = (trial / "progress.csv").read_text(encoding="utf-8").splitlines()[0]
    assert tuple(header.split(",")) == PROGRESS_COLUMNS
    rows = read_progress(trial / "progress.csv")
    assert [r["step"] for r in rows] == [150, 300] and {r["seed"] for r in rows} == {0}
    for row in rows:
        assert 0.0 <= row["success_rate"] <= 1.0 and np.isfinite(row["return_mean"])
        assert np.isfinite(row["alpha"]) and np.isfinite(row["critic_loss"]) and row["steps_per_s"] > 0
    config = read_config(trial)
    assert (config.steps, config.eval_every, config.eval_episodes, config.eval_seed) == (300, 150, 2, 12345)
    info = read_run_json(trial)
    assert info["method"] == method and info["seeds"] == [0] and info["stable_baselines3"]
    assert (trial / "spec.stl").is_file()


@pytest.mark.slow
def test_stlcs_report_reads_the_trials_and_a_rerun_skips_them(sweep: Path) -> None:
    from stlc.sweep.report import read_sweep

    curves = {c.name: c for c in read_sweep(sweep)}
    assert set(curves) == {f"{TASK}/{m}" for m in baselines.METHODS}
    assert all(c.target == 300 and c.done() == 1 for c in curves.values())
    again = baselines.main(["--tasks", TASK, "--seeds", "0", "--smoke", "--serial", "--out", str(sweep)])
    assert all("done already" in line for line in again), again


@pytest.mark.slow
def test_sb3_taud_observes_stlcs_evaluation_env(sweep: Path) -> None:
    from stlc.training.run_dir import read_run_json

    task = baselines.task(TASK)
    shape = task.make_env().observation_space.shape
    assert read_run_json(sweep / TASK / "sb3_taud" / "seed0")["obs_dim"] == shape[0]
    assert read_run_json(sweep / TASK / "sb3_delayed" / "seed0")["obs_dim"] == len(baselines.spec_of(task).signals)


def test_sb3_taud_trains_on_the_evaluation_env() -> None:
    """The training env is Task.make_env()'s τd-MDP, with the margins' units resolved as an stlc run
    resolves them: the same observation, step for step, and the same R_z; episode 0 starts where
    stlc's training of seed 0 starts it."""
    from stlc.training.env_batch import TRAIN_STREAM, episode_seed

    task = baselines.task(TASK)
    config, spec = baselines.Trial(task, "sb3_taud", 0, smoke=True).config(), baselines.spec_of(task)
    train = baselines.training_env(task.env, "sb3_taud", 0, spec, config)
    ref = task.make_env(spec_units=config.spec_units)
    assert train.observation_space == ref.observation_space == task.make_env().observation_space
    obs, _ = train.reset()
    want, _ = ref.reset(seed=episode_seed(0, TRAIN_STREAM, 0))
    assert np.array_equal(obs, want)
    for a in np.random.default_rng(0).uniform(-1, 1, (5, *ref.action_space.shape)):
        obs, r, *_ = train.step(a)
        want, r_ref, *_ = ref.step(a)
        assert np.array_equal(obs, want) and r == r_ref


def test_sb3_delayed_sees_the_newest_sample_and_is_paid_robustness() -> None:
    """x_k scaled as stlc scales it, nothing else; the reward φ's robustness on the last τ states."""
    from stlc.env.shaping import inner_spec

    task = baselines.task(TASK)
    config, spec = baselines.Trial(task, "sb3_delayed", 0, smoke=True).config(), baselines.spec_of(task)
    env = baselines.training_env(task.env, "sb3_delayed", 0, spec, config)
    engine = env.get_wrapper_attr("engine")
    shift, inv_scale = engine.state.shift, engine.state.inv_scale
    env.reset()
    inner, tau = inner_spec(engine.spec.normalized(config.signal_ranges())), int(spec.tau)
    done, rewards = False, []
    while not done:
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        x = engine.trajectory[0, engine.k]
        assert obs.shape == (len(spec.signals),)
        np.testing.assert_allclose(obs, (x - shift) * inv_scale, rtol=1e-6)
        rewards.append(reward)
        done = terminated or truncated
    rho = float(np.asarray(inner.robustness(engine.trajectory[:, -tau:])).ravel()[0])
    assert rewards[-1] == pytest.approx(np.clip(rho, -1, 1)) and all(-1 <= r <= 1 for r in rewards)
    assert "is_success" in info and "spec_reward" in info


checkpoints = baselines.sb3_checkpoint


def _pendulum_sac(seed: int = 0):  # type: ignore[no-untyped-def]
    import gymnasium
    from stable_baselines3 import SAC

    return SAC("MlpPolicy", gymnasium.make("Pendulum-v1"), seed=seed, device="cpu", buffer_size=500,
               batch_size=16, learning_starts=50, policy_kwargs={"net_arch": [16, 16]})


def _parameters(model) -> list[np.ndarray]:  # type: ignore[no-untyped-def]
    return [p.detach().numpy().copy() for p in model.policy.parameters()] + [model.log_ent_coef.detach().numpy()]


def test_a_restored_sb3_model_takes_the_update_the_saved_one_takes(tmp_path: Path) -> None:
    """Networks, optimizers, α, the buffer and both RNGs come back: the next gradient step of the
    restored model equals the saved model's, parameter for parameter."""
    model = _pendulum_sac()
    model.learn(120)
    checkpoints.save(model, tmp_path, episodes=3, extra={"wall_time_s": 1.5})
    model.train(gradient_steps=2, batch_size=16)   # from the RNG states the checkpoint holds
    fresh = _pendulum_sac(seed=7)
    counters = checkpoints.restore(fresh, tmp_path)   # puts the global RNGs back to those states
    assert counters == {"num_timesteps": 120, "episodes": 3, "extra": {"wall_time_s": 1.5}}
    assert fresh.replay_buffer.pos == 120 and np.array_equal(fresh.replay_buffer.observations[:120],
                                                             model.replay_buffer.observations[:120])
    from stable_baselines3.common.logger import configure

    fresh.set_logger(configure(None, []))   # learn() would set one; train() logs into it
    fresh.train(gradient_steps=2, batch_size=16)
    for a, b in zip(_parameters(model), _parameters(fresh), strict=True):
        np.testing.assert_array_equal(a, b)


def test_a_trial_without_a_checkpoint_has_none(tmp_path: Path) -> None:
    assert checkpoints.restore(_pendulum_sac(), tmp_path) is None


@pytest.mark.parametrize("damage", ["truncated", "pickled object", "mismatched buffer", "other network"])
def test_a_damaged_sb3_checkpoint_is_refused_by_name(tmp_path: Path, damage: str) -> None:
    """A cut file, a state file that would unpickle an object, a buffer of another step, the
    networks of another SAC: each is a CorruptCheckpoint naming the folder and saying how to start
    again, never an unpickled object or a bare traceback."""
    import torch
    from stable_baselines3 import SAC

    model = _pendulum_sac()
    model.learn(60)
    checkpoints.save(model, tmp_path, episodes=1, extra={})
    state = tmp_path / "sb3_checkpoint" / "state.pt"
    if damage == "truncated":
        state.write_bytes(state.read_bytes()[:100])
    elif damage == "pickled object":
        torch.save({"num_timesteps": 60, "payload": Path("anything")}, state)
    elif damage == "mismatched buffer":
        model.learn(10, reset_num_timesteps=False)
        torch.save({**torch.load(state, weights_only=True), "num_timesteps": 70}, state)
    else:   # the state dicts of a wider SAC
        wide = _pendulum_sac()
        wide.policy = SAC("MlpPolicy", wide.env, policy_kwargs={"net_arch": [32, 32]}, device="cpu").policy
        saved = torch.load(state, weights_only=True)
        torch.save({**saved, "policy": wide.policy.state_dict()}, state)
    with pytest.raises(checkpoints.CorruptCheckpoint, match=r"sb3_checkpoint.*delete .* to start the trial again"):
        checkpoints.restore(_pendulum_sac(), tmp_path)


@pytest.mark.slow
def test_a_stopped_trial_goes_on_from_its_checkpoint(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A trial cut after its first evaluation resumes there (rows after it computed again) and
    reaches its budget; the finished trial drops its replay buffer and is finished to stlc's
    sweep tools (collect copies it)."""
    from stlc.training.run_dir import read_progress

    args = ["--tasks", TASK, "--seeds", "0", "--smoke", "--serial", "--out", str(tmp_path),
            "--only", f"{TASK}/sb3_taud/*"]
    kept = checkpoints.drop_buffer
    monkeypatch.setattr(checkpoints, "drop_buffer", lambda folder: None)
    baselines.main(args)
    trial = tmp_path / TASK / "sb3_taud" / "seed0"
    lines = (trial / "progress.csv").read_text(encoding="utf-8").splitlines()
    (trial / "progress.csv").write_text("\n".join(lines[:-1]) + "\n", encoding="utf-8")   # as if cut at 150
    monkeypatch.setattr(checkpoints, "drop_buffer", kept)
    again = baselines.main(args)
    assert "resumed at step 150" in again[0], again
    assert [r["step"] for r in read_progress(trial / "progress.csv")] == [150, 300]
    assert not (trial / "sb3_checkpoint" / "buffer.npz").exists() and (trial / "sb3_checkpoint" / "state.pt").exists()
    from stlc.sweep.collect import collect
    from stlc.sweep.trial import is_finished

    assert is_finished(trial, 300)   # as stlc's sweep, collect and report judge a trial
    assert collect(tmp_path, tmp_path / "results") == [f"{TASK}/sb3_taud/seed0"]
