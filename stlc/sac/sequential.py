"""The sequential SAC update of the fast path: critic step, actor step, α step, in that order.

What the authors' code does (``update_order = "sequential"``; details in ``plain.py``):
the critic steps on its loss at θ_t; the actor's loss is then taken against the updated
critic θ_Q,t+1 (its sample ã and log π are still those of θ_π,t, which has not moved);
α's loss uses a fresh sample from the updated actor θ_π,t+1 (the last B rows of the
noise). α_t is used in y and J_π. Each group takes one Adam step on its range of the
flat buffer, all at the same step count; the soft update follows (in ``agent.py``).
"""
from __future__ import annotations

from typing import Any

import torch
from torch import Tensor

from stlc.sac.networks import MLPPass
from stlc.sac.workspace import SquashedSample, Workspace


class SequentialWorkspace(Workspace):
    """The joint buffers, plus separate critic passes for (s, a) at θ_Q,t and (s, ã) at θ_Q,t+1,
    and a third actor pass on s for α's fresh sample. Attribute names match :class:`Workspace`
    where the meaning does (``q_data``, ``q_pi0``, ``g0_pi_t``, …), so the shared code reads both."""

    def __init__(self, agent: Any, B: int) -> None:
        super().__init__(agent, B)
        S, A, E = agent.n_seeds, agent.act_dim, agent.critic_obs_dim + agent.act_dim
        G = 2 * S

        def new(*shape: int) -> torch.Tensor:
            return torch.empty(shape, dtype=agent.dtype, device=agent.device)

        self.critic_data = MLPPass(agent.critic_layers, self.zc[:, :, 0].view(G, B, E), agent.critic_grads)
        self.critic_pi = MLPPass(agent.critic_layers, self.zc[:, :, 1].view(G, B, E), agent.critic_grads,
                                 grad_rows=0)
        self.q_data = self.critic_data.out_t.view(S, 2, B)
        q_pi = self.critic_pi.out_t.view(S, 2, B)
        self.q_pi0, self.q_pi1 = q_pi[:, 0], q_pi[:, 1]
        self.dq_data = new(S, 2, B)
        self.dq_data_t = self.dq_data.view(G, 1, B)
        dq_pi = new(S, 2, B)
        self.dq_pi0, self.dq_pi1, self.dq_pi_t = dq_pi[:, 0], dq_pi[:, 1], dq_pi.view(G, 1, B)
        self.g0_pi_t = self.critic_pi.g[0].transpose(1, 2)
        self.actor_fresh = MLPPass(agent.actor_layers, self.x_s)
        self.fresh = SquashedSample(self.actor_fresh.out_t, A, self.logp_const)


def update_sequential(agent: Any, w: SequentialWorkspace, stats: Tensor, policy_turn: bool = True) -> None:
    """The three steps, after ``agent.update`` has sampled [s ; s'], built y and the critic inputs;
    without ``policy_turn`` (``policy_delay``) the critic's step only."""
    B, opt, grads = w.x_s.shape[1], agent.optimizer, agent.grads.flat
    opt.tick()
    # (1) critic at θ_Q,t on (s, a): dJ_Q/dQ = 2(Q − y)/B
    w.critic_data.forward()
    torch.sub(w.q_data, w.y_b, out=w.diff)
    torch.mul(w.diff, 2.0 / B, out=w.dq_data)
    w.critic_data.backward(w.dq_data_t)
    opt.apply(grads, *agent.spans["critic."])
    if not policy_turn:
        return
    # (2) actor against θ_Q,t+1 on (s, ã): −1/B on the smaller critic (ties: Q_1)
    w.critic_pi.forward()
    torch.le(w.q_pi0, w.q_pi1, out=w.first)
    torch.mul(w.first, w.neg_inv_b, out=w.dq_pi0)
    torch.sub(w.neg_inv_b, w.dq_pi0, out=w.dq_pi1)
    w.critic_pi.backward(w.dq_pi_t)
    agent._actor_grad(w, stats[3, :, None, None])
    opt.apply(grads, *agent.spans["actor."])
    # (3) α from a fresh sample of θ_π,t+1
    w.actor_fresh.forward()
    w.fresh.run()
    agent._alpha_grad(w.fresh.logp, stats)
    opt.apply(grads, *agent.spans["log_alpha"])
