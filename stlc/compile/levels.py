"""An and/or DAG of min/max (or sum) over input columns, evaluated level by level.

The ``unmet`` potential combines one value per input of φ (a sub-formula, or a constant) as φ
combines them: ∧ → min (or sum), ∨ → max; the state formulas' robustness is the same over
predicate values (:mod:`stlc.compile.states`).  A node at a time is a numpy call per node, 30 and more for a spec
unrolled into M = 34 sub-formulae; here the nodes of one depth and kind are one gather and one
``reduceat``.  Chains of the same min/max are merged first (exact: min and max are associative),
so an unrolled ⋁_t (…) is one level, not log M.  A sum is kept as written (float addition is not
associative), so it gives the node-by-node loop's values exactly.
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from stlc.compile.gates import _reachable

OPS = {"min": np.minimum, "max": np.maximum, "sum": np.add}


class LevelCombiner:
    """``__call__(leaves)``: (N, n_inputs) → the output node's value (N,), or with a list of
    ``output`` s their values (N, outputs).  A node's kind is ``min``, ``max`` or ``sum``, or
    ``and`` (→ ``conjunction``) and ``or`` (→ max), as a formula's junctions are written."""

    def __init__(self, nodes: Sequence[tuple[str, list[int]]], n_inputs: int, output: int | Sequence[int],
                 conjunction: str = "min") -> None:
        kinds = [{"and": conjunction, "or": "max"}.get(kind, kind) for kind, _ in nodes]
        unknown = sorted(set(kinds) - set(OPS))
        if unknown:
            raise ValueError(f"node kinds must be and, or, {', '.join(OPS)}; got {', '.join(unknown)}")
        kids = _merged(kinds, [list(k) for _, k in nodes], n_inputs)
        self.n_inputs, self.output = n_inputs, output
        outputs = [output] if isinstance(output, int) else list(output)
        level = [0] * (n_inputs + len(nodes))
        for k, children in enumerate(kids):
            level[n_inputs + k] = 1 + max((level[c] for c in children), default=0)
        live = _reachable(n_inputs, list(zip(kinds, kids)), outputs)   # merged-away chain nodes are no longer read
        # columns: the inputs, then each step's nodes side by side (a step writes one slice)
        col = list(range(n_inputs)) + [-1] * len(nodes)
        self.steps: list[tuple[np.ufunc, np.ndarray, np.ndarray, int, int]] = []
        width = n_inputs
        for lv in range(1, max(level, default=0) + 1):
            for kind in OPS:
                group = [k for k in range(len(nodes))
                         if live[k] and level[n_inputs + k] == lv and kinds[k] == kind]
                if not group:
                    continue
                cols = np.array([col[c] for k in group for c in kids[k]], dtype=np.intp)
                starts = np.cumsum([0] + [len(kids[k]) for k in group[:-1]]).astype(np.intp)
                for g, k in enumerate(group):
                    col[n_inputs + k] = width + g
                self.steps.append((OPS[kind], cols, starts, width, width + len(group)))
                width += len(group)
        self.width = width
        self.out_cols = np.array([col[o] for o in outputs], dtype=np.intp)
        self._values = np.zeros((0, self.width))
        self._run: list[tuple[Any, np.ndarray, np.ndarray, np.ndarray]] = []

    def __call__(self, leaves: np.ndarray) -> np.ndarray:
        V = self.buffer(leaves.shape[0])
        V[:, :self.n_inputs] = leaves
        return self.evaluate(V)

    def buffer(self, rows: int) -> np.ndarray:
        """The (rows, width) values, kept while ``rows`` stays: a caller that writes the inputs
        into its first ``n_inputs`` columns itself saves a copy per call (then :meth:`evaluate`)."""
        if self._values.shape[0] != rows:
            V = self._values = np.zeros((rows, self.width))
            # each step's reduceat and its output slice, bound once per buffer (a step is ~2 µs,
            # of which looking these up was a fair part)
            self._run = [(op.reduceat, cols, starts, V[:, a:b]) for op, cols, starts, a, b in self.steps]
        return self._values

    def evaluate(self, V: np.ndarray) -> np.ndarray:
        """The outputs of :meth:`buffer`'s values ``V``, inputs written."""
        if V is not self._values:
            raise ValueError("evaluate takes the array buffer() gave")
        for reduceat, cols, starts, out in self._run:
            reduceat(V.take(cols, axis=1), starts, axis=1, out=out)
        values = V.take(self.out_cols, axis=1)
        return values[:, 0] if isinstance(self.output, int) else values


def _merged(kinds: list[str], kids: list[list[int]], n_inputs: int) -> list[list[int]]:
    """Each min or max node's children with same-kind child nodes replaced by their children
    (children first), each child once; sums keep their children as written, as float addition
    is not associative."""
    out: list[list[int]] = []
    for k, children in enumerate(kids):
        flat: list[int] = []
        for c in children:
            j = c - n_inputs
            merge = j >= 0 and kinds[j] == kinds[k] != "sum"
            flat.extend(out[j] if merge else [c])
        if kinds[k] != "sum":                          # min and max are idempotent: each child once
            flat = list(dict.fromkeys(flat))
        out.append(flat)
    return out

