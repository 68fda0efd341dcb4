"""Batched MLPs with hand-written forward and backward passes over one flat buffer.

Why not ``nn.Module`` + autograd: with the paper's small networks (2×256, batch 64) an
eager SAC update spends most of its time in per-op overhead (module calls, autograd
bookkeeping, optimizer loops), not in arithmetic. Here every network of every seed is
a set of views into a single flat tensor, so

* S seeds (and the twin critics) run as one ``torch.bmm`` per layer, weights shaped
  ``(G, out, in)`` with G = S (actor) or 2S (critics, seed-major: member ``2s + j``);
* Adam is one fused elementwise step over the whole flat buffer (Adam is elementwise,
  so one step over ``(S, ...)`` equals S separate optimizers: seeds stay independent);
* the soft target update is one ``lerp_`` over the critic block.

Layout: layer ``l`` of network ``net`` has weight ``f"{net}.w{l}"`` of shape
``lead + (out, in)`` and bias ``f"{net}.b{l}"`` of shape ``lead + (out,)``, as
``nn.Linear``; ``lead`` is ``(S,)`` for the actor and ``(S, 2)`` for the twin critics.
The output layer is computed transposed, ``(G, out, rows)``: its GEMMs are thin (out is
1 or 2·dim U) and run 3–4× faster in that orientation on CPU, and each output feature
is then a contiguous row.
"""
from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
import torch
from torch import Tensor

if TYPE_CHECKING:
    from stlc.config import TrainConfig

Shapes = dict[str, tuple[int, ...]]


def mlp_shapes(net: str, sizes: Sequence[int], lead: tuple[int, ...]) -> Shapes:
    """Parameter names and shapes of an MLP ``sizes[0] → … → sizes[-1]`` (ReLU between)."""
    shapes: Shapes = {}
    for layer, (fan_in, fan_out) in enumerate(itertools.pairwise(sizes)):
        shapes[f"{net}.w{layer}"] = (*lead, fan_out, fan_in)
        shapes[f"{net}.b{layer}"] = (*lead, fan_out)
    return shapes


def critic_width(obs_dim: int, act_dim: int, priv_dim: int, config: TrainConfig) -> int:
    """Input width of the critics: [obs, act], [obs, priv, act] (``critic_privileged``) or
    [priv, act] (``critic_input = "plant"``, priv the plant's state where the action is applied)."""
    return (obs_dim if config.critic_input == "observation" else 0) + priv_dim + act_dim


class Layer(NamedTuple):
    """Views of one layer for G = seeds·members batched copies."""

    w: Tensor
    """``(G, out, in)``"""
    b_row: Tensor
    """bias as ``(G, 1, out)``, broadcast over rows of ``(G, rows, out)``"""
    b_col: Tensor
    """bias as ``(G, out, 1)``, broadcast over the transposed output ``(G, out, rows)``"""


class FlatParams:
    """Named tensors carved out of one contiguous 1-D buffer, in insertion order.

    Each named block is contiguous (layer-major, seeds inside), so views can be used as
    ``out=`` targets and the whole buffer as one optimizer tensor.

    >>> p = FlatParams({"a.w0": (2, 4, 3), "a.b0": (2, 4)}, torch.device("cpu"), torch.float32)
    >>> p.flat.shape, p["a.w0"].shape
    (torch.Size([32]), torch.Size([2, 4, 3]))
    """

    def __init__(self, shapes: Shapes, device: torch.device, dtype: torch.dtype) -> None:
        self.shapes = dict(shapes)
        total = sum(math.prod(s) for s in self.shapes.values())
        self.flat = torch.zeros(total, device=device, dtype=dtype)
        self.views: dict[str, Tensor] = {}
        self.offsets: dict[str, tuple[int, int]] = {}
        start = 0
        for name, shape in self.shapes.items():
            n = math.prod(shape)
            self.views[name] = self.flat[start:start + n].view(shape)
            self.offsets[name] = (start, start + n)
            start += n

    def __getitem__(self, name: str) -> Tensor:
        return self.views[name]

    def block(self, prefix: str) -> Tensor:
        """The flat slice covering every tensor whose name starts with ``prefix``."""
        start, stop = self.block_span(prefix)
        return self.flat[start:stop]

    def block_span(self, prefix: str) -> tuple[int, int]:
        """``(start, stop)`` in the flat buffer of the tensors whose names start with ``prefix``."""
        spans = [o for n, o in self.offsets.items() if n.startswith(prefix)]
        start, stop = min(s for s, _ in spans), max(e for _, e in spans)
        if sum(e - s for s, e in spans) != stop - start:
            raise ValueError(f"tensors of {prefix!r} are not contiguous in the flat buffer")
        return start, stop

    def layers(self, net: str) -> list[Layer]:
        """:class:`Layer` views per layer, the leading dims flattened to G."""
        out = []
        layer = 0
        while f"{net}.w{layer}" in self.views:
            w, b = self.views[f"{net}.w{layer}"], self.views[f"{net}.b{layer}"]
            w = w.view(-1, *w.shape[-2:])
            b = b.view(-1, b.shape[-1])
            out.append(Layer(w, b.unsqueeze(1), b.unsqueeze(2)))
            layer += 1
        return out


def derived_seed(seed: int, stream: int) -> int:
    """An independent 32-bit seed per (run seed, stream): 0 initialises the weights, 1 draws noise."""
    return int(np.random.SeedSequence([seed, stream]).generate_state(1)[0])


def init_mlp_(params: FlatParams, net: str, generators: Sequence[torch.Generator]) -> None:
    """``nn.Linear``'s default init, U(±1/√fan_in) for weights and biases, per seed.

    Each seed draws only from its own (CPU) generator, in a fixed order (layer, member,
    weight then bias), so seed s gets the same weights whether trained alone or batched,
    on any device.
    """
    layer = 0
    while f"{net}.w{layer}" in params.views:
        w, b = params[f"{net}.w{layer}"], params[f"{net}.b{layer}"]
        bound = 1.0 / math.sqrt(w.shape[-1])
        for s, gen in enumerate(generators):
            ws, bs = w[s].reshape(-1, *w.shape[-2:]), b[s].reshape(-1, b.shape[-1])
            for m in range(ws.shape[0]):
                for t in (ws[m], bs[m]):
                    t.copy_(torch.empty(t.shape, dtype=t.dtype).uniform_(-bound, bound, generator=gen))
        layer += 1


def mlp_forward(x: Tensor, layers: Sequence[Layer]) -> Tensor:
    """Output ``(G, out, rows)`` (transposed) of a batched ReLU MLP for x ``(G, rows, in)``.

    Allocating version, for acting and tests; :class:`MLPPass` is the training path.
    """
    h = x
    for layer in layers[:-1]:
        h = torch.baddbmm(layer.b_row, h, layer.w.transpose(1, 2)).relu_()
    head = layers[-1]
    return torch.baddbmm(head.b_col, head.w, h.transpose(1, 2))


class MLPPass:
    """Forward and backward of one batched MLP into buffers allocated once.

    The caller writes the input into ``x`` (shape ``(G, rows, in)``, kept by reference),
    calls :meth:`forward`, then :meth:`backward` with dL/d(out_T). Every view used on the
    way is built here, so a training step dispatches only the arithmetic.

    ``grad_rows``: only the first rows count for the weight gradients; ``backprop_rows``:
    rows whose gradient flows back to the first layer (SAC's critic pass differentiates
    the policy rows w.r.t. the input action but not the weights; the actor pass needs no
    gradient for its s' rows at all). ``grad_rows=0``: input gradient only, the weight
    gradients are left alone (the sequential update's actor step through the new critic).
    """

    def __init__(self, layers: Sequence[Layer], x: Tensor, grads: Sequence[Layer] | None = None,
                 grad_rows: int | None = None, backprop_rows: int | None = None) -> None:
        G, R = x.shape[:2]
        n = R if grad_rows is None else grad_rows
        rb = R if backprop_rows is None else backprop_rows

        def new(*shape: int) -> Tensor:
            return torch.empty(shape, dtype=x.dtype, device=x.device)

        self.layers, self.grads, self.x = list(layers), grads, x
        self.h = [new(G, R, layer.w.shape[1]) for layer in layers[:-1]]
        self.inputs = [x, *self.h]
        self.w_t = [layer.w.transpose(1, 2) for layer in layers]
        self.out_t = new(G, layers[-1].w.shape[1], R)
        self.h_last_t = self.h[-1].transpose(1, 2)
        if grads is None:
            return
        self.g = [new(G, rb, layer.w.shape[1]) for layer in layers[:-1]]
        self.g_n_t = [g[:, :n].transpose(1, 2) for g in self.g]
        self.g_n = [g[:, :n] for g in self.g]
        self.in_n = [t[:, :n] for t in self.inputs]
        self.h_rb = [h[:, :rb] for h in self.h]
        self.n = n

    def forward(self) -> Tensor:
        for layer, w_t, inp, h in zip(self.layers, self.w_t, self.inputs, self.h):
            torch.baddbmm(layer.b_row, inp, w_t, out=h).relu_()
        head = self.layers[-1]
        return torch.baddbmm(head.b_col, head.w, self.h_last_t, out=self.out_t)

    def backward(self, grad_out_t: Tensor) -> Tensor:
        """Weight/bias gradients into ``grads``; returns dL/d(first pre-activation), ``(G, rb, H)``.

        ``grad_out_t`` is ``(G, out, rb)``.
        """
        assert self.grads is not None
        head, g_head, n = self.layers[-1], self.grads[-1], self.n
        if n:
            torch.bmm(grad_out_t[..., :n], self.in_n[-1], out=g_head.w)
            torch.sum(grad_out_t[..., :n], dim=2, keepdim=True, out=g_head.b_col)
        if head.w.shape[1] == 1:  # one output: the back-projection is an outer product
            torch.mul(grad_out_t.transpose(1, 2), head.w, out=self.g[-1])
        else:
            torch.bmm(grad_out_t.transpose(1, 2), head.w, out=self.g[-1])
        for i in range(len(self.layers) - 2, -1, -1):
            g = self.g[i]
            torch.ops.aten.threshold_backward.grad_input(g, self.h_rb[i], 0.0, grad_input=g)
            if n:
                torch.bmm(self.g_n_t[i], self.in_n[i], out=self.grads[i].w)
                torch.sum(self.g_n[i], dim=1, keepdim=True, out=self.grads[i].b_row)
            if i > 0:
                torch.bmm(g, self.layers[i].w, out=self.g[i - 1])
        return self.g[0]


class SeedGenerators:
    """``rng_state``/``set_rng_state`` of a learner holding one torch generator per seed
    (``self.generators``, ``self.n_seeds``): the fast and the plain learner share them so their
    checkpoints stay interchangeable."""

    generators: list[torch.Generator]
    n_seeds: int

    def rng_state(self) -> dict[str, Tensor]:
        """The per-seed noise generators' states, ``(S, n)`` uint8, for an exact resume."""
        return {"generators": torch.stack([g.get_state() for g in self.generators])}

    def set_rng_state(self, d: dict[str, Tensor]) -> None:
        states = d["generators"]
        if states.shape[0] != self.n_seeds:
            raise ValueError(f"RNG state holds {states.shape[0]} seeds, this agent has {self.n_seeds}")
        for g, st in zip(self.generators, states):
            g.set_state(st.clone())


def action_box(action_low: Any, action_high: Any, act_dim: int, dtype: torch.dtype,
               device: torch.device, who: str) -> tuple[Tensor, Tensor, bool]:
    """The env's action bounds as (scale, bias, is the unit box): the learners work in [−1, 1]^A
    and rescale; bounds must be finite with high > low (``who`` names the learner in the error)."""
    low = np.broadcast_to(np.asarray(action_low, np.float64), (act_dim,))
    high = np.broadcast_to(np.asarray(action_high, np.float64), (act_dim,))
    if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high)) and np.all(high > low)):
        raise ValueError(f"{who}: action bounds must be finite with high > low, got {low}, {high}")
    scale = torch.tensor((high - low) / 2, dtype=dtype, device=device)
    bias = torch.tensor((high + low) / 2, dtype=dtype, device=device)
    return scale, bias, bool(np.all(low == -1.0) and np.all(high == 1.0))
