"""NaN rule for predicates: a side that is NaN/inf on a finite trace raises TraceError (where, when, which)."""
from __future__ import annotations

import importlib.util
import re
import warnings

import numpy as np
import pytest

import stlc
from stlc.compile.codegen import emit_module
from stlc.errors import TraceError

TEXT = """signal x, y
ratio = x / y >= 1
spec G[0,3] (F[0,2] ratio and F[0,1] abs(x) * 2 <= 5)
"""


@pytest.fixture(scope="module")
def spec():
    return stlc.loads(TEXT, "ratio.stl")


@pytest.fixture(scope="module")
def emitted(spec, tmp_path_factory):
    path = tmp_path_factory.mktemp("nan") / "ratio_module.py"
    path.write_text(emit_module(spec), encoding="utf-8")
    module_spec = importlib.util.spec_from_file_location("ratio_module", path)
    module = importlib.util.module_from_spec(module_spec)
    module_spec.loader.exec_module(module)
    return module


def message(batch: int, time: int, value: str = "inf") -> str:
    return re.escape(f"predicate x / y >= 1 at 2:9 evaluates to {value} at batch index {batch}, "
                     f"time step {time}")


def traces(batch: int = 4, steps: int = 8) -> np.ndarray:
    return np.ones((batch, steps, 2))


def test_numpy_names_predicate_batch_and_time(spec):
    x = traces()
    x[2, 5, 1] = 0.0
    for run in (spec.robustness, spec.satisfied):
        with pytest.raises(TraceError, match=message(2, 5)):
            run(x)
    x[2, 5, 1], x[1, 4] = 1.0, 0.0                     # 0 / 0 = nan
    with pytest.raises(TraceError, match=message(1, 4, "nan")):
        spec.robustness(x)


def test_torch_and_emitted_module_agree(spec, emitted):
    torch = pytest.importorskip("torch")
    x = traces()
    x[3, 2, 1] = 0.0
    with pytest.raises(TraceError, match=message(3, 2)):
        spec.robustness(torch.from_numpy(x))
    with pytest.raises(TraceError, match=message(3, 2)):
        spec.robustness(torch.from_numpy(x).float().requires_grad_(), temperature=0.1)
    for run in (emitted.robustness, emitted.satisfied):
        with pytest.raises(emitted.TraceError, match=message(3, 2)):
            run(x)


def test_batch_index_is_absolute_across_chunks(spec):
    torch = pytest.importorskip("torch")
    x = np.ones((3000, 400, 2))                         # several chunks in numpy and torch
    x[2777, 4, 1] = 0.0
    with pytest.raises(TraceError, match=message(2777, 4)):
        spec.robustness(x)
    before = torch.get_num_threads()
    torch.set_num_threads(1)                            # torch runs row blocks on one thread
    try:
        with pytest.raises(TraceError, match=message(2777, 4)):
            spec.robustness(torch.from_numpy(x))
    finally:
        torch.set_num_threads(before)


def test_steps_the_formula_does_not_need_are_not_reported(spec):
    x = traces(2, 12)
    x[0, 11, 1] = 0.0                                   # hrz = 5: steps beyond it are unread
    np.testing.assert_array_equal(spec.robustness(x), spec.robustness(traces(2, 12)))
    x = traces(1, 12)
    x[0, 11, 1] = 0.0                                   # ... but all_times reads every step
    with pytest.raises(TraceError, match=message(0, 11)):
        spec.robustness(x, all_times=True)


def test_windows_and_tracker(spec):
    w = np.ones((3, spec.tau, 2))
    w[1, 0, 1] = 0.0
    with pytest.raises(TraceError, match=message(1, 0)):
        spec.flags(w)
    with pytest.raises(TraceError, match=message(1, 0)):
        spec.reward(w)
    tracker = spec.flag_tracker(3)
    tracker.reset(np.ones((3, 2)))
    tracker.update(np.ones((3, 2)))
    bad = np.ones((3, 2))
    bad[2, 1] = 0.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        with pytest.raises(TraceError, match=message(2, 2)):
            tracker.update(bad)
        tracker.reset(bad[[0, 1, 1]], mask=np.array([True, True, False]))   # row 2 keeps time
        with pytest.raises(TraceError, match=message(2, 3)):
            tracker.update(bad)


def test_specs_with_plain_predicates_have_no_checks():
    from stlc.compile.plan import predicate_checks

    paper = stlc.load("specs/two_wheeled_robot.stl")
    assert all(not predicate_checks(job.plan)[1] for job in paper.jobs)
    assert "_k.finite" not in paper.numpy_source and "_kt.finite" not in paper.torch_source
    ours = stlc.loads(TEXT)
    assert predicate_checks(ours.jobs[0].plan)[1] == (("2:9", "x / y >= 1"), ("3:38", "abs(x) * 2 <= 5"))


def test_finite_arithmetic_is_unchanged(spec):
    rng = np.random.default_rng(0)
    x = rng.uniform(0.5, 3.0, (16, 9, 2))
    ratio = x[..., 0] / x[..., 1] - 1
    other = 5 - 2 * np.abs(x[..., 0])
    inner = np.array([[min(ratio[b, t:t + 3].max(), other[b, t:t + 2].max()) for t in range(7)]
                      for b in range(16)])
    expected = [inner[b, t:t + 4].min() for b in range(16) for t in range(4)]
    got = spec.robustness(x, all_times=True)
    np.testing.assert_allclose(got[:, :4].reshape(-1), expected)
