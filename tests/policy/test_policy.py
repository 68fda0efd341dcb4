"""load_policy / Policy / Controller: the live controller rebuilds exactly the τd-MDP's ẑ and actions."""
from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import gymnasium
import numpy as np
import pytest

import stlc
from stlc.errors import TraceError, UsageError
from stlc.policy.core import Actor
from stlc.training.envs import wrap

sys.path.insert(0, str(Path(__file__).resolve().parent))
from tiny_run import make_tiny_run


@pytest.fixture(scope="module", autouse=True)
def one_thread():
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    return make_tiny_run(tmp_path_factory.mktemp("policy"))


def episode(policy, seed, config=None):
    """One τd-MDP episode under ``policy.act``: observations, actions, plant states, success."""
    cfg = config or policy.config
    plant = gymnasium.make(policy.env_id, disable_env_checker=True)
    env = wrap(plant, policy.spec, cfg, policy.obs_scale)
    obs, _ = env.reset(seed=seed)
    observations, actions, done = [], [], False
    while not done:
        observations.append(obs)
        actions.append(policy.act(obs))
        obs, _, term, trunc, info = env.step(actions[-1])
        done = term or trunc
    return np.array(observations), np.array(actions), env.trajectory, bool(info["is_success"])


def drive(controller, states, steps):
    controller.reset(states[0])
    actions, observations = [], []
    for k in range(steps):
        actions.append(controller.step(states[k]))
        observations.append(controller.observation())
    return np.array(actions), np.array(observations)


def closed_loop(controller, spec, seed, d_total):
    """The plant under the controller with a constant total delay, in plain numpy (no τd-MDP)."""
    plant = gymnasium.make("stlc/TwoWheeledRobot-v0", disable_env_checker=True)
    x, _ = plant.reset(seed=seed)
    states, sent = [x], []
    controller.reset(x)
    for k in range(spec.horizon):
        sent.append(controller.step(x))
        u = sent[k - d_total] if k >= d_total else np.zeros(2)
        x = plant.step(u)[0]
        states.append(x)
    traj = np.array(states)
    return traj, bool(spec.satisfied(traj))


def test_act_matches_the_torch_actor(run):
    from stlc.sac.agent import SACAgent
    from stlc.training import checkpoint

    policy = run.policy(seed=1)
    assert (policy.seed, policy.checkpoint) == (1, "best")
    ck = checkpoint.load(checkpoint.resolve(run.folder, "best"))
    agent = SACAgent(policy.obs_dim, policy.act_dim, -1.0, 1.0, policy.config, seeds=[0, 1])
    agent.load_state_dict(ck.weights)
    obs = np.random.default_rng(0).normal(0, 1, (2, 50, policy.obs_dim)).astype(np.float32)
    torch_actions = agent.act(obs, deterministic=True)[1]
    np.testing.assert_allclose(policy.act(obs[1]), torch_actions, atol=2e-6)
    assert policy.act(obs[1, 0]).shape == (policy.act_dim,)
    # a lone row and a batch's row agree to rounding only: BLAS may sum them in different orders
    # (an AMD EPYC's OpenBLAS: 3e-8 apart; an Intel Xeon's: bit for bit)
    np.testing.assert_allclose(policy.act(obs[1, 0]), policy.act(obs[1])[0], rtol=1e-6, atol=1e-7)


def test_controller_reproduces_a_taud_mdp_episode(run):
    policy = stlc.load_policy(run.folder, "latest", seed=0)
    obs, actions, traj, success = episode(policy, seed=11)
    got, seen = drive(policy.controller(), traj, len(actions))
    np.testing.assert_array_equal(seen, obs)
    np.testing.assert_array_equal(got, actions)
    d_total = policy.config.d_sc + policy.config.d_ca
    loop_traj, loop_success = closed_loop(policy.controller(), policy.spec, 11, d_total)
    np.testing.assert_array_equal(loop_traj, traj)
    assert loop_success == success


def test_success_matches_over_many_initial_states(run):
    policy = run.policy()
    d_total = policy.config.d_sc + policy.config.d_ca
    outcomes = []
    for seed in range(12):
        _, _, _, success = episode(policy, seed)
        outcomes.append((success, closed_loop(policy.controller(), policy.spec, seed, d_total)[1]))
    assert all(a == b for a, b in outcomes)
    assert len({a for a, _ in outcomes}) == 2, "the tiny run should both succeed and fail"


@pytest.mark.parametrize("preprocess, past_actions", [(False, True), (True, False), (False, False)])
def test_raw_window_and_tau_mdp_variants(run, preprocess, past_actions):
    base = run.policy()
    cfg = dataclasses.replace(base.config, preprocess=preprocess, past_actions=past_actions)
    frag = base.spec.fragment
    d = cfg.d_sc_max + cfg.d_ca_max if past_actions else 0
    obs_dim = (3 if preprocess else 3 * frag.tau) + (len(frag.kinds) if preprocess else 0) + 2 * d
    rng = np.random.default_rng(obs_dim)
    layers = [(rng.normal(0, 0.3, (16, obs_dim)), rng.normal(0, 0.1, 16)),
              (rng.normal(0, 0.3, (4, 16)), rng.normal(0, 0.1, 4))]
    policy = dataclasses.replace(base, actor=Actor(layers, -np.ones(2), np.ones(2)), config=cfg)
    obs, actions, traj, _ = episode(policy, seed=5)
    assert obs.shape[1] == obs_dim
    got, seen = drive(policy.controller(), traj, len(actions))
    np.testing.assert_array_equal(seen, obs)
    np.testing.assert_array_equal(got, actions)


def test_the_controller_holds_the_time_where_time_left_auto_puts_it(run):
    """One window decides F[0,0]'s episode, so ``auto`` appends (T − k)/T: the controller too."""
    base = run.policy()
    spec = stlc.loads("signal x, y, theta\nspec F[0,0] (F[0,9] x >= 1.25 and F[0,9] y <= 1.5)\n")
    cfg = dataclasses.replace(base.config, time_left="auto")
    assert cfg.time_left_for(spec)
    obs_dim = 3 + 2 + 2 * (cfg.d_sc_max + cfg.d_ca_max) + 1
    rng = np.random.default_rng(obs_dim)
    layers = [(rng.normal(0, 0.3, (16, obs_dim)), rng.normal(0, 0.1, 16)),
              (rng.normal(0, 0.3, (4, 16)), rng.normal(0, 0.1, 4))]
    policy = dataclasses.replace(base, actor=Actor(layers, -np.ones(2), np.ones(2)), config=cfg, spec=spec)
    obs, actions, traj, _ = episode(policy, seed=5)
    assert obs.shape[1] == obs_dim and obs[0, -1] == pytest.approx(1.0)
    got, seen = drive(policy.controller(), traj, len(actions))
    np.testing.assert_array_equal(seen, obs)
    np.testing.assert_array_equal(got, actions)


def test_actor_rescales_to_other_bounds():
    from stlc.sac.agent import SACAgent
    from tests.paper_config import paper_config

    low, high = np.array([-2.0, 0.0]), np.array([3.0, 0.5])
    agent = SACAgent(5, 2, low, high, paper_config(hidden=8), seeds=[3])
    sd = agent.state_dict()
    actor = Actor([(sd[f"actor.w{i}"][0].numpy(), sd[f"actor.b{i}"][0].numpy()) for i in range(3)],
                  low, high)
    obs = np.random.default_rng(1).normal(0, 2, (40, 5)).astype(np.float32)
    np.testing.assert_allclose(actor(obs), agent.act(obs[None], deterministic=True)[0], atol=2e-6)


def test_bad_inputs_are_clear_errors(run):
    policy = run.policy()
    ctrl = policy.controller()
    with pytest.raises(TraceError, match="reset"):
        ctrl.step([1.0, 1.0, 0.0])
    with pytest.raises(TraceError, match=r"shape \(3,\) for signals x, y, theta"):
        ctrl.reset([1.0, 1.0])
    ctrl.reset([1.0, 1.0, 0.0])
    with pytest.raises(TraceError, match="decision 0 acts on x0"):
        ctrl.step([1.0, 1.5, 0.0])
    ctrl.step([1.0, 1.0, 0.0])
    with pytest.raises(TraceError, match="signal 'y' = nan"):
        ctrl.step([1.0, float("nan"), 0.0])
    with pytest.raises(TraceError, match="observation must have shape"):
        policy.act(np.zeros(3))
    with pytest.raises(TraceError, match="not finite"):
        policy.act(np.full(policy.obs_dim, np.inf))



def test_make_env_is_the_run_s_taud_mdp_and_a_wrong_width_says_so(run):
    """A user's own TauDMDP without the run's margins has fewer flags than the actor reads: the
    error names make_env, and make_env's episode is the one evaluation ran."""
    policy = run.policy()
    obs, actions, traj, success = episode(policy, seed=5)
    env = policy.make_env()
    seen, _ = env.reset(seed=5)
    got = []
    for _a in actions:
        got.append(seen)
        seen, _, term, trunc, info = env.step(policy.act(seen))
    np.testing.assert_array_equal(np.array(got), obs)
    np.testing.assert_array_equal(env.trajectory, traj)
    assert bool(info["is_success"]) == success and (term or trunc)
    with pytest.raises(TraceError, match=r"build that env with policy\.make_env\(\)"):
        policy.act(np.zeros(policy.obs_dim - 2))

def test_load_policy_refuses_what_is_not_there(run, tmp_path):
    with pytest.raises(UsageError, match=r"seeds are \[0, 1\]"):
        stlc.load_policy(run.folder, seed=7)
    with pytest.raises(UsageError, match="no checkpoint at step 5; available steps"):
        stlc.load_policy(run.folder, checkpoint=5)
    with pytest.raises(UsageError, match="'latest', 'best' or a step"):
        stlc.load_policy(run.folder, checkpoint="newest")
    with pytest.raises(UsageError, match="not an stlc run folder"):
        stlc.load_policy(tmp_path)


def test_load_policy_refuses_a_changed_spec(run, tmp_path):
    import shutil

    copy = tmp_path / "copy"
    shutil.copytree(run.folder, copy)
    spec = copy / "spec.stl"
    spec.write_text(spec.read_text() + "\n# edited\n")
    with pytest.raises(UsageError, match="changed since"):
        stlc.load_policy(copy)


def test_a_run_with_an_averaged_actor_deploys_the_average(tmp_path):
    """load_policy (so also stlc export) runs what the run's evaluations ran: the averaged actor."""
    from stlc.sac.agent import SACAgent
    from stlc.training import checkpoint

    run = make_tiny_run(tmp_path, seeds=(0,), steps=200, actor_average=0.05)
    policy = run.policy(checkpoint="latest")
    ck = checkpoint.load(checkpoint.resolve(run.folder, "latest"))
    assert "actor_average.w0" in ck.weights
    agent = SACAgent(policy.obs_dim, policy.act_dim, -1.0, 1.0, policy.config, seeds=[0])
    agent.load_state_dict(ck.weights)
    obs = np.random.default_rng(0).normal(0, 1, (1, 20, policy.obs_dim)).astype(np.float32)
    np.testing.assert_allclose(policy.act(obs[0]), agent.act(obs, deterministic=True)[0], atol=2e-6)
    live = Actor([(ck.weights[f"actor.w{i}"][0].numpy(), ck.weights[f"actor.b{i}"][0].numpy()) for i in range(3)],
                 policy.actor.low, policy.actor.high, TraceError)
    assert not np.allclose(live(obs[0]), policy.act(obs[0]), atol=1e-4)
