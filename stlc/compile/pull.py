"""The ``unmet`` potential as one min/max/sum program over the newest state and the flags.

Per input of φ's combination (a sub-formula φ_i at a polarity, or a constant) the potential's
leaf is ``v = 0`` where the window already meets it, else ``clip(±ρ(x_k, ϕ_i)/rho_scale, −1, 0)``
(:mod:`stlc.env.shaping`), and φ combines the leaves (∧ → min or sum, ∨ → max).  Since
ρ(x_k, ϕ_i) is itself a min/max DAG over predicate values (:class:`~stlc.compile.states.StateDag`),
and dividing by a positive scale, negating and clipping all commute with min and max exactly in
floating point (each is monotone), the whole potential is one DAG:

    v = max(min(ρ_dag/rho_scale, 0), −1, H),   H = 0 where met, −inf where not,
      = min(max(ρ_dag/rho_scale, −1, H), 0)     (the form that merges into a ρ whose root is a max),

evaluated by levels in one :class:`~stlc.compile.levels.LevelCombiner` call — a dozen numpy calls
per step for a spec unrolled into M = 33 sub-formulae, where evaluating ρ, clipping, masking and
combining separately took twice as many (issue 29).  Equal, value for value, to the node-by-node
definition (tests/env/test_unmet_fast.py).
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from stlc.compile.levels import LevelCombiner
from stlc.compile.states import StateDag


class UnmetProgram:
    """``__call__(x, met)``: newest states (N, n) and, per non-constant input, whether the window
    meets it (N, inputs) → the potential's combination (N,), before ``shaping_scale``.

    ``inputs``: per input of φ's combination, ``(j, positive)`` with j the sub-formula (−2: the
    constant true, −1: false); ``nodes``/``output``: φ's and/or DAG over those inputs (inputs
    first, then node k as ``len(inputs) + k``); ``operands[j]``: ϕ_j, φ_j's state formula."""

    def __init__(self, inputs: Sequence[tuple[int, bool]], nodes: Sequence[tuple[str, list[int]]],
                 output: int, operands: Sequence[Any], conjunction: str, rho_scale: float,
                 dead_mask: bool = False) -> None:
        live = [q for q, (j, _) in enumerate(inputs) if j >= 0]
        self.live_subs = np.array([inputs[q][0] for q in live], dtype=np.intp)
        self.live_positive = np.array([inputs[q][1] for q in live], dtype=bool)
        self.dag = StateDag([operands[inputs[q][0]] for q in live], [inputs[q][1] for q in live])
        n_leaves = self.dag.n_leaves
        self._held = slice(n_leaves, n_leaves + len(live))            # the H columns
        n_dead = len(live) if dead_mask else 0                        # then the K columns
        self._dead = slice(self._held.stop, self._held.stop + n_dead) if dead_mask else None
        zero, minus_one = self._held.stop + n_dead, self._held.stop + n_dead + 1
        self.width = minus_one + 1
        self.rho_scale = float(rho_scale)

        def node_ref(c: int) -> int:                                  # the dag's node k moves past H
            return c if c < n_leaves else c - n_leaves + self.width

        program: list[tuple[str, list[int]]] = [
            ({"and": "min", "or": "max"}[kind], [node_ref(c) for c in kids]) for kind, kids in self.dag.nodes]

        def add(kind: str, kids: list[int]) -> int:
            program.append((kind, kids))
            return self.width + len(program) - 1

        at_input = [zero if j == -2 else minus_one for j, _ in inputs]   # constants: true 0, false −1
        clipped: dict[int, int] = {}                                  # min(T, 0) per ρ, shared
        for k, q in enumerate(live):                                  # k: q's place among the live
            root, h = node_ref(self.dag.roots[self.dag.columns[k]]), self._held.start + k
            dead = [] if self._dead is None else [self._dead.start + k]   # K: −1 where dead, else 0
            if root >= self.width and program[root - self.width][0] == "max":
                # clip(T, −1, 0) masked = min(max(T, −1, H), 0): the max merges into T's own
                at_input[q] = add("min", [add("max", [root, minus_one, h]), zero, *dead])
            else:                                                     # = max(min(T, 0), −1, H)
                if root not in clipped:
                    clipped[root] = add("min", [root, zero])
                at_input[q] = add("max", [clipped[root], minus_one, h])
                if dead:
                    at_input[q] = add("min", [at_input[q], *dead])
        at_node: list[int] = []
        for kind, kids in nodes:
            refs = [at_input[c] if c < len(inputs) else at_node[c - len(inputs)] for c in kids]
            at_node.append(add(kind, refs))
        out = at_input[output] if output < len(inputs) else at_node[output - len(inputs)]
        self.combine = LevelCombiner(program, self.width, out, conjunction)
        self._zero, self._minus_one = zero, minus_one
        self._buffer = self._held_view = self._dead_view = np.zeros((0, 0))
        self._mask_values = np.array([-np.inf, 0.0])
        self._dead_values = np.array([0.0, -1.0])

    def __call__(self, x: np.ndarray, met: np.ndarray, dead: np.ndarray | None = None) -> np.ndarray:
        """``dead`` (with ``dead_mask``): inputs whose leaf is −1 whatever the state (none: none)."""
        V = self.combine.buffer(x.shape[0])
        if V is not self._buffer:                                     # a new row count: constants
            self._buffer, self._held_view = V, V[:, self._held]
            self._dead_view = V[:, self._dead] if self._dead is not None else V[:, :0]
            self.dag.write_constants(V)
            V[:, self._zero], V[:, self._minus_one] = 0.0, -1.0
        self.dag.write_leaves(x, V, self.rho_scale)
        self._mask_values.take(met, out=self._held_view)              # H: 0 where met, −inf where not
        if self._dead is not None:
            if dead is None:
                self._dead_view.fill(0.0)
            else:
                self._dead_values.take(dead, out=self._dead_view)
        values: np.ndarray = self.combine.evaluate(V)
        return values
