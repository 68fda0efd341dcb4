"""Every intermediate of one SAC update, allocated once per batch size, with its views.

The update (:mod:`stlc.sac.agent`) then dispatches only arithmetic into these buffers (``out=``):
no allocation, no slicing or transposing per step. That keeps the per-op overhead of an
eager update small next to its matrix work, and makes the update a static sequence of
kernels on fixed buffers.

Names, as here and in the agent: a buffer's first axis is the seed (S), the critics' second the
critic (2); suffixes say which part or view of it a name is —

* ``_s`` the rows of the sampled states s, ``_n`` those of the next states s' (one buffer holds
  both, [s ; s'], so a network pass serves the two at once);
* ``_t`` transposed (features before the batch: the layout ``bmm`` wants without a copy);
* ``_b`` a broadcast view (a ``None`` axis, e.g. over the two critics, or a 0-d constant such
  as ``neg_inv_b`` = −1/B broadcast over the batch).

They combine in order: ``a_n_t_b`` is the next states' actions, transposed, broadcast over the critics.
"""
from __future__ import annotations

from typing import Any

import torch

from stlc.sac.fused import HALF_LOG_2PI, LOG_2, LOG_STD_MAX, LOG_STD_MIN
from stlc.sac.networks import MLPPass


class SquashedSample:
    """A tanh-Gaussian sample for the actor head ``(S, 2A, R)``: ε, log σ, σ, u, a = tanh u, log π.

    The caller fills ``eps`` with standard normals, then :meth:`run` writes the rest.
    """

    def __init__(self, head_t: torch.Tensor, A: int, logp_const: torch.Tensor) -> None:
        S, R = head_t.shape[0], head_t.shape[2]

        def new(*shape: int) -> torch.Tensor:
            return torch.empty(shape, dtype=head_t.dtype, device=head_t.device)

        self.mu, self.raw, self.logp_const = head_t[:, :A], head_t[:, A:], logp_const
        self.eps, self.log_std, self.std, self.u, self.a, self.tmp, self.tmp2 = (new(S, A, R) for _ in range(7))
        self.logp = new(S, R)

    def run(self) -> None:
        torch.clamp(self.raw, LOG_STD_MIN, LOG_STD_MAX, out=self.log_std)
        torch.exp(self.log_std, out=self.std)
        torch.addcmul(self.mu, self.std, self.eps, out=self.u)
        torch.tanh(self.u, out=self.a)
        # log π = Σ_A −ε²/2 − log(2π)/2 − log σ − log(1 − tanh²u), with the stable and exact
        # log(1 − tanh²u) = 2(log 2 − |u| − log1p(e^{−2|u|})): no branch (softplus turns linear
        # past 20, which autograd's reference then differentiates ~e⁻²⁰ off 2·tanh u)
        torch.abs(self.u, out=self.tmp2)
        torch.addcmul(self.logp_const, self.eps, self.eps, value=-0.5, out=self.tmp)
        self.tmp.sub_(self.log_std).add_(self.tmp2, alpha=2.0)
        self.tmp2.mul_(-2.0).exp_().log1p_()
        self.tmp.add_(self.tmp2, alpha=2.0)
        torch.sum(self.tmp, dim=1, out=self.logp)


class Workspace:
    """Every intermediate of one update for batch size B, allocated once, with its views.

    Shapes: actor quantities ``(S, A, 2B)`` (transposed head, columns [s ; s']), critic
    inputs ``(S, 2, rows, C + A)`` seen as ``(2S, rows, C + A)``, C the critics' state width
    (D, or the plant state's with ``critic_input = "plant"``).
    """

    def __init__(self, agent: Any, B: int) -> None:
        S, D, A, dt, dev = agent.n_seeds, agent.obs_dim, agent.act_dim, agent.dtype, agent.device
        C = agent.critic_obs_dim   # the critics' state input: D, or the plant state's width
        G = 2 * S

        def new(*shape: int, dtype: torch.dtype = dt) -> torch.Tensor:
            return torch.empty(shape, dtype=dtype, device=dev)

        self.neg_inv_b = torch.tensor(-1.0 / B, dtype=dt, device=dev)
        self.logp_const = torch.tensor(-HALF_LOG_2PI - 2.0 * LOG_2, dtype=dt, device=dev)
        # actor
        self.x = new(S, 2 * B, D)
        self.x_s, self.x_n = self.x[:, :B], self.x[:, B:]
        self.actor = MLPPass(agent.actor_layers, self.x, agent.actor_grads, grad_rows=B, backprop_rows=B)
        out = self.actor.out_t
        self.mu, self.raw = out[:, :A], out[:, A:]
        self.pi = SquashedSample(out, A, self.logp_const)
        pi = self.pi
        self.eps, self.log_std, self.std, self.u, self.a = pi.eps, pi.log_std, pi.std, pi.u, pi.a
        self.logp = pi.logp
        self.logp_s, self.logp_n = self.logp[:, :B], self.logp[:, B:]
        self.a_s_t_b = self.a[..., :B].transpose(1, 2)[:, None]  # broadcast over the 2 critics
        self.a_n_t_b = self.a[..., B:].transpose(1, 2)[:, None]
        self.x_s_b, self.x_n_b = self.x_s[:, None, None], self.x_n[:, None]
        self.a_s, self.std_s, self.eps_s = self.a[..., :B], self.std[..., :B], self.eps[..., :B]
        self.log_std_s, self.raw_s = self.log_std[..., :B], self.raw[..., :B]
        # target critics at (s', a')
        zt = new(S, 2, B, C + A)
        self.zt_obs, self.zt_act = zt[..., :C], zt[..., C:]
        self.target = MLPPass(agent.target_layers, zt.view(G, B, C + A))
        q_next = self.target.out_t.view(S, 2, B)
        self.q_next0, self.q_next1 = q_next[:, 0], q_next[:, 1]
        self.v, self.y = new(S, B), new(S, B)
        self.y_b = self.y[:, None]
        # critics at [(s, a) ; (s, ã)]
        self.zc = zc = new(S, 2, 2, B, C + A)
        self.zc_obs, self.zc_act, self.zc_pi = zc[..., :C], zc[:, :, 0, :, C:], zc[:, :, 1, :, C:]
        self.act_n = new(S, B, A)
        self.critic = MLPPass(agent.critic_layers, zc.view(G, 2 * B, C + A), agent.critic_grads, grad_rows=B)
        q = self.critic.out_t.view(S, 2, 2 * B)
        self.q_data, self.q_pi0, self.q_pi1 = q[..., :B], q[:, 0, B:], q[:, 1, B:]
        self.diff = new(S, 2, B)
        dq = new(S, 2, 2 * B)
        self.dq_t = dq.view(G, 1, 2 * B)
        self.dq_data, self.dq_pi0, self.dq_pi1 = dq[..., :B], dq[:, 0, B:], dq[:, 1, B:]
        self.first = new(S, B, dtype=torch.bool)
        self.w0_act_t = agent.critic_layers[0].w[:, :, C:].transpose(1, 2)
        self.g0_pi_t = self.critic.g[0][:, B:].transpose(1, 2)
        self.da2 = new(G, A, B)
        self.da2_v = self.da2.view(S, 2, A, B)
        self.da, self.t_s = new(S, A, B), new(S, A, B)
        # actor head gradient, rows of s
        self.d_out = new(S, 2 * A, B)
        self.d_mu, self.d_ls = self.d_out[:, :A], self.d_out[:, A:]
        self.clamp_ok = new(S, A, B, dtype=torch.bool)
        self.stat_scale = torch.tensor([[1 / B], [1 / B], [1.0], [1.0], [-1.0], [1 / (2 * B)]], dtype=dt, device=dev)
