"""Delays: an action reaches the plant exactly d_sc + d_ca steps after its observation; the
latest-packet rule for per-decision delays; delay draws are reproducible from the seed."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from stlc.env.delays import DELAY_CHUNK, DelayLine, DelaySchedule, UniformStepDelays, validate_delays
from stlc.env.taud_mdp import TauDMDP
from tests.reference.delays import latest_index, latest_packet

from plants import Integrator

PAIRS = [(sc, ca) for sc in range(3) for ca in range(4)]   # d_sc_max = 2, d_ca_max = 3, d = 5


def run_integrator(spec, actions, **kw):
    plant = Integrator()
    env = TauDMDP(plant, spec, d_sc_max=2, d_ca_max=3, **kw)
    env.reset(seed=0)
    observed = []
    for a in actions:
        obs, *_ = env.step(np.array([a], dtype=np.float64))
        observed.append(obs)
    return np.array(plant.inputs)[:, 0], observed


@pytest.mark.parametrize("d_sc,d_ca", PAIRS)
def test_impulse_reaches_plant_after_exactly_d_sc_plus_d_ca_steps(integrator_spec, d_sc, d_ca):
    for k0 in (0, 1, 4):
        actions = np.zeros(12)
        actions[k0] = 1.0
        inputs, _ = run_integrator(integrator_spec, actions, d_sc=d_sc, d_ca=d_ca)
        expected = np.zeros(12)
        expected[k0 + d_sc + d_ca] = 1.0
        np.testing.assert_array_equal(inputs, expected)


@pytest.mark.parametrize("d_sc,d_ca", PAIRS)
def test_every_input_is_the_action_of_d_steps_before(integrator_spec, d_sc, d_ca):
    actions = np.arange(1.0, 13.0)                       # a_k = k + 1, all distinct
    inputs, _ = run_integrator(integrator_spec, actions, d_sc=d_sc, d_ca=d_ca)
    D = d_sc + d_ca
    expected = np.array([actions[t - D] if t >= D else 0.0 for t in range(12)])
    np.testing.assert_array_equal(inputs, expected)


def test_idle_action_is_applied_until_the_first_decision_lands(integrator_spec):
    inputs, _ = run_integrator(integrator_spec, np.full(6, 2.0), d_sc=1, d_ca=2, idle_action=[-1.0])
    np.testing.assert_array_equal(inputs, [-1, -1, -1, 2, 2, 2])


@settings(max_examples=60, deadline=None)
@given(d=st.integers(0, 6), data=st.data())
def test_delay_line_follows_latest_packet_rule(d, data):
    steps = data.draw(st.integers(1, 30))
    delays = np.array(data.draw(st.lists(st.integers(0, d), min_size=steps, max_size=steps)))
    actions = np.arange(1.0, steps + 1)
    line = DelayLine(1, 1, d, np.array([-7.0]))
    line.reset()
    got, applied = [], []
    for k in range(steps):
        got.append(float(line.send(k, np.array([[actions[k]]]), delays[k:k + 1])[0, 0]))
        applied.append(int(line.applied[0]))
    assert got == latest_packet(actions, delays, -7.0)
    assert applied == latest_index(delays)


@settings(max_examples=40, deadline=None)
@given(d=st.integers(0, 6), seed=st.integers(0, 2**16))
def test_constant_delay_fast_path_equals_the_general_rule(d, seed):
    rng = np.random.default_rng(seed)
    delays = rng.integers(0, d + 1, size=4)
    fast, general = DelayLine(4, 2, d, np.array([0.5, -0.5])), DelayLine(4, 2, d, np.array([0.5, -0.5]))
    fast.reset(constant=delays)
    general.reset()
    for k in range(3 * (d + 1) + 2):
        a = rng.normal(size=(4, 2))
        np.testing.assert_array_equal(fast.send(k, a), general.send(k, a, delays))
        np.testing.assert_array_equal(fast.applied, general.applied)
        np.testing.assert_array_equal(fast.applied, np.where(k >= delays, k - delays, -1))


def test_out_of_order_packets_hand_checked():
    # a_0 delay 3 (lands t=3), a_1 delay 1 (t=2), a_2 delay 0 (t=2), a_3 delay 3 (t=6), a_4 delay 0 (t=4)
    delays = np.array([3, 1, 0, 3, 0, 0, 0])
    line = DelayLine(1, 1, 3, np.zeros(1))
    line.reset()
    got = [float(line.send(k, np.array([[10.0 + k]]), delays[k:k + 1])[0, 0]) for k in range(7)]
    # t=0,1 idle; t=2 a_2 (a_1 lands too but is older); t=3 a_0 lands stale, a_2 held; t=4 a_4;
    # t=5 a_5; t=6 a_3 lands stale, a_6 is newest
    assert got == [0.0, 0.0, 12.0, 12.0, 14.0, 15.0, 16.0]


def test_delay_line_is_batched_per_env():
    line = DelayLine(3, 2, 2, np.zeros(2))
    line.reset()
    delays = np.array([0, 1, 2])
    us = [line.send(k, np.full((3, 2), k + 1.0), delays).copy() for k in range(4)]
    assert [u[:, 0].tolist() for u in us] == [[1, 0, 0], [2, 1, 0], [3, 2, 1], [4, 3, 2]]


def test_per_step_delays_with_the_wrapper(integrator_spec):
    plant = Integrator()
    env = TauDMDP(plant, integrator_spec, d_sc=(0, 2), d_ca=(0, 3), d_sc_max=2, d_ca_max=3,
                  delay_model="step")
    env.reset(seed=3)
    actions, delays = np.arange(1.0, 15.0), []
    for a in actions:
        *_, info = env.step(np.array([a]))
        assert 0 <= info["d_sc"] <= 2 and 0 <= info["d_ca"] <= 3
        delays.append(info["d_sc"] + info["d_ca"])
    assert len(set(delays)) > 1, "per-step delays should vary"
    assert np.array(plant.inputs)[:, 0].tolist() == latest_packet(actions, np.array(delays), 0.0)


def test_delay_draws_are_reproducible_and_in_range():
    bounds = validate_delays((0, 2), (1, 3), 2, 3)
    a, b = DelaySchedule(bounds, None, 4), DelaySchedule(bounds, None, 4)
    seen = set()
    for sched in (a, b):
        sched.seed([10, 11, 12, 13])
    for _ in range(20):
        a.reset()
        b.reset()
        np.testing.assert_array_equal(a.d_sc, b.d_sc)
        np.testing.assert_array_equal(a.d_ca, b.d_ca)
        assert np.all((a.d_sc >= 0) & (a.d_sc <= 2) & (a.d_ca >= 1) & (a.d_ca <= 3))
        seen.update(zip(a.d_sc.tolist(), a.d_ca.tolist()))
    assert len(seen) == 9                               # every pair of the ranges occurs


def test_step_model_chunks_are_reproducible_across_refills():
    bounds = validate_delays((0, 2), (0, 3), 2, 3)
    model = UniformStepDelays(bounds.d_sc, bounds.d_ca)
    runs = []
    for _ in range(2):
        sched = DelaySchedule(bounds, model, 2)
        sched.seed([5, 6])
        sched.reset()
        runs.append(np.array([sched.advance().copy() for _ in range(DELAY_CHUNK + 10)]))
    np.testing.assert_array_equal(runs[0], runs[1])
    assert runs[0].max() <= 5 and runs[0].min() >= 0


def test_env_i_of_a_schedule_equals_a_single_schedule_seeded_alike():
    bounds = validate_delays((0, 2), (0, 3), 2, 3)
    model = UniformStepDelays(bounds.d_sc, bounds.d_ca)
    many = DelaySchedule(bounds, model, 3)
    many.seed([7, 8, 9])
    many.reset()
    one = DelaySchedule(bounds, model, 1)
    one.seed([8])
    one.reset()
    for _ in range(DELAY_CHUNK + 5):
        assert many.advance()[1] == one.advance()[0]


class TooSlow:
    def sample(self, rng, steps):
        return np.tile([1, 9], (steps, 1))


def test_custom_delay_model_above_the_bound_is_refused(integrator_spec):
    env = TauDMDP(Integrator(), integrator_spec, d_sc=None, d_ca=None, d_sc_max=2, d_ca_max=3,
                  delay_model=TooSlow())
    with pytest.raises(ValueError, match=r"delay_model gave d_ca = 9, outside \[0, d_ca_max = 3\]"):
        env.reset(seed=0)
