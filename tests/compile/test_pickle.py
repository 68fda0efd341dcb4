"""A CompiledSpec survives ``copy.deepcopy`` and pickle at any moment (issue 29).

Its generated programs, and torch's kernels module once a tensor was seen, are code: pickling
rebuilds the spec from its checked form, deep copies share the (immutable) spec.  gymnasium
deep-copies a wrapper's constructor arguments, and Ray and multiprocessing pickle them.
"""
from __future__ import annotations

import copy
import pickle

import gymnasium
import numpy as np
import pytest

import stlc

TEXT = "signal x, y\nspec G[0,6] F[0,3] G[0,1] x >= 0.5 and (y <= 1) U[0,4] x >= 1"


def evaluated(spec, device: str | None = None):
    """``spec`` after numpy (and, with ``device``, torch) robustness, satisfaction, flags and reward."""
    x = np.random.default_rng(0).uniform(-1, 2, (3, spec.horizon + 2, len(spec.signals)))
    spec.robustness(x), spec.satisfied(x, all_times=True)
    spec.flags(x[:, :spec.tau]), spec.reward(x[:, :spec.tau])
    spec.tightened(0.1)
    if device is not None:
        torch = pytest.importorskip("torch")
        t = torch.as_tensor(x, device=device)
        spec.robustness(t), spec.satisfied(t), spec.robustness(t, temperature=0.1)
    return spec, x


def same_spec(a, b, x) -> None:
    np.testing.assert_array_equal(a.robustness(x, all_times=True), b.robustness(x, all_times=True))
    np.testing.assert_array_equal(a.satisfied(x), b.satisfied(x))
    np.testing.assert_array_equal(a.flags(x[:, :a.tau]), b.flags(x[:, :b.tau]))
    assert (a.kind, a.tau, a.M, a.horizon, a.signals) == (b.kind, b.tau, b.M, b.horizon, b.signals)


@pytest.mark.parametrize("device", [None, "cpu", "cuda"])
def test_deepcopy_and_pickle_after_evaluations(device):
    torch = pytest.importorskip("torch") if device else None
    if device == "cuda" and not torch.cuda.is_available():
        pytest.skip("no CUDA device")
    spec, x = evaluated(stlc.loads(TEXT), device)
    assert copy.deepcopy(spec) is spec and copy.copy(spec) is spec
    again = pickle.loads(pickle.dumps(spec))
    assert again is not spec and again.checked.formula == spec.checked.formula
    assert again.checked.unrolled == spec.checked.unrolled and again.subformulas == spec.subformulas
    assert [str(p) for p in again.checked.fragment_problems] == [str(p) for p in spec.checked.fragment_problems]
    same_spec(again, spec, x)
    if device is not None:                      # the rebuilt spec evaluates tensors again
        t = torch.as_tensor(x, device=device)
        assert torch.equal(again.robustness(t).cpu(), spec.robustness(t).cpu())


def test_a_spec_inside_a_structure_and_the_agents_spec_pickle():
    spec, x = evaluated(stlc.loads(TEXT), "cpu")
    box = pickle.loads(pickle.dumps({"spec": spec, "tight": spec.tightened(0.1), "same": spec}))
    assert box["spec"] is box["same"]
    np.testing.assert_array_equal(box["tight"].robustness(x), spec.tightened(0.1).robustness(x))
    assert copy.deepcopy({"a": spec})["a"] is spec


def test_the_wrapper_takes_a_spec_that_has_seen_a_tensor():
    """What the issue hit: TauDMDP(gymnasium.make(...), spec) deep-copies its arguments."""
    text = "signal cos_th, sin_th, omega\nspec G[0,20] (F[0,4] cos_th >= 0.9 and F[0,4] abs(omega) <= 1)"
    spec, _ = evaluated(stlc.loads(text), "cpu")
    env = stlc.TauDMDP(gymnasium.make("Pendulum-v1"), spec, d_sc=1, d_ca=1, d_sc_max=1, d_ca_max=1)
    env.reset(seed=0)
    env.step(env.action_space.sample())
    clone = pickle.loads(pickle.dumps(spec))
    env = stlc.TauDMDP(gymnasium.make("Pendulum-v1"), clone, d_sc=1, d_ca=1, d_sc_max=1, d_ca_max=1)
    assert env.reset(seed=0)[0].shape == env.observation_space.shape
