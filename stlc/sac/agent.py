"""Soft actor-critic (paper Sec. IV.A, Algorithm 2) for S independent seeds at once.

One update, for every seed, from a mini-batch (s, a, r, s', d) with d = *terminated*
(a time-limit truncation bootstraps), at the parameters θ_Q, θ_Q⁻, θ_π, α of step t:

    a', log π' = π(s'; ε')                         (no gradient)
    y    = r + γ(1 − d)(min_j Q⁻_j(s', a') − α log π')
           (n-step rows: r = R^(n), s' = s_{t+k}, γ → γ^k, the batch's ``discount``)
    J_Q  = Σ_j mean (Q_j(s, a) − y)²                (one MSE per critic, as CleanRL)
    ã, log π = π(s; ε)                             (reparameterised)
    J_π  = mean (α log π − min_j Q_j(s, ã))         (gradient into θ_π only)
    J_α  = α · mean(−log π − H_0),  α = exp(log_alpha), gradient on log_alpha
           (the paper's and CleanRL's form; ``alpha_loss = "log_alpha"``: log α·(…), as
           SB3 and the authors' code); log π detached

then (``update_order = "joint"``) one Adam step (lr for all) on θ_Q, θ_π, log_alpha
together (then log α ← max(log α, log α_min) with ``alpha_min > 0``), and the soft update
θ_Q⁻ ← ξθ_Q + (1 − ξ)θ_Q⁻ with the new θ_Q. All three
losses are evaluated at step t's parameters (as rlkit does, and as Algorithm 2's single
"update θ_Q, θ_π" line reads): this lets one actor pass serve s and s' and one critic
pass serve (s, a) and (s, ã). ``"sequential"`` (the authors' code, CleanRL, SB3: the
actor sees the just-updated critic, α a fresh sample of the updated actor) is in
``sequential.py``; ``plain.py`` is the autograd reference of both. The α in y and J_π is
α_t (detached). Min-Q ties send the gradient to Q_1 (measure zero).

Actor: tanh-squashed Gaussian, 2×H ReLU, log-std clamped to [−20, 2]. The actor and the
critics work in the normalised action box [−1, 1]^A (log π is a density there, so
H_0 = −dim U means the same for any bounds, as in SB3); ``act`` rescales to the env's
bounds and ``update`` normalises the stored env actions back.

``actor_average = r > 0`` keeps θ̄_π ← (1 − r)θ̄_π + rθ_π after each update (after the soft
target update) and runs it for deterministic actions; exploration uses θ_π.
``policy_delay = d > 1`` (sequential order only): the actor, α and θ̄_π step on every d-th update,
the critics and their targets on every one; all groups keep the one Adam step count.
``critic_input = "plant"`` (BPQL) changes only what the critics read: their state input is the
batch's ``priv``/``next_priv`` (the plant's state where the action is applied) instead of s/s'.

Forward and backward passes are written by hand (``networks.py``) over flat per-seed
batched parameters; no autograd, no host sync, nothing shared across seeds.
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import torch
from torch import Tensor

from stlc.config import TrainConfig
from stlc.sac.buffer import Batch, FullBatch
from stlc.sac.fused import LOG_STD_MAX, LOG_STD_MIN, FlatAdam
from stlc.sac.networks import (
    FlatParams,
    SeedGenerators,
    action_box,
    critic_width,
    derived_seed,
    init_mlp_,
    mlp_forward,
    mlp_shapes,
)
from stlc.sac.sequential import SequentialWorkspace, update_sequential
from stlc.sac.workspace import Workspace

STATS = ("critic_loss", "actor_loss", "alpha_loss", "alpha", "entropy", "q")
"""Keys of the dict returned by :meth:`SACAgent.update`, each a ``(S,)`` tensor."""
_POLICY_ROWS = [1, 2, 4]
"""The rows of STATS that only an actor/α step computes (``policy_delay``)."""


def is_policy_turn(update: int, policy_delay: int) -> bool:
    """Whether update number ``update`` (0-based) steps the actor and α: every ``policy_delay``-th
    (TD3's count: the 2nd, 4th, … of policy_delay = 2, so the actor sees critics just stepped)."""
    return policy_delay == 1 or (update + 1) % policy_delay == 0


def check_noise(noise: np.ndarray | None, obs: np.ndarray, n_seeds: int, act_dim: int,
                deterministic: bool) -> np.ndarray | None:
    """The caller's exploration draws ``(S, act_dim)`` for one observation per seed, checked
    (both learners' ``act``): finite, and only where an action is sampled."""
    if noise is None:
        return None
    noise = np.asarray(noise, dtype=np.float64)
    if deterministic or obs.ndim != 2:
        raise ValueError("act: noise is given for sampled actions of one observation per seed only")
    if noise.shape != (n_seeds, act_dim) or not np.isfinite(noise).all():
        raise ValueError(f"act: noise must be finite, of shape ({n_seeds}, {act_dim}); got {noise.shape}")
    return noise


class SACAgent(SeedGenerators):
    """S independent SAC learners with batched networks (see the module docstring).

    >>> agent = SACAgent(3, 1, -2.0, 2.0, TrainConfig(hidden=8), seeds=(0, 1))
    >>> agent.act(np.zeros((2, 3), np.float32)).shape
    (2, 1)
    """

    def __init__(self, obs_dim: int, act_dim: int, action_low: float | np.ndarray,
                 action_high: float | np.ndarray, config: TrainConfig,
                 seeds: Sequence[int] = (0,), device: str | torch.device | None = None,
                 dtype: torch.dtype = torch.float32, priv_dim: int = 0) -> None:
        self.config = config
        self.seeds = [int(s) for s in seeds]
        self.n_seeds = S = len(self.seeds)
        if S == 0:
            raise ValueError("SACAgent: need at least one seed")
        if config.critic_layernorm or config.critic_privileged:
            raise ValueError("SACAgent: critic_layernorm and critic_privileged are built on PlainSAC only "
                             "(learner = \"plain\")")
        self.obs_dim, self.act_dim = obs_dim, act_dim
        self.reads_plant = config.critic_input == "plant"
        if self.reads_plant != (priv_dim > 0):
            raise ValueError("SACAgent: critic_input = \"plant\" needs priv_dim > 0 (the plant state's width), "
                             f"and priv_dim is for that critic only; got priv_dim = {priv_dim}")
        self.critic_obs_dim = critic_width(obs_dim, act_dim, priv_dim, config) - act_dim
        """Width of the critics' state input: ẑ, or the plant's state where the action is applied."""
        self.device = torch.device(device if device is not None else config.device)
        self.dtype = dtype
        if config.threads > 0:
            torch.set_num_threads(config.threads)
        self.action_scale, self.action_bias, self._unit_box = action_box(
            action_low, action_high, act_dim, dtype, self.device, "SACAgent")
        self.gamma, self.tau = config.gamma, config.tau_soft
        self.target_entropy = config.resolved_target_entropy(act_dim)
        self.log_alpha_min = math.log(config.alpha_min) if config.alpha_min > 0 else None
        """The α floor (``config.alpha_min``) as a clamp of log α after every step; None: none."""

        H = config.hidden
        shapes = {**mlp_shapes("actor", (obs_dim, H, H, 2 * act_dim), (S,)),
                  **mlp_shapes("critic", (self.critic_obs_dim + act_dim, H, H, 1), (S, 2)),
                  "log_alpha": (S,)}
        self.params = FlatParams(shapes, self.device, dtype)
        self.grads = FlatParams(shapes, self.device, dtype)
        self.target = FlatParams(mlp_shapes("critic_target", (self.critic_obs_dim + act_dim, H, H, 1), (S, 2)),
                                 self.device, dtype)
        init_gens = [torch.Generator().manual_seed(derived_seed(s, 0)) for s in self.seeds]
        init_mlp_(self.params, "actor", init_gens)
        init_mlp_(self.params, "critic", init_gens)
        self.params["log_alpha"].fill_(math.log(config.alpha_init))
        self._critic_flat = self.params.block("critic.")
        self._actor_flat = self.params.block("actor.")
        self.average_rate = config.actor_average
        self.average: FlatParams | None = None
        """The Polyak-averaged actor θ̄_π (``actor_average > 0``): what ``act(deterministic=True)`` runs."""
        if self.average_rate > 0:
            self.average = FlatParams(mlp_shapes("actor_average", (obs_dim, H, H, 2 * act_dim), (S,)),
                                      self.device, dtype)
            self.average.flat.copy_(self._actor_flat)
        self.target.flat.copy_(self._critic_flat)
        self.generators = [torch.Generator(self.device).manual_seed(derived_seed(s, 1)) for s in self.seeds]
        self.optimizer = FlatAdam(self.params.flat, config.lr)
        self.sequential = config.update_order == "sequential"
        self._workspace = SequentialWorkspace if self.sequential else Workspace
        self.spans = {net: self.params.block_span(net) for net in ("actor.", "critic.", "log_alpha")}
        self.updates = torch.zeros((), dtype=torch.int64, device=self.device)
        self.policy_delay = config.policy_delay
        if self.policy_delay > 1 and not self.sequential:
            raise ValueError("SACAgent: policy_delay > 1 needs update_order = \"sequential\"")
        self._policy_stats = torch.zeros(S, len(_POLICY_ROWS), dtype=dtype, device=self.device)
        """actor loss, α loss, entropy of each seed's last actor step: what a critic-only update
        reports (``policy_delay``; in the state, so a resumed run logs as an uninterrupted one)."""

        self.actor_layers = self.params.layers("actor")
        self.policy_layers = self.actor_layers if self.average is None else self.average.layers("actor_average")
        self.critic_layers = self.params.layers("critic")
        self.target_layers = self.target.layers("critic_target")
        self.actor_grads = self.grads.layers("actor")
        self.critic_grads = self.grads.layers("critic")
        self._work: dict[int, Workspace] = {}
        self._obs_host = torch.empty(S, 1, obs_dim, dtype=dtype)
        self._obs_np = self._obs_host.numpy()
        self._act_noise = torch.empty(S, act_dim, 1, dtype=dtype, device=self.device)

    # ------------------------------------------------------------------ state
    def _named_state(self) -> dict[str, Tensor]:
        named = {**self.params.views, **self.target.views}
        if self.average is not None:
            named.update(self.average.views)
        for name, (start, stop) in self.params.offsets.items():
            shape = self.params.shapes[name]
            named[f"adam.exp_avg.{name}"] = self.optimizer.exp_avg[start:stop].view(shape)
            named[f"adam.exp_avg_sq.{name}"] = self.optimizer.exp_avg_sq[start:stop].view(shape)
        named["adam.step"] = self.optimizer.step_count
        named["updates"] = self.updates
        if self.policy_delay > 1:
            named["policy_stats"] = self._policy_stats
        return named

    def state_dict(self) -> dict[str, Tensor]:
        """Flat name → tensor copy (safetensors-compatible): networks, target, log α, Adam, counters.

        Weights are ``nn.Linear``-shaped with leading ``(S,)`` (actor) or ``(S, 2)`` (critics).
        """
        return {k: v.detach().clone().cpu() for k, v in self._named_state().items()}

    def load_state_dict(self, d: dict[str, Tensor]) -> None:
        """Exact restore of :meth:`state_dict`; refuses missing, unexpected or misshapen entries."""
        own = self._named_state()
        missing, extra = sorted(set(own) - set(d)), sorted(set(d) - set(own))
        if missing or extra:
            raise ValueError(f"SAC state does not match this agent: missing {missing}, unexpected {extra}")
        for k, v in own.items():
            if tuple(d[k].shape) != tuple(v.shape):
                raise ValueError(f"SAC state {k!r} has shape {tuple(d[k].shape)}, this agent needs "
                                 f"{tuple(v.shape)} (different seeds, sizes or hidden width?)")
        with torch.no_grad():
            for k, v in own.items():
                v.copy_(d[k])

    # ------------------------------------------------------------------ acting
    @torch.inference_mode()
    def act(self, obs: np.ndarray, deterministic: bool = False, noise: np.ndarray | None = None) -> np.ndarray:
        """Actions in the env's bounds: obs ``(S, obs_dim)`` → ``(S, act_dim)``.

        Also takes ``(S, N, obs_dim)`` → ``(S, N, act_dim)`` (N observations per seed in
        one pass, e.g. for evaluation). Sampling noise comes from each seed's generator, or is
        ``noise`` ``(S, act_dim)``: standard-normal draws given by the caller (coloured exploration).
        ``deterministic``: tanh(μ) of the averaged actor where ``actor_average > 0``.
        """
        obs = np.asarray(obs)
        given = check_noise(noise, obs, self.n_seeds, self.act_dim, deterministic)
        if obs.ndim == 2 and obs.shape == (self.n_seeds, self.obs_dim):
            self._obs_np[:, 0] = obs  # reused host buffer: no per-step allocation
            x = self._obs_host.to(self.device, non_blocking=True)
        elif obs.ndim == 3 and obs.shape[0] == self.n_seeds and obs.shape[2] == self.obs_dim:
            x = torch.as_tensor(obs, dtype=self.dtype).to(self.device)
        else:
            raise ValueError(f"SACAgent.act: expected obs of shape ({self.n_seeds}, {self.obs_dim}) "
                             f"or ({self.n_seeds}, N, {self.obs_dim}), got {obs.shape}")
        out = mlp_forward(x, self.policy_layers if deterministic else self.actor_layers)  # (S, 2A, N)
        A = self.act_dim
        a = out[:, :A]
        if not deterministic:
            draws = self._act_noise if x.shape[1] == 1 else torch.empty_like(a)
            if given is None:
                for eps, gen in zip(draws, self.generators):
                    eps.normal_(generator=gen)
            else:
                draws.copy_(torch.as_tensor(given).reshape(draws.shape))
            std = out[:, A:].clamp(LOG_STD_MIN, LOG_STD_MAX).exp_()
            a = torch.addcmul(a, std, draws)
        a = torch.tanh(a).transpose(1, 2)  # (S, N, A)
        if not self._unit_box:
            a = torch.addcmul(self.action_bias, a, self.action_scale)
        actions: np.ndarray = a.cpu().numpy()
        return actions[:, 0] if obs.ndim == 2 else actions

    # ------------------------------------------------------------------ learning
    @torch.inference_mode()
    def update(self, batch: Batch | FullBatch, noise: Tensor | None = None) -> dict[str, Tensor]:
        """One SAC step for every seed; returns :data:`STATS` as ``(S,)`` tensors (no host sync).

        ``noise`` (tests): the standard-normal draws ``(S, 2B, A)`` for the rows [s ; s'],
        instead of drawing them from the seeds' generators; in sequential order
        ``(S, 3B, A)``, the last B rows for α's fresh sample of the updated actor.
        """
        priv: Tensor | None = getattr(batch, "priv", None)
        next_priv: Tensor | None = getattr(batch, "next_priv", None)
        if (priv is not None) != self.reads_plant:
            raise ValueError("SACAgent: a privileged critic is built on the plain learner only "
                             "(learner = \"plain\")" if priv is not None else
                             "SACAgent: critic_input = \"plant\" needs batches with priv/next_priv")
        obs, act, rew, next_obs, done = (
            t if t.device == self.device and t.dtype == self.dtype else t.to(self.device, self.dtype)
            for t in batch[:5])
        discount = getattr(batch, "discount", None)
        discount = None if discount is None else discount.to(self.device, self.dtype)
        B = obs.shape[1]
        w = self._work.get(B)
        if w is None:
            w = self._work[B] = self._workspace(self, B)
        # the returned statistics (fresh per update) double as α and −entropy buffers
        stats = torch.empty(len(STATS), self.n_seeds, dtype=self.dtype, device=self.device)
        alpha, alpha_col = stats[3], stats[3, :, None]
        torch.exp(self.params["log_alpha"], out=alpha)

        # actor on [s ; s'] in one pass; noise from each seed's own generator
        w.x_s.copy_(obs)
        w.x_n.copy_(next_obs)
        w.actor.forward()
        self._fill_noise(w, noise)
        w.pi.run()

        # target: clipped double Q of the target critics at (s', a')
        if self.reads_plant:
            assert next_priv is not None  # reads_plant: the batch is privileged (checked above)
            w.zt_obs.copy_(next_priv.to(self.device, self.dtype)[:, None])
        else:
            w.zt_obs.copy_(w.x_n_b)
        w.zt_act.copy_(w.a_n_t_b)
        w.target.forward()
        torch.minimum(w.q_next0, w.q_next1, out=w.v)
        w.v.addcmul_(alpha_col, w.logp_n, value=-1.0)
        if discount is None:
            torch.mul(done, -self.gamma, out=w.y).add_(self.gamma)  # γ(1 − d): exactly 0 at a termination
        else:  # n-step rows: γ^k(1 − d), as γ^k − γ^k·d
            torch.sub(discount, torch.mul(done, discount, out=w.y), out=w.y)
        torch.addcmul(rew, w.y, w.v, out=w.y)

        # critic inputs [(s, a) ; (s, ã)]
        if self.reads_plant:
            assert priv is not None
            w.zc_obs.copy_(priv.to(self.device, self.dtype)[:, None, None])
        else:
            w.zc_obs.copy_(w.x_s_b)
        if self._unit_box:
            w.zc_act.copy_(act[:, None])
        else:
            torch.sub(act, self.action_bias, out=w.act_n).div_(self.action_scale)
            w.zc_act.copy_(w.act_n[:, None])
        w.zc_pi.copy_(w.a_s_t_b)
        policy_turn = self._policy_turn()
        if isinstance(w, SequentialWorkspace):  # self.sequential: every workspace is one
            update_sequential(self, w, stats, policy_turn)
        else:
            self._joint_step(w, stats)
        if self.log_alpha_min is not None:  # the α floor (config.alpha_min)
            self.params["log_alpha"].clamp_(min=self.log_alpha_min)
        self.target.flat.lerp_(self._critic_flat, self.tau)
        if self.average is not None and policy_turn:
            self.average.flat.lerp_(self._actor_flat, self.average_rate)
        self.updates.add_(1)

        # critic loss, actor loss, mean Q as sums, then every row scaled at once
        torch.sum(w.diff.square_(), dim=(1, 2), out=stats[0])
        if policy_turn:
            torch.minimum(w.q_pi0, w.q_pi1, out=w.v)
            torch.sum(w.v.neg_().addcmul_(alpha_col, w.logp_s), dim=1, out=stats[1])
        torch.sum(w.q_data, dim=(1, 2), out=stats[5])
        stats.mul_(w.stat_scale)
        if self.policy_delay > 1:  # a critic-only update reports the actor's last values
            if policy_turn:
                self._policy_stats.copy_(stats[_POLICY_ROWS].T)
            else:
                stats[_POLICY_ROWS] = self._policy_stats.T
        return dict(zip(STATS, stats.unbind(0)))

    def _policy_turn(self) -> bool:
        """:func:`is_policy_turn` of this update (reads the count on the host: a sync on CUDA, paid
        only with policy_delay > 1)."""
        return self.policy_delay == 1 or is_policy_turn(int(self.updates), self.policy_delay)

    def _fill_noise(self, w: Workspace, noise: Tensor | None) -> None:
        blocks = [w.eps, w.fresh.eps] if isinstance(w, SequentialWorkspace) else [w.eps]
        if noise is None:
            for s, gen in enumerate(self.generators):
                for block in blocks:
                    block[s].normal_(generator=gen)
            return
        rows = sum(block.shape[2] for block in blocks)
        if noise.shape != (self.n_seeds, rows, self.act_dim):
            raise ValueError(f"SACAgent.update: noise must have shape {(self.n_seeds, rows, self.act_dim)}, "
                             f"got {tuple(noise.shape)}")
        start = 0
        for block in blocks:
            block.copy_(noise[:, start:start + block.shape[2]].transpose(1, 2))
            start += block.shape[2]

    def _joint_step(self, w: Workspace, stats: Tensor) -> None:
        """Both critics on [(s, a) ; (s, ã)] in one pass, every gradient at θ_t, one Adam step."""
        B = w.x_s.shape[1]
        w.critic.forward()
        # dJ/dQ: critic rows 2(Q − y)/B; policy rows −1/B on the smaller critic (ties: Q_1)
        torch.sub(w.q_data, w.y_b, out=w.diff)
        torch.mul(w.diff, 2.0 / B, out=w.dq_data)
        torch.le(w.q_pi0, w.q_pi1, out=w.first)
        torch.mul(w.first, w.neg_inv_b, out=w.dq_pi0)
        torch.sub(w.neg_inv_b, w.dq_pi0, out=w.dq_pi1)
        w.critic.backward(w.dq_t)
        self._actor_grad(w, stats[3, :, None, None])
        self._alpha_grad(w.logp_s, stats)
        self.optimizer.step(self.grads.flat)

    def _actor_grad(self, w: Workspace, alpha_3d: Tensor) -> None:
        """J_π's gradient through ã = tanh(μ + σε) (the critics' input gradient, after their
        backward on the (s, ã) rows) and through log π, rows of s; into the actor's gradient."""
        B = w.x_s.shape[1]
        torch.bmm(w.w0_act_t, w.g0_pi_t, out=w.da2)
        torch.sum(w.da2_v, dim=1, out=w.da)
        torch.mul(w.a_s, w.a_s, out=w.t_s)
        torch.addcmul(w.da, w.da, w.t_s, value=-1.0, out=w.d_mu)  # d_a·(1 − a²)
        w.d_mu.addcmul_(w.a_s, alpha_3d, value=2.0 / B)  # + (α/B)·∂log π/∂u, ∂log π/∂u = 2a
        torch.mul(w.std_s, w.eps_s, out=w.d_ls)
        w.d_ls.mul_(w.d_mu).sub_(alpha_3d, alpha=1.0 / B)  # ∂u/∂log σ = σε, ∂log π/∂log σ = −1
        torch.eq(w.log_std_s, w.raw_s, out=w.clamp_ok)
        w.d_ls.mul_(w.clamp_ok)
        w.actor.backward(w.d_out)

    def _alpha_grad(self, logp: Tensor, stats: Tensor) -> None:
        """dJ_α/dlog α into the gradient, J_α into ``stats[2]``; log π from α's sample, ``(S, B)``.

        J = α·mean(−log π − H_0) has itself as gradient; J = log α·(…) has mean(−log π − H_0).
        """
        neg_entropy, grad = stats[4], self.grads["log_alpha"]
        torch.mean(logp, dim=1, out=neg_entropy)
        torch.add(neg_entropy, self.target_entropy, out=grad).neg_()
        if self.config.alpha_loss == "alpha":
            grad.mul_(stats[3])
            stats[2].copy_(grad)
        else:
            torch.mul(grad, self.params["log_alpha"], out=stats[2])
