"""Coloured exploration noise (noise_beta): the sequences against a plain inverse DFT and their
spectrum, the per-episode streams, both learners' act with given draws, and the loop's use of it."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import stlc
from stlc.config import validate
from stlc.errors import UsageError
from stlc.sac.agent import SACAgent
from stlc.sac.plain import PlainSAC
from stlc.training.colored_noise import NOISE_STREAM, EpisodeNoise, powerlaw_gaussian
from stlc.training.envs import EnvFactory
from stlc.training.loop import train
from tests.paper_config import paper_config
from tests.short_spec import SHORT_ROBOT_SPEC


def reference_sequence(beta: float, length: int, rng: np.random.Generator) -> np.ndarray:
    """Timmer & König written out for one dimension: amplitudes f^(−β/2) (f = 1/L standing in for
    0), random real and imaginary parts, x_t = (1/L)·Σ_{k=−L/2}^{L/2} c_k e^{2πikt/L} summed term
    by term, then divided by the standard deviation that sum has."""
    half = length // 2
    amp = [(max(k, 1) / length) ** (-beta / 2) for k in range(half + 1)]
    re = [rng.standard_normal() * amp[k] for k in range(half + 1)]
    im = [rng.standard_normal() * amp[k] for k in range(half + 1)]
    re[0] = im[0] = 0.0
    nyquist = length % 2 == 0
    if nyquist:
        im[half] = 0.0
    variance = 0.0
    for k in range(1, half + 1):
        variance += (amp[k] ** 2 if nyquist and k == half else 4 * amp[k] ** 2) / length ** 2
    out = []
    for t in range(length):
        x = 0.0
        for k in range(1, half + 1):
            angle = 2 * math.pi * k * t / length
            term = re[k] * math.cos(angle) - im[k] * math.sin(angle)
            x += term if nyquist and k == half else 2 * term
        out.append(x / length / math.sqrt(variance))
    return np.array(out)


@settings(max_examples=60, deadline=None)
@given(beta=st.floats(0.0, 2.0), length=st.integers(2, 40), seed=st.integers(0, 2**32 - 1))
def test_a_sequence_is_the_inverse_dft_of_its_coefficients(beta: float, length: int, seed: int) -> None:
    got = powerlaw_gaussian(beta, length, 1, np.random.default_rng(seed))[:, 0]
    np.testing.assert_allclose(got, reference_sequence(beta, length, np.random.default_rng(seed)),
                               rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("beta", [0.0, 1.0, 2.0])
@pytest.mark.parametrize("length", [64, 65])
def test_every_step_is_unit_normal_and_the_spectrum_falls_as_f_to_the_minus_beta(beta: float, length: int) -> None:
    rng = np.random.default_rng(7)
    x = np.stack([powerlaw_gaussian(beta, length, 3, rng) for _ in range(1500)])   # (n, L, dims)
    np.testing.assert_allclose(x.var(axis=(0, 2)), 1.0, atol=0.12)       # each step, over draws
    assert abs(x.var() - 1.0) < 0.03
    power = (np.abs(np.fft.rfft(x, axis=1)) ** 2).mean(axis=(0, 2))[1:-1]
    freqs = np.fft.rfftfreq(length)[1:-1]
    slope = np.polyfit(np.log(freqs), np.log(power), 1)[0]
    assert abs(slope + beta) < 0.1, slope
    lag1 = np.mean(x[:, 1:] * x[:, :-1])
    assert (lag1 > 0.5) if beta >= 1 else abs(lag1) < 0.05


def test_bad_colours_and_lengths_are_refused() -> None:
    with pytest.raises(ValueError, match="beta"):
        powerlaw_gaussian(float("nan"), 8, 1, np.random.default_rng(0))
    with pytest.raises(ValueError, match="length"):
        powerlaw_gaussian(1.0, 1, 1, np.random.default_rng(0))
    for bad in (-0.5, 2.5, float("inf")):
        with pytest.raises(UsageError, match="noise_beta"):
            validate(paper_config(noise_beta=bad))


def test_an_episode_stream_is_a_function_of_seed_and_episode() -> None:
    noise = EpisodeNoise(1.0, 2, n_lanes=2, length=16)
    noise.reset(np.array([True, True]), [5, 6], [3, 0])
    block = lambda seed, ep, i: powerlaw_gaussian(1.0, 16, 2, np.random.default_rng([seed, NOISE_STREAM, ep, i]))  # noqa: E731
    np.testing.assert_array_equal(noise.at(np.array([0, 4])), np.stack([block(5, 3, 0)[0], block(6, 0, 0)[4]]))
    # past the block's length the same episode goes on with its next block
    np.testing.assert_array_equal(noise.at(np.array([19, 15])), np.stack([block(5, 3, 1)[3], block(6, 0, 0)[15]]))
    noise.reset(np.array([False, True]), [6], [1])                    # lane 1 starts its next episode
    np.testing.assert_array_equal(noise.at(np.array([1, 1])), np.stack([block(5, 3, 0)[1], block(6, 1, 0)[1]]))


@pytest.mark.parametrize("learner", [SACAgent, PlainSAC])
def test_given_draws_act_as_the_policy_sample_tanh_mu_plus_sigma_eps(learner: type) -> None:
    cfg = paper_config(hidden=8)
    low, high = np.array([-1.0, 0.0]), np.array([1.0, 2.0])
    agent = learner(3, 2, low, high, cfg, seeds=(4, 5))
    obs = np.random.default_rng(0).normal(size=(2, 3)).astype(np.float32)
    np.testing.assert_allclose(agent.act(obs, noise=np.zeros((2, 2))), agent.act(obs, deterministic=True),
                               rtol=1e-6, atol=1e-6)
    eps = np.random.default_rng(1).normal(size=(2, 2))
    sampled = agent.act(obs, noise=eps)
    again = agent.act(obs, noise=eps)
    np.testing.assert_array_equal(sampled, again)                      # no generator is read
    mean = (agent.act(obs, deterministic=True) - (low + high) / 2) / ((high - low) / 2)
    # σ from two draws: atanh of the scaled action is μ + σ·ε, linear in ε
    pre = np.arctanh(np.clip((sampled - (low + high) / 2) / ((high - low) / 2), -1 + 1e-7, 1 - 1e-7))
    pre2 = np.arctanh(np.clip((agent.act(obs, noise=2 * eps) - (low + high) / 2) / ((high - low) / 2),
                              -1 + 1e-7, 1 - 1e-7))
    np.testing.assert_allclose(2 * pre - np.arctanh(mean), pre2, rtol=1e-3, atol=1e-3)
    with pytest.raises(ValueError, match="noise"):
        agent.act(obs, noise=np.zeros((2, 3)))
    with pytest.raises(ValueError, match="noise"):
        agent.act(obs, deterministic=True, noise=eps)


def test_fast_and_plain_act_alike_with_given_draws() -> None:
    cfg = paper_config(hidden=8)
    fast = SACAgent(3, 2, [-1.0, 0.0], [1.0, 2.0], cfg, seeds=(4, 5))
    plain = PlainSAC(3, 2, [-1.0, 0.0], [1.0, 2.0], cfg, seeds=(4, 5))
    obs = np.random.default_rng(0).normal(size=(2, 3)).astype(np.float32)
    eps = np.random.default_rng(2).normal(size=(2, 2))
    np.testing.assert_allclose(fast.act(obs, noise=eps), plain.act(obs, noise=eps), rtol=1e-6, atol=1e-6)


def test_the_loop_explores_with_each_episodes_coloured_draws(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Every sampled training action gets the draw of its lane's (seed, episode) stream at its step."""
    seen: list[tuple[np.ndarray, np.ndarray]] = []
    original = SACAgent.act

    def recording(self: SACAgent, obs: np.ndarray, deterministic: bool = False, noise: np.ndarray | None = None):
        if not deterministic:
            seen.append((np.array(noise), obs.copy()))
        return original(self, obs, deterministic, noise)

    monkeypatch.setattr(SACAgent, "act", recording)
    cfg = paper_config(steps=30, hidden=8, buffer_size=100, batch_size=4, learning_starts=6, eval_every=30,
                       eval_episodes=1, checkpoint_every=30, threads=1, d_sc=1, d_ca=1, d_sc_max=2,
                       d_ca_max=2, noise_beta=1.0)
    train(EnvFactory(), stlc.loads(SHORT_ROBOT_SPEC), cfg, tmp_path / "run", seeds=[0, 3], progress="none")
    assert len(seen) == 30 - 6
    episode_steps = 12                   # the short spec: T = 12 decisions an episode
    for i, (noise, _) in enumerate(seen):
        step = 6 + i
        episode, at = divmod(step, episode_steps)
        want = [powerlaw_gaussian(1.0, 1024, 2, np.random.default_rng([seed, NOISE_STREAM, episode, 0]))[at]
                for seed in (0, 3)]
        np.testing.assert_array_equal(noise, np.stack(want))
