"""Adam over one flat parameter tensor, and the squashed Gaussian's constants.

One optimizer step over the flat buffer that holds actor, critics and log α of every
seed is a single fused elementwise kernel (``torch._fused_adam_``, what
``torch.optim.Adam(fused=True)`` calls) instead of dozens of per-tensor ops; it is
elementwise, so each seed's slice moves exactly as under its own Adam.
"""
from __future__ import annotations

import math

import torch
from torch import Tensor

LOG_STD_MIN, LOG_STD_MAX = -20.0, 2.0
"""Clamp of the actor's log-std output (SB3's bounds; the gradient is zero outside)."""
LOG_2 = math.log(2.0)
HALF_LOG_2PI = 0.5 * math.log(2.0 * math.pi)


class FlatAdam:
    """``torch.optim.Adam`` (no weight decay, no amsgrad) on one tensor, gradients passed in.

    >>> p = torch.zeros(3); opt = FlatAdam(p, lr=0.1)
    >>> opt.step(torch.ones(3)); p
    tensor([-0.1000, -0.1000, -0.1000])
    """

    def __init__(self, param: Tensor, lr: float, betas: tuple[float, float] = (0.9, 0.999),
                 eps: float = 1e-8) -> None:
        self.param, self.lr, self.betas, self.eps = param, lr, betas, eps
        self.exp_avg = torch.zeros_like(param)
        self.exp_avg_sq = torch.zeros_like(param)
        # float32 step tensor on the parameter's device, as torch.optim.Adam keeps it;
        # the fused kernel reads it there (no host sync on CUDA).
        self.step_count = torch.zeros((), dtype=torch.float32, device=param.device)
        self.fused = _fused_available(param)

    def step(self, grad: Tensor) -> None:
        """One Adam step of every parameter (``grad`` covers the whole flat tensor)."""
        self.tick()
        self.apply(grad, 0, self.param.numel())

    def tick(self) -> None:
        """Advance the step count; then :meth:`apply` each range once (sequential SAC steps its
        critic, actor and log α ranges one after another, all at the same step count)."""
        self.step_count.add_(1)

    def apply(self, grad: Tensor, start: int, stop: int) -> None:
        """Adam update of ``param[start:stop]`` with ``grad[start:stop]`` at the current step count."""
        b1, b2 = self.betas
        p, g = self.param[start:stop], grad[start:stop]
        m, v = self.exp_avg[start:stop], self.exp_avg_sq[start:stop]
        if self.fused:
            torch._fused_adam_([p], [g], [m], [v], [], [self.step_count], lr=self.lr, beta1=b1,
                               beta2=b2, weight_decay=0.0, eps=self.eps, amsgrad=False, maximize=False)
            return
        # torch.optim.Adam's single-tensor formula (needs the step on the host: CPU only path)
        t = float(self.step_count)
        m.lerp_(g, 1 - b1)
        v.mul_(b2).addcmul_(g, g, value=1 - b2)
        denom = (v.sqrt() / math.sqrt(1 - b2**t)).add_(self.eps)
        p.addcdiv_(m, denom, value=-self.lr / (1 - b1**t))


def _fused_available(param: Tensor) -> bool:
    """The fused kernel exists for CPU and CUDA float tensors in torch >= 2.4."""
    if not hasattr(torch, "_fused_adam_") or param.device.type not in ("cpu", "cuda"):
        return False
    try:
        p = torch.zeros(2, device=param.device, dtype=param.dtype)
        torch._fused_adam_([p], [p.clone()], [p.clone()], [p.clone()], [],
                           [torch.ones((), device=param.device)], lr=0.1, beta1=0.9, beta2=0.999,
                           weight_decay=0.0, eps=1e-8, amsgrad=False, maximize=False)
    except (RuntimeError, NotImplementedError, TypeError):
        return False
    return True
