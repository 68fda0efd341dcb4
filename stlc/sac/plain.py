"""Plain soft actor-critic: nn.Linear, autograd, torch.optim.Adam, one seed at a time.

The readable reference of :class:`stlc.sac.agent.SACAgent` (same networks, same losses,
same state-dict names, same noise streams; the tests hold the two equal) and the place
to try new ideas first. ``update_order`` and ``alpha_loss`` select between:

* ``joint`` (Algorithm 2's single update line, stlc's default): J_Q, J_π and J_α all at
  step t's parameters, then one Adam step on everything.
* ``sequential``, what the authors' code (pondbooks/STL_SAC_NCSs_Ver2, ``DRL_code/sac.py``,
  the same in both variants) does each update: (1) critic step on
  Σ_j mean(Q_j(s, a) − y)², y = r + γ(1 − d)(min_j Q⁻_j(s', a') − α log π(a'|s')) with a'
  sampled from the current actor under ``no_grad``; (2) actor step on
  mean(α log π(ã|s) − min_j Q_j(s, ã)) against the *just-updated* critic; (3) a fresh
  sample ã₂ from the *just-updated* actor and a step on −mean(log α · (log π(ã₂|s) + H_0))
  (log π detached, H_0 = −dim U); (4) soft target update with ξ = 0.01 after all three.
  The α in y and J_π is the one from the previous update's α step (their ``self.alpha``;
  as a tensor it leaks a gradient into log α during the actor backward, which their
  α ``zero_grad`` then discards, so it acts detached). α_0 = 1 (log α = 0). Three Adams
  with torch defaults (betas 0.9/0.999, eps 1e-8), lr 3e-4 each, no gradient clipping,
  no weight decay; log-std clamped to [−20, 2] before sampling; 2×256 ReLU networks.
  Their log π uses log(1 − tanh²u + 1e-6); stlc uses the exact, stable
  2(log 2 − |u| − log1p(e^{−2|u|})) in both learners (softplus's linear branch past 20 would give
  autograd a derivative ~e⁻²⁰ off the fast path's exact 2·tanh u).
* ``alpha_loss``: ``alpha`` J_α = α·mean(−log π − H_0) (gradient on log α, the paper and
  CleanRL); ``log_alpha`` J_α = log α·mean(−log π − H_0) (the authors, SB3).

Candidates that exist here only (config switches, tried on this learner first):
``critic_privileged`` (``priv_dim > 0``: critic input [obs, priv, act], the actor keeps obs);
``critic_input = "plant"`` (critic input [priv, act], priv the plant's state where the action is
applied; also on the fast path);
``critic_layernorm`` (Linear–LayerNorm–ReLU hidden layers in the critics and their targets,
state names ``critic.ln_w{k}``/``ln_b{k}``; Ball et al. 2023, DroQ, CrossQ).
Both learners take ``n_step`` discounts, the ``alpha_min`` floor and the ``actor_average``
(Polyak-averaged actor for deterministic actions).

Noise for ``update``: ``(S, 2B, A)`` standard normals for the rows [s ; s'] (joint), or
``(S, 3B, A)`` for [s ; s' ; s again] (sequential: the last block is α's fresh sample).
"""
from __future__ import annotations

import copy
import itertools
import math
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager

import numpy as np
import torch
import torch.nn.functional as F
from torch import Tensor, nn

from stlc.config import TrainConfig
from stlc.sac.agent import STATS, check_noise, is_policy_turn
from stlc.sac.buffer import Batch, FullBatch
from stlc.sac.fused import HALF_LOG_2PI, LOG_2, LOG_STD_MAX, LOG_STD_MIN
from stlc.sac.networks import FlatParams, SeedGenerators, action_box, critic_width, derived_seed, init_mlp_, mlp_shapes


def mlp(sizes: Sequence[int], dtype: torch.dtype, device: torch.device,
        layernorm: bool = False) -> nn.Sequential:
    """Linear–ReLU layers; ``layernorm``: Linear–LayerNorm–ReLU in the hidden layers."""
    layers: list[nn.Module] = []
    for fan_in, fan_out in itertools.pairwise(sizes):
        layers.append(nn.Linear(fan_in, fan_out, dtype=dtype, device=device))
        if layernorm:
            layers.append(nn.LayerNorm(fan_out, dtype=dtype, device=device))
        layers.append(nn.ReLU())
    return nn.Sequential(*layers[:-2 if layernorm else -1])


def _of_type(net: nn.Module, kind: type[nn.Module]) -> list[nn.Module]:
    """The layers of one kind in an :func:`mlp`, in order (each layer is its own module)."""
    return [m for m in net.children() if isinstance(m, kind)]


def sample(actor: nn.Module, obs: Tensor, eps: Tensor) -> tuple[Tensor, Tensor]:
    """Reparameterised tanh-Gaussian action in [−1, 1]^A and its log density there."""
    mu, raw = actor(obs).chunk(2, dim=-1)
    log_std = raw.clamp(LOG_STD_MIN, LOG_STD_MAX)
    u = mu + log_std.exp() * eps
    au = u.abs()
    log_det = 2.0 * (LOG_2 - au - torch.log1p(torch.exp(-2.0 * au)))  # log(1 − tanh²u), stable, exact
    return torch.tanh(u), (-0.5 * eps**2 - HALF_LOG_2PI - log_std - log_det).sum(-1)


@contextmanager
def frozen(module: nn.Module) -> Iterator[None]:
    """Build a graph through ``module`` without its weights (gradient to its input only)."""
    params = list(module.parameters())
    for p in params:
        p.requires_grad_(False)
    try:
        yield
    finally:
        for p in params:
            p.requires_grad_(True)


def adam_step(opt: torch.optim.Optimizer, loss: Tensor) -> None:
    opt.zero_grad()
    loss.backward()
    opt.step()


class SeedLearner(nn.Module):
    """One seed's actor, twin critics, target critics and log α, with one Adam per group."""

    def __init__(self, obs_dim: int, act_dim: int, config: TrainConfig,
                 dtype: torch.dtype, device: torch.device, priv_dim: int = 0) -> None:
        super().__init__()
        self.reads_obs = config.critic_input == "observation"
        H, q_sizes = config.hidden, (critic_width(obs_dim, act_dim, priv_dim, config), config.hidden, config.hidden, 1)
        self.actor = mlp((obs_dim, H, H, 2 * act_dim), dtype, device)
        # actor_average: the Polyak-averaged actor that deterministic actions run
        self.average = copy.deepcopy(self.actor).requires_grad_(False) if config.actor_average > 0 else None
        ln = config.critic_layernorm
        self.critics = nn.ModuleList(mlp(q_sizes, dtype, device, ln) for _ in range(2))
        self.targets = nn.ModuleList(mlp(q_sizes, dtype, device, ln) for _ in range(2)).requires_grad_(False)
        self.log_alpha = nn.Parameter(torch.tensor(math.log(config.alpha_init), dtype=dtype, device=device))
        self.opts = {"actor": torch.optim.Adam(self.actor.parameters(), lr=config.lr),
                     "critic": torch.optim.Adam(self.critics.parameters(), lr=config.lr),
                     "alpha": torch.optim.Adam([self.log_alpha], lr=config.lr)}
        for opt in self.opts.values():  # eager state, so a fresh learner's state_dict is complete
            for p in opt.param_groups[0]["params"]:
                opt.state[p] = {"step": torch.tensor(0.0), "exp_avg": torch.zeros_like(p),
                                "exp_avg_sq": torch.zeros_like(p)}
        self.cfg = config
        self.target_entropy = config.resolved_target_entropy(act_dim)
        self.last_policy = torch.zeros(3, dtype=dtype, device=device)
        """actor loss, α loss, entropy of the last actor step: what a critic-only update reports."""

    def q(self, nets: nn.ModuleList, obs: Tensor, act: Tensor, priv: Tensor | None = None) -> list[Tensor]:
        """Q_j(s, a) of each net; the critic input is [obs, act], [obs, priv, act], or [priv, act]
        (``critic_input = "plant"``: priv is the plant's state where the action is applied)."""
        parts = ([obs] if self.reads_obs else []) + ([] if priv is None else [priv]) + [act]
        x = torch.cat(parts, dim=-1)
        return [net(x).squeeze(-1) for net in nets]

    def update(self, obs: Tensor, act: Tensor, rew: Tensor, next_obs: Tensor, done: Tensor,
               eps: Tensor, discount: Tensor | None = None, priv: Tensor | None = None,
               next_priv: Tensor | None = None, policy_turn: bool = True) -> list[Tensor]:
        """One SAC step on this seed's batch (act normalised to [−1, 1]); the :data:`STATS` values.

        ``discount``: γ^k per row of n-step returns (None: one step, γ).  ``priv``/``next_priv``:
        the privileged critic's extra inputs at s and s' (the actor never sees them).
        ``policy_turn`` False (``policy_delay``): the critics step, the actor and α do not."""
        cfg, B, sequential = self.cfg, obs.shape[0], self.cfg.update_order == "sequential"
        alpha = self.log_alpha.exp().detach()
        with torch.no_grad():
            a_next, logp_next = sample(self.actor, next_obs, eps[B:2 * B])
            v_next = torch.minimum(*self.q(self.targets, next_obs, a_next, next_priv)) - alpha * logp_next
            gamma = cfg.gamma if discount is None else discount
            y = rew + gamma * (1.0 - done) * v_next
        q = self.q(self.critics, obs, act, priv)
        critic_loss = F.mse_loss(q[0], y) + F.mse_loss(q[1], y)
        q_mean = (q[0].mean() + q[1].mean()) / 2
        if sequential:
            adam_step(self.opts["critic"], critic_loss)
        if not policy_turn:  # policy_delay: the critics' step only, the actor's last values
            self._soft_updates(policy_turn=False)
            return [t.detach() for t in (critic_loss, self.last_policy[0], self.last_policy[1], alpha,
                                         self.last_policy[2], q_mean)]

        a_pi, logp = sample(self.actor, obs, eps[:B])
        with frozen(self.critics):
            actor_loss = (alpha * logp - torch.minimum(*self.q(self.critics, obs, a_pi, priv))).mean()
        if sequential:
            self._count_like_the_critics("actor")
            adam_step(self.opts["actor"], actor_loss)
            with torch.no_grad():
                _, logp = sample(self.actor, obs, eps[2 * B:3 * B])

        gap = (-logp.detach() - self.target_entropy).mean()
        scale = self.log_alpha.exp() if cfg.alpha_loss == "alpha" else self.log_alpha
        alpha_loss = scale * gap
        if sequential:
            self._count_like_the_critics("alpha")
            adam_step(self.opts["alpha"], alpha_loss)
        else:  # the critic graph holds no actor weights and the actor graph no critic weights
            for opt in self.opts.values():
                opt.zero_grad()
            (critic_loss + actor_loss + alpha_loss).backward()
            for opt in self.opts.values():
                opt.step()

        self._soft_updates(policy_turn=True)
        with torch.no_grad():
            self.last_policy.copy_(torch.stack([actor_loss, alpha_loss, -logp.mean()]))
        return [t.detach() for t in (critic_loss, actor_loss, alpha_loss, alpha, -logp.mean(), q_mean)]

    @torch.no_grad()
    def _soft_updates(self, policy_turn: bool) -> None:
        """After the steps: the α floor, the target critics, the averaged actor (with the actor)."""
        cfg = self.cfg
        if cfg.alpha_min > 0:  # the α floor: log α ≥ log alpha_min after the step
            self.log_alpha.clamp_(min=math.log(cfg.alpha_min))
        for target, critic in zip(self.targets, self.critics):
            for tp, p in zip(target.parameters(), critic.parameters()):
                tp.lerp_(p, cfg.tau_soft)
        if self.average is not None and policy_turn:
            for ap, p in zip(self.average.parameters(), self.actor.parameters()):
                ap.lerp_(p, cfg.actor_average)

    def _count_like_the_critics(self, group: str) -> None:
        """``policy_delay``: the actor's and α's Adam count every update, as the critics' (one step
        count, as the fast learner's single Adam): set to the critics' count before their step."""
        if self.cfg.policy_delay == 1:
            return
        count = next(iter(self.opts["critic"].state.values()))["step"]
        for state in self.opts[group].state.values():
            state["step"].copy_(count - 1)


class PlainSAC(SeedGenerators):
    """S seeds of :class:`SeedLearner`, with :class:`~stlc.sac.agent.SACAgent`'s interface.

    Same seeds give the same initial weights and noise streams as ``SACAgent``, and the
    state dicts are interchangeable (flat names, leading ``(S,)`` / ``(S, 2)``).

    >>> agent = PlainSAC(3, 1, -2.0, 2.0, TrainConfig(hidden=8), seeds=(0, 1))
    >>> agent.act(np.zeros((2, 3), np.float32)).shape
    (2, 1)
    """

    def __init__(self, obs_dim: int, act_dim: int, action_low: float | np.ndarray,
                 action_high: float | np.ndarray, config: TrainConfig,
                 seeds: Sequence[int] = (0,), device: str | torch.device | None = None,
                 dtype: torch.dtype = torch.float32, priv_dim: int = 0) -> None:
        self.config, self.seeds, self.priv_dim = config, [int(s) for s in seeds], int(priv_dim)
        self.n_seeds, self.obs_dim, self.act_dim, self.dtype = len(self.seeds), obs_dim, act_dim, dtype
        if self.n_seeds == 0:
            raise ValueError("PlainSAC: need at least one seed")
        if config.critic_input == "plant" and self.priv_dim == 0:
            raise ValueError("PlainSAC: critic_input = \"plant\" needs priv_dim > 0 (the plant state's width)")
        self.device = torch.device(device if device is not None else config.device)
        if config.threads > 0:
            torch.set_num_threads(config.threads)
        self.action_scale, self.action_bias, _ = action_box(
            action_low, action_high, act_dim, dtype, self.device, "PlainSAC")
        self.learners = [SeedLearner(obs_dim, act_dim, config, dtype, self.device, self.priv_dim)
                         for _ in self.seeds]
        self.generators = [torch.Generator(self.device).manual_seed(derived_seed(s, 1)) for s in self.seeds]
        self.updates = torch.zeros((), dtype=torch.int64, device=self.device)
        self._init_weights()

    def _init_weights(self) -> None:
        """SACAgent's initialisation (``init_mlp_`` on each seed's own generator), copied in."""
        H, D, A, S = self.config.hidden, self.obs_dim, self.act_dim, self.n_seeds
        init = FlatParams({**mlp_shapes("actor", (D, H, H, 2 * A), (S,)),
                           **mlp_shapes("critic", (critic_width(D, A, self.priv_dim, self.config), H, H, 1),
                                        (S, 2))},
                          torch.device("cpu"), self.dtype)
        gens = [torch.Generator().manual_seed(derived_seed(s, 0)) for s in self.seeds]
        init_mlp_(init, "actor", gens)
        init_mlp_(init, "critic", gens)
        state = self.state_dict()
        state.update(init.views)
        state.update({k.replace("critic.", "critic_target.", 1): v for k, v in init.views.items()
                      if k.startswith("critic.")})
        if self.config.actor_average > 0:
            state.update({k.replace("actor.", "actor_average.", 1): v for k, v in init.views.items()
                          if k.startswith("actor.")})
        self.load_state_dict(state)

    # ------------------------------------------------------------------ state
    def _slots(self) -> dict[str, list[Tensor]]:
        """Flat name → the tensors it stacks, seed-major (critics: then member)."""
        slots: dict[str, list[Tensor]] = {}
        nets: dict[str, Callable[[SeedLearner], list[nn.Module]]] = {
            "actor": lambda learner: [learner.actor], "critic": lambda learner: list(learner.critics),
            "critic_target": lambda learner: list(learner.targets)}
        if self.config.actor_average > 0:
            nets["actor_average"] = lambda learner: [] if learner.average is None else [learner.average]
        for name, members in nets.items():
            for module, prefix in ((nn.Linear, ""), (nn.LayerNorm, "ln_")):   # ln_: critic_layernorm
                for k in range(len(_of_type(members(self.learners[0])[0], module))):
                    for kind, attr in (("w", "weight"), ("b", "bias")):
                        slots[f"{name}.{prefix}{kind}{k}"] = [getattr(_of_type(m, module)[k], attr)
                                                              for ln in self.learners for m in members(ln)]
        slots["log_alpha"] = [ln.log_alpha for ln in self.learners]
        for name in [n for n in slots if not n.startswith(("critic_target", "actor_average"))]:
            for moment in ("exp_avg", "exp_avg_sq"):
                slots[f"adam.{moment}.{name}"] = [self._adam_state(p)[moment] for p in slots[name]]
        slots["adam.step"] = [st["step"] for ln in self.learners for group in ("critic", "actor", "alpha")
                              for st in ln.opts[group].state.values()]  # the critics' count first
        slots["updates"] = [self.updates]
        if self.config.policy_delay > 1:
            slots["policy_stats"] = [ln.last_policy for ln in self.learners]
        return slots

    def _adam_state(self, p: Tensor) -> dict[str, Tensor]:
        for ln in self.learners:
            for opt in ln.opts.values():
                if p in opt.state:
                    state: dict[str, Tensor] = opt.state[p]
                    return state
        raise KeyError("parameter without optimizer state")

    def _lead(self, name: str) -> tuple[int, ...]:
        if name in ("adam.step", "updates"):
            return ()
        return (self.n_seeds, 2) if "critic" in name else (self.n_seeds,)

    def state_dict(self) -> dict[str, Tensor]:
        """SACAgent's flat names and shapes: networks, target, log α, Adam, counters."""
        out = {}
        for name, ts in self._slots().items():
            lead = self._lead(name)
            out[name] = ts[0].detach().clone().cpu() if not lead else \
                torch.stack([t.detach().cpu() for t in ts]).view(*lead, *ts[0].shape).clone()
        return out

    def load_state_dict(self, d: dict[str, Tensor]) -> None:
        """Exact restore of :meth:`state_dict` (or of a SACAgent's); refuses mismatches."""
        slots = self._slots()
        missing, extra = sorted(set(slots) - set(d)), sorted(set(d) - set(slots))
        if missing or extra:
            raise ValueError(f"SAC state does not match this agent: missing {missing}, unexpected {extra}")
        for name, ts in slots.items():
            want = (*self._lead(name), *ts[0].shape)
            if tuple(d[name].shape) != want:
                raise ValueError(f"SAC state {name!r} has shape {tuple(d[name].shape)}, this agent needs "
                                 f"{want} (different seeds, sizes or hidden width?)")
        with torch.no_grad():
            for name, ts in slots.items():
                rows = d[name].reshape(-1, *ts[0].shape) if self._lead(name) else d[name].expand(len(ts))
                for t, row in zip(ts, rows):
                    t.copy_(row)

    # ------------------------------------------------------------------ acting and learning
    def _normal(self, gen: torch.Generator, *rows: int) -> Tensor:
        """Draws laid out as SACAgent's (one ``(A, rows)`` block per call), returned ``(Σrows, A)``."""
        blocks = [torch.empty(self.act_dim, r, dtype=self.dtype, device=self.device).normal_(generator=gen)
                  for r in rows]
        return torch.cat(blocks, dim=1).T

    @torch.no_grad()
    def act(self, obs: np.ndarray, deterministic: bool = False, noise: np.ndarray | None = None) -> np.ndarray:
        """Actions in the env's bounds: obs ``(S, obs_dim)`` → ``(S, act_dim)``, or ``(S, N, ·)``;
        ``noise`` ``(S, act_dim)``: the caller's standard-normal draws instead of the generators'."""
        obs = np.asarray(obs)
        given = check_noise(noise, obs, self.n_seeds, self.act_dim, deterministic)
        if not (obs.ndim in (2, 3) and obs.shape[0] == self.n_seeds and obs.shape[-1] == self.obs_dim):
            raise ValueError(f"PlainSAC.act: expected obs of shape ({self.n_seeds}, {self.obs_dim}) "
                             f"or ({self.n_seeds}, N, {self.obs_dim}), got {obs.shape}")
        x = torch.as_tensor(obs, dtype=self.dtype, device=self.device).reshape(self.n_seeds, -1, self.obs_dim)
        out = []
        for s, (learner, gen, xs) in enumerate(zip(self.learners, self.generators, x)):
            net = learner.average if deterministic and learner.average is not None else learner.actor
            mu, raw = net(xs).chunk(2, dim=-1)
            if not deterministic:
                eps = (self._normal(gen, xs.shape[0]) if given is None
                       else torch.as_tensor(given[s:s + 1], dtype=self.dtype, device=self.device))
                mu = mu + raw.clamp(LOG_STD_MIN, LOG_STD_MAX).exp() * eps
            out.append(self.action_bias + torch.tanh(mu) * self.action_scale)
        a = torch.stack(out).cpu().numpy()
        return a[:, 0] if obs.ndim == 2 else a

    def update(self, batch: Batch | FullBatch, noise: Tensor | None = None) -> dict[str, Tensor]:
        """One SAC step for every seed; :data:`~stlc.sac.agent.STATS` as ``(S,)`` tensors.

        ``noise`` (tests): ``(S, 2B, A)``, or ``(S, 3B, A)`` in sequential order (module docstring).
        """
        obs, act, rew, next_obs, done = (t.to(self.device, self.dtype) for t in batch[:5])
        discount, priv, next_priv = (None if t is None else t.to(self.device, self.dtype)
                                     for t in (getattr(batch, k, None) for k in ("discount", "priv", "next_priv")))
        if (priv is None) != (self.priv_dim == 0):
            raise ValueError(f"PlainSAC.update: this agent's critic takes {self.priv_dim} privileged inputs; "
                             f"the batch {'has none' if priv is None else 'has some'}")
        B, blocks = obs.shape[1], ((2, 1) if self.config.update_order == "sequential" else (2,))
        act = (act - self.action_bias) / self.action_scale
        policy_turn = is_policy_turn(int(self.updates), self.config.policy_delay)
        stats = []
        with torch.enable_grad():
            for s, (learner, gen) in enumerate(zip(self.learners, self.generators)):
                eps = self._normal(gen, *(n * B for n in blocks)) if noise is None else noise[s].to(obs)
                row_discount, row_priv, row_next_priv = (None if t is None else t[s]
                                                         for t in (discount, priv, next_priv))
                stats.append(learner.update(obs[s], act[s], rew[s], next_obs[s], done[s], eps, row_discount,
                                            row_priv, row_next_priv, policy_turn=policy_turn))
        self.updates.add_(1)
        return {k: torch.stack(v) for k, v in zip(STATS, zip(*stats))}
