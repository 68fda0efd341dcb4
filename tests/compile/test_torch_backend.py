"""The torch backend: types and devices, agreement with numpy, gradients against finite differences."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import stlc
from stlc.errors import TraceError

torch = pytest.importorskip("torch")
ROOT = Path(__file__).parents[2]
DEVICES = ["cpu"] + (["cuda"] if torch.cuda.is_available() else [])

SPECS = {
    "windows": "signal x, y\nspec G[0,5] (F[0,3] x <= 0.6 and y >= 0.2)",
    "until": "signal x, y\nspec (x <= 0.8) U[1,4] (y >= 0.5)",
    "until0": "signal x, y\nspec not ((x > 0.1) U[0,6] (y < 0.3)) or G[2,2] x - y >= 0",
    "arith": "signal x, y\nspec F[0,3] abs(x - y) * 2 <= 1 - y / 4",
}


@pytest.fixture(scope="module")
def paper():
    return stlc.load(ROOT / "specs" / "two_wheeled_robot.stl")


@pytest.mark.parametrize("device", DEVICES)
@pytest.mark.parametrize("dtype", ["float32", "float64"])
def test_tensors_in_tensors_out(paper, device, dtype):
    x = np.random.default_rng(0).uniform(0, 6, (5, 1000, 3))
    t = torch.tensor(x, dtype=getattr(torch, dtype), device=device)
    rho = paper.robustness(t)
    assert isinstance(rho, torch.Tensor) and rho.dtype == t.dtype and rho.device == t.device
    expected = paper.robustness(x.astype(dtype))
    np.testing.assert_allclose(rho.cpu().numpy(), expected, rtol=0, atol=1e-6 if dtype == "float32" else 0)
    single = paper.robustness(t[0])
    assert single.shape == () and float(single) == pytest.approx(float(rho[0]))
    sat = paper.satisfied(t, all_times=False)
    assert sat.dtype == torch.bool and sat.device == t.device
    np.testing.assert_array_equal(sat.cpu().numpy(), paper.satisfied(x.astype(dtype)))
    f = paper.flags(t[:, :100])
    assert isinstance(f, torch.Tensor) and f.dtype == t.dtype and f.device == t.device
    assert paper.reward(t[:, :100]).shape == (5,)


def test_integer_tensors_and_non_finite(paper):
    t = torch.zeros((1000, 3), dtype=torch.int64)
    assert paper.robustness(t).dtype == torch.float64
    bad = torch.rand((2, 1000, 3), dtype=torch.float64, requires_grad=True).detach().clone()
    bad[1, 17, 0] = math.nan
    with pytest.raises(TraceError, match=r"batch index 1, signal 'x', time step 17"):
        paper.robustness(bad.requires_grad_())


@pytest.mark.parametrize("name", sorted(SPECS))
@pytest.mark.parametrize("all_times", [False, True])
def test_gradients_match_finite_differences(name, all_times):
    """Exact mode on tie-free inputs: min/max are locally linear, gradcheck must pass."""
    spec = stlc.loads(SPECS[name])
    gen = torch.Generator().manual_seed(sum(map(ord, name)))
    x = torch.rand((3, spec.horizon + 4, 2), dtype=torch.float64, generator=gen, requires_grad=True)
    assert torch.autograd.gradcheck(lambda t: spec.robustness(t, all_times=all_times), (x,),
                                    eps=1e-7, atol=1e-6)


@pytest.mark.parametrize("name", sorted(SPECS))
def test_smooth_mode_is_smooth_and_converges(name):
    spec = stlc.loads(SPECS[name])
    gen = torch.Generator().manual_seed(7)
    x = torch.rand((2, spec.horizon + 3, 2), dtype=torch.float64, generator=gen, requires_grad=True)
    assert torch.autograd.gradcheck(lambda t: spec.robustness(t, temperature=0.1), (x,), eps=1e-6,
                                    atol=1e-5)
    exact = spec.robustness(x).detach()
    cold = spec.robustness(x, temperature=1e-5).detach()
    torch.testing.assert_close(cold, exact, atol=1e-3, rtol=0)
    rho = spec.robustness(x, temperature=0.5).sum()
    (grad,) = torch.autograd.grad(rho, x)
    assert torch.isfinite(grad).all() and (grad != 0).sum() > (torch.autograd.grad(
        spec.robustness(x).sum(), x)[0] != 0).sum()


def test_paper_gradient_flows_to_the_selected_steps(paper):
    x = torch.tensor(np.random.default_rng(3).uniform(0, 6, (2, 1000, 3)), requires_grad=True)
    paper.robustness(x).sum().backward()
    assert x.grad is not None and torch.isfinite(x.grad).all()
    assert (x.grad != 0).sum(dim=(1, 2)).tolist() == [1, 1]       # exact min/max: one element
    assert (x.grad[..., 2] == 0).all()                               # theta is never read


@pytest.mark.parametrize("text", ["G[0,2] true", "F[1,3] (x >= 0 or true)", "false U[0,2] false",
                                  "G[0,1] (y <= 1 and false)"])
@pytest.mark.parametrize("all_times", [False, True])
@pytest.mark.parametrize("temperature", [None, 0.1])
def test_a_spec_that_folds_to_a_constant_still_differentiates(text, all_times, temperature):
    """A loss built on such a spec gets a zero gradient, not "does not require grad"."""
    spec = stlc.loads(f"signal x, y\nspec {text}")
    x = torch.rand((3, spec.horizon + 4, 2), dtype=torch.float64, requires_grad=True)
    rho = spec.robustness(x, all_times=all_times, temperature=temperature)
    np.testing.assert_array_equal(rho.detach().numpy(), spec.robustness(
        x.detach().numpy(), all_times=all_times))      # a constant: the same at any temperature
    rho.sum().backward()
    assert x.grad is not None and (x.grad == 0).all()
    assert not spec.robustness(x.detach(), all_times=all_times).requires_grad


@pytest.mark.parametrize("half", ["float16", "bfloat16"])
def test_half_precision_tensors_are_computed_in_float32(paper, half):
    """numpy's float16 is promoted to float32; torch's halves are too (bfloat16 kept its 8-bit
    mantissa through every min and max: 0.0938 for an exact 0.0835)."""
    x = torch.from_numpy(np.random.default_rng(3).uniform(0, 5, (3, paper.horizon + 1, 3)))
    low = x.to(getattr(torch, half))
    got = paper.robustness(low)
    assert got.dtype == torch.float32
    torch.testing.assert_close(got, paper.robustness(low.float()), rtol=0, atol=0)
    grad_in = low.clone().requires_grad_()
    paper.robustness(grad_in, temperature=0.1).sum().backward()
    assert grad_in.grad is not None and grad_in.grad.dtype == low.dtype
