"""Probe: the first window's latches and the sub-formula due now, in the agent's and the critic's state.

    python examples/benchmark/probes/sequence/latch_state.py train SPEC --env ... --config ... --seed S --out DIR
    python examples/benchmark/probes/sequence/latch_state.py conjuncts RUN

Why: in the first window of an ``F[0,0]`` sequence the τd-MDP's flags say nothing (the window is
padded with x_0), so the reward the first window pays (:mod:`stlc.env.first_window`: a credit per
F met, nothing after a G breaks) depends on a history the state does not hold, and which
waypoint is due depends on the time through ten sharp thresholds an MLP learns slowly.  Here, per
sub-formula of the agent's spec, two entries of ±½ are appended to ẑ and to the critic's
privileged vector: *met* (the potential's mask) and *due* (an F pulled toward now; a G running and
unbroken).  This is a reward machine's state in the observation (Icarte et al. 2018).

A monkeypatch of stlc's engine, not an option of stlc: it runs from this file, so the run's
``run.json`` command names it, and ``conjuncts`` installs it before loading the run.
"""
from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces


def install() -> None:
    """Patch TauDEngine and the privileged vector (idempotent)."""
    from stlc.env import engine as engine_mod, first_window, privileged, taud_mdp, vector

    Engine = engine_mod.TauDEngine
    if getattr(Engine, "_latch_probe", False):
        return
    original_init, original_begin, original_observe = Engine.__init__, Engine.begin, Engine.observe
    original_dim, original_vector = privileged.privileged_dim, privileged.privileged

    def build(engine: Any) -> None:
        from stlc.compile.tracker import combination

        spec = engine.agent_spec
        fragment = spec.checked.require_fragment()
        inputs, gates = combination(fragment.inner, fragment.subformulas, 1)
        engine._latch = None
        if not first_window.applies(spec.fragment, inputs, gates.nodes, spec.horizon):
            return
        view = spec.fragment
        engine._latch = first_window.FirstWindow(view.kinds, view.bounds,
                                                 [sub.operand for sub in fragment.subformulas], view.tau)
        engine._latch_base = engine.state.dim
        width = 2 * len(view.kinds)
        engine.state.dim += width
        engine._latch_values = np.zeros((engine.n, width))
        box = engine.observation_space
        engine.observation_space = spaces.Box(np.concatenate([box.low, np.full(width, -0.5, np.float32)]),
                                              np.concatenate([box.high, np.full(width, 0.5, np.float32)]),
                                              dtype=np.float32)

    def latch(engine: Any) -> None:
        fw = engine._latch
        if fw is None:
            return
        k = engine.k
        if not fw.active(k):
            engine._latch_values[:] = 0.0
            return
        met, dead = fw.masks(k, engine.trajectory[:, k])
        running = ~fw.is_f & (fw.ts <= k) & (k <= fw.te) & ~fw.broken
        due = (fw.is_f & ~met & ~dead) | running
        engine._latch_values[:] = np.concatenate([met, due], axis=1) - 0.5

    def __init__(self: Any, *args: Any, **kwargs: Any) -> None:
        original_init(self, *args, **kwargs)
        build(self)

    def begin(self: Any, x0: Any) -> None:
        original_begin(self, x0)
        latch(self)

    def observe(self: Any, x_next: Any) -> np.ndarray:
        reward = original_observe(self, x_next)
        latch(self)
        return reward

    def write(self: Any, out: np.ndarray) -> np.ndarray:
        if getattr(self, "_latch", None) is None:
            return self.state.write(out)
        self.state.write(out[:, :self._latch_base])
        out[:, self._latch_base:] = self._latch_values
        return out

    def privileged_dim(engine: Any) -> int:
        extra = engine._latch_values.shape[1] if getattr(engine, "_latch", None) is not None else 0
        return original_dim(engine) + extra

    def privileged_vector(engine: Any) -> np.ndarray:
        p = original_vector(engine)
        if getattr(engine, "_latch", None) is None:
            return p
        return np.concatenate([p[:, :-privileged.DELAY_ENTRIES], engine._latch_values.astype(np.float32),
                               p[:, -privileged.DELAY_ENTRIES:]], axis=1)

    Engine.__init__, Engine.begin, Engine.observe, Engine.write = __init__, begin, observe, write
    Engine._latch_probe = True
    for module in (privileged, vector, taud_mdp):
        if hasattr(module, "privileged_dim"):
            module.privileged_dim = privileged_dim
        setattr(module, "privileged" if module is privileged else "privileged_vector", privileged_vector)


def main() -> int:
    install()
    command, rest = sys.argv[1], sys.argv[2:]
    if command == "train":
        from stlc.cli.main import main as stlc_main

        return stlc_main(["train", *rest])
    if command == "conjuncts":
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        import conjuncts

        sys.argv = ["conjuncts.py", *rest]
        conjuncts.main()
        return 0
    raise SystemExit(f"latch_state.py: unknown command {command!r} (train or conjuncts)")


if __name__ == "__main__":
    raise SystemExit(main())
