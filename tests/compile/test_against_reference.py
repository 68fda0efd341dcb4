"""Every evaluator the compiler produces, held to the independent reference.

numpy (float64), torch (float64) and the emitted module must agree with
``tests/reference/semantics.py`` to 1e-12 on robustness (t = 0 and all_times) and
exactly on satisfaction, flags (raw and transformed) and reward, on hypothesis-generated
formulas (the τd-MDP fragment and full bounded STL) and traces full of ties.

The last section shows that these very checks fail on deliberately wrong evaluators
(off-by-one windows, a lax until, strictness ignored, ...): a suite that cannot fail
proves nothing.
"""
from __future__ import annotations

import importlib.util
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import Phase, find, given, settings, strategies as st
from hypothesis.errors import NoSuchExample

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests/ → `reference`

from reference import semantics as ref
from reference.mutants import MUTANTS, ReferenceEvaluator
from reference.strategies import REFERENCE, Case, cases, checked_spec, traces, windows

BETAS = (100.0, 1.0, 0.5, 300.0)
TOL = dict(rtol=1e-12, atol=1e-12)


# --------------------------------------------------------------------------- backends
def compile_checked(checked):
    return pytest.importorskip("stlc.compile.api").compile_spec(checked)


def as_numpy(value: Any) -> np.ndarray:
    if hasattr(value, "detach"):
        return value.detach().cpu().numpy()
    return np.asarray(value)


def numpy_input(data: list) -> np.ndarray:
    return np.asarray(data, dtype=np.float64)


def torch_input(data: list):
    torch = pytest.importorskip("torch")
    return torch.tensor(data, dtype=torch.float64)


INPUTS: dict[str, Callable[[list], Any]] = {"numpy": numpy_input, "torch": torch_input}


def emitted_module(compiled, tmp_path: Path, name: str):
    """Emit ``compiled`` as a standalone module, import it from its file."""
    codegen = pytest.importorskip("stlc.compile.codegen")
    source = codegen.emit_module(compiled)
    path = tmp_path / f"{name}.py"
    path.write_text(source)
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


# --------------------------------------------------------------------------- the checks
def check_traces(ev, case: Case, to_input: Callable[[list], Any]) -> None:
    """robustness at t=0 and for all t, and satisfied, against the reference."""
    phi, batch = case.formula, case.traces
    expected = [ref.rho(phi, trace, 0) for trace in batch]
    got = ev.robustness(to_input(batch))
    assert type(got).__module__.split(".")[0] == type(to_input(batch)).__module__.split(".")[0]
    got = as_numpy(got)
    assert got.shape == (len(batch),)
    np.testing.assert_allclose(got, expected, **TOL)

    expected_all = [ref.robustness_signal(phi, trace) for trace in batch]
    got_all = as_numpy(ev.robustness(to_input(batch), all_times=True))
    assert got_all.shape == (len(batch), len(batch[0]) - case.horizon)
    np.testing.assert_allclose(got_all, expected_all, **TOL)

    expected_sat = [ref.sat(phi, trace, 0) for trace in batch]
    got_sat = as_numpy(ev.satisfied(to_input(batch)))
    assert got_sat.dtype == np.bool_
    np.testing.assert_array_equal(got_sat, expected_sat)
    got_sat_all = as_numpy(ev.satisfied(to_input(batch), all_times=True))
    np.testing.assert_array_equal(got_sat_all, [ref.satisfaction_signal(phi, tr) for tr in batch])


def check_windows(ev, frag, batch: list, to_input: Callable[[list], Any]) -> None:
    """flags (transformed and raw) and reward on windows x^τ, exactly."""
    subs = frag.subformulas
    got_hat = as_numpy(ev.flags(to_input(batch)))
    assert got_hat.shape == (len(batch), len(subs))
    np.testing.assert_array_equal(got_hat, [ref.flags_hat(subs, w) for w in batch])
    got_raw = as_numpy(ev.flags(to_input(batch), raw=True))
    np.testing.assert_array_equal(got_raw, [ref.flags(subs, w) for w in batch])
    for beta in BETAS:
        got_r = as_numpy(ev.reward(to_input(batch), beta=beta))
        assert got_r.shape == (len(batch),)
        want = [ref.reward(frag.kind, frag.inner, w, beta) for w in batch]
        np.testing.assert_array_equal(got_r, want)


def window_batch(frag, case: Case) -> list:
    """Windows x^τ cut from the case's traces (every position), as a batch."""
    tau = ref.hrz(frag.inner) + 1
    return [trace[k:k + tau] for trace in case.traces for k in range(len(trace) - tau + 1)]


# --------------------------------------------------------------------------- properties
@pytest.mark.parametrize("backend", sorted(INPUTS))
@REFERENCE
@given(case=cases())
def test_full_stl_matches_reference(backend, case):
    ev = compile_checked(checked_spec(case.formula, case.signals))
    assert ev.horizon == case.horizon
    check_traces(ev, case, INPUTS[backend])


@pytest.mark.parametrize("backend", sorted(INPUTS))
@settings(REFERENCE, max_examples=min(REFERENCE.max_examples, 80))
@given(case=cases(wide=True) | cases(fragment=True, wide=True))
def test_wide_windows_match_reference(backend, case):
    ev = compile_checked(checked_spec(case.formula, case.signals, case.fragment))
    check_traces(ev, case, INPUTS[backend])
    if case.fragment is not None:
        check_windows(ev, case.fragment, window_batch(case.fragment, case), INPUTS[backend])


@pytest.mark.parametrize("backend", sorted(INPUTS))
@REFERENCE
@given(case=cases(fragment=True))
def test_fragment_matches_reference(backend, case):
    ev = compile_checked(checked_spec(case.formula, case.signals, case.fragment))
    frag = case.fragment
    assert ev.horizon == case.horizon
    assert ev.kind == frag.kind and ev.tau == ref.hrz(frag.inner) + 1
    assert len(ev.subformulas) == len(frag.subformulas)
    check_traces(ev, case, INPUTS[backend])
    check_windows(ev, frag, window_batch(frag, case), INPUTS[backend])


@pytest.mark.parametrize("backend", sorted(INPUTS))
@REFERENCE
@given(data=windows())
def test_flags_and_reward_match_reference(backend, data):
    formula, frag, signals, batch = data
    ev = compile_checked(checked_spec(formula, signals, frag))
    check_windows(ev, frag, batch, INPUTS[backend])


@settings(REFERENCE, max_examples=min(REFERENCE.max_examples, 60))
@given(case=cases(fragment=True) | cases())
def test_emitted_module_matches_reference(case, tmp_path_factory):
    compiled = compile_checked(checked_spec(case.formula, case.signals, case.fragment))
    module = emitted_module(compiled, tmp_path_factory.mktemp("emit"), "emitted_spec")
    assert tuple(module.SIGNALS) == case.signals and case.horizon == module.HORIZON
    check_traces(module, case, numpy_input)
    check_traces(module, case, torch_input)
    if case.fragment is not None:
        frag = case.fragment
        assert ref.hrz(frag.inner) + 1 == module.TAU and frag.kind == module.KIND
        assert len(module.SUBFORMULAS) == len(frag.subformulas)
        check_windows(module, frag, window_batch(frag, case), numpy_input)


@st.composite
def streams(draw: st.DrawFn):
    """A fragment spec and, per batch element, x0 followed by a stream of new states."""
    formula, frag, signals, _ = draw(windows(max_batch=1))
    steps = draw(st.integers(0, 2 * (ref.hrz(frag.inner) + 1) + 2))
    batch = draw(st.integers(1, 3))
    data = [draw(traces(len(signals), 1 + steps)) for _ in range(batch)]
    return formula, frag, signals, data


@REFERENCE
@given(data=streams())
def test_flag_tracker_matches_reference(data):
    formula, frag, signals, data = data
    ev = compile_checked(checked_spec(formula, signals, frag))
    tau, subs = ref.hrz(frag.inner) + 1, frag.subformulas
    tracker = ev.flag_tracker(len(data))
    current = [[stream[0]] * tau for stream in data]         # Definition 1: filled with x0

    def agree(got) -> None:
        np.testing.assert_array_equal(as_numpy(got), [ref.flags_hat(subs, w) for w in current])
        np.testing.assert_array_equal(as_numpy(tracker.satisfied()),
                                      [ref.sat(frag.inner, w, 0) for w in current])
        np.testing.assert_array_equal(as_numpy(tracker.reward(100.0)),
                                      [ref.reward(frag.kind, frag.inner, w, 100.0) for w in current])

    agree(tracker.reset(numpy_input([stream[0] for stream in data])))
    for k in range(1, len(data[0])):
        current = [[*w[1:], stream[k]] for w, stream in zip(current, data)]
        agree(tracker.update(numpy_input([stream[k] for stream in data])))
    current = [[stream[-1]] * tau for stream in data]        # reset mid-stream forgets the past
    agree(tracker.reset(numpy_input([stream[-1] for stream in data])))
    if len(data[0]) > 1:
        current = [[*w[1:], stream[0]] for w, stream in zip(current, data)]
        agree(tracker.update(numpy_input([stream[0] for stream in data])))


@REFERENCE
@given(case=cases(fragment=True) | cases(fragment=True, wide=True) | cases())
def test_boolean_passes_on_float32_are_exact(case):
    """compiled.py: satisfied/flags/reward do their arithmetic in float64 whatever the input
    dtype, so on float32 data they equal the reference on the (exactly widened) values."""
    ev = compile_checked(checked_spec(case.formula, case.signals, case.fragment))
    widened = np.asarray(case.traces, dtype=np.float32).astype(np.float64).tolist()
    as32 = lambda data: np.asarray(data, dtype=np.float32)          # noqa: E731
    got = as_numpy(ev.satisfied(as32(case.traces)))
    np.testing.assert_array_equal(got, [ref.sat(case.formula, tr, 0) for tr in widened])
    if case.fragment is not None:
        frag = case.fragment
        batch = window_batch(frag, Case(case.formula, case.signals, widened))
        # float32 in, float32 out: the exact values, rounded once to float32
        got_f = as_numpy(ev.flags(as32(batch)))
        assert got_f.dtype == np.float32
        np.testing.assert_array_equal(got_f, as32([ref.flags_hat(frag.subformulas, w) for w in batch]))
        got_r = as_numpy(ev.reward(as32(batch), beta=100.0))
        want = [ref.reward(frag.kind, frag.inner, w, 100.0) for w in batch]
        np.testing.assert_array_equal(got_r, as32(want))


@settings(REFERENCE, max_examples=min(REFERENCE.max_examples, 80))
@given(case=cases(fragment=True) | cases())
def test_text_round_trip_matches_reference(case):
    """The whole pipeline: print the formula, load it back, compare with the reference."""
    printer = pytest.importorskip("stlc.syntax.printer")
    api = pytest.importorskip("stlc.compile.api")
    pytest.importorskip("stlc.check.checker")
    text = f"signal {', '.join(case.signals)}\nspec {printer.to_text(case.formula)}\n"
    ev = api.loads(text)
    assert ev.horizon == case.horizon, text
    check_traces(ev, case, numpy_input)


def robot_positions(rng: np.random.Generator, shape: tuple[int, int]) -> np.ndarray:
    """States (x, y, θ) that visit region 1, region 2, their exact edges and elsewhere."""
    centres = np.array([[4.4, 4.4], [4.4, 1.9], [3.75, 5.0], [5.0, 1.25], [2.0, 3.0]])
    pick = rng.choice(len(centres), size=shape, p=[0.03, 0.03, 0.01, 0.01, 0.92])
    on_edge = np.isin(pick, (2, 3))[..., None]                 # exact corners: ties, no jitter
    xy = centres[pick] + rng.normal(0.0, 0.4, size=(*shape, 2)) * ~on_edge
    return np.concatenate([xy, rng.uniform(-3.0, 3.0, size=(*shape, 1))], axis=-1)


def test_paper_spec_windows_and_tracker_match_reference():
    """Sec. V's spec (τ = 100, spans of 100 steps): flags, reward, tracker, robustness."""
    api = pytest.importorskip("stlc.compile.api")
    spec = api.load(Path(__file__).resolve().parents[2] / "specs" / "two_wheeled_robot.stl")
    frag = spec.checked.fragment
    assert (spec.kind, spec.tau, spec.horizon, len(frag.subformulas)) == ("G", 100, 999, 2)
    rng = np.random.default_rng(3)
    win = robot_positions(rng, (6, 100))
    win[0, :, :2] = [4.4, 4.4]                        # region 1 throughout, never region 2
    subs, lists = frag.subformulas, win.tolist()
    np.testing.assert_array_equal(spec.flags(win), [ref.flags_hat(subs, w) for w in lists])
    np.testing.assert_array_equal(spec.flags(win, raw=True), [ref.flags(subs, w) for w in lists])
    np.testing.assert_array_equal(spec.reward(win), [ref.reward("G", frag.inner, w, 100.0) for w in lists])

    stream = robot_positions(rng, (2, 250))
    tracker, current = spec.flag_tracker(2), [[s[0]] * 100 for s in stream.tolist()]
    np.testing.assert_array_equal(tracker.reset(stream[:, 0]), [ref.flags_hat(subs, w) for w in current])
    for k in range(1, stream.shape[1]):
        current = [[*w[1:], s[k]] for w, s in zip(current, stream.tolist())]
        got = tracker.update(stream[:, k])
        if k % 7 == 0 or k > 230:
            np.testing.assert_array_equal(got, [ref.flags_hat(subs, w) for w in current])
            np.testing.assert_array_equal(tracker.satisfied(), [ref.sat(frag.inner, w, 0) for w in current])

    trace = robot_positions(rng, (1, 1010))
    want = [ref.rho(spec.checked.formula, trace[0].tolist(), t) for t in range(0, 11, 5)]
    np.testing.assert_allclose(spec.robustness(trace, all_times=True)[0, ::5], want, **TOL)


@REFERENCE
@given(case=cases(fragment=True) | cases())
def test_checker_horizon_and_fragment_agree_with_reference(case):
    """What the compiler is handed (horizon, fragment view) is right, too."""
    horizon = pytest.importorskip("stlc.check.horizon")
    fragment = pytest.importorskip("stlc.check.fragment")
    assert horizon.hrz(case.formula) == case.horizon
    view = fragment.fragment_of(case.formula)
    if case.fragment is not None:
        assert view == case.fragment
    elif not isinstance(view, list):
        assert view.inner == case.formula.operand


# --------------------------------------------------------------------------- can they fail?
def _fails(check: Callable[[], None]) -> bool:
    try:
        check()
    except AssertionError:
        return True
    return False


@pytest.mark.parametrize("name", sorted(MUTANTS))
def test_checks_catch_planted_bug(name):
    options, on_windows = MUTANTS[name]

    def caught(case: Case) -> bool:
        ev = ReferenceEvaluator(case, **options)
        if on_windows:
            batch = window_batch(case.fragment, case)
            return _fails(lambda: check_windows(ev, case.fragment, batch, numpy_input))
        return _fails(lambda: check_traces(ev, case, numpy_input))

    strategy = cases(fragment=True) if on_windows else cases() | cases(fragment=True)
    search = settings(max_examples=2000, deadline=None, database=None, phases=[Phase.generate])
    try:
        find(strategy, caught, settings=search)
    except NoSuchExample:  # pragma: no cover - this is the failure being tested for
        pytest.fail(f"the reference checks never noticed the planted bug {name!r}")


def test_reference_evaluator_passes_its_own_checks():
    """The unmutated adapter passes, so a caught mutant is caught for its bug."""
    @settings(REFERENCE, max_examples=40)
    @given(case=cases(fragment=True))
    def run(case):
        ev = ReferenceEvaluator(case)
        check_traces(ev, case, numpy_input)
        check_windows(ev, case.fragment, window_batch(case.fragment, case), numpy_input)
    run()
