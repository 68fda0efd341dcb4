"""Predicates that ``spec_margin`` leaves no room for, inside the plant's observation box.

The margin is in the spec's own units (metres for the paper's robot).  On another plant the
default can ask for more room than the state space has — ``cos_th >= 0.95`` tightened by 0.1 is
``cos_th >= 1.05`` on a plant whose cosine never exceeds 1 — and then the agent's tightened flags
never rise and part of its reward is out of reach, silently.  A run says so at its start.

The test is on samples of the box (its corners, where a linear predicate takes its extremes, and
uniform draws), and only for predicates whose signals all have finite bounds, so it can miss a
predicate but never blames one that has room: it names a predicate only when some sample holds it
as written and none holds it tightened.

    >>> import numpy as np, stlc
    >>> from gymnasium import spaces
    >>> spec = stlc.loads("signal c, s\\nspec G[0,2] (c >= 0.95 and s <= 0.5)")
    >>> box = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
    >>> predicates_without_room(spec, 0.1, box)
    [('c >= 0.95', 'c >= 1.05', 'c ∈ [-1, 1]')]
"""
from __future__ import annotations

from typing import Any

import numpy as np


def predicates_without_room(spec: Any, margin: float, box: Any, seed: int = 0,
                            margin_of: Any = None) -> list[tuple[str, str, str]]:
    """(predicate as written, as tightened, the bounds of its signals) for each predicate that
    holds somewhere in ``box`` but nowhere with room ``margin`` (or ``margin_of(predicate)``, each
    its own, in the spec's units)."""
    from stlc.check.spec import CheckedSpec
    from stlc.check.tighten import tighten_each
    from stlc.compile.api import compile_spec
    from stlc.compile.predicate_range import box_samples
    from stlc.syntax.ast import SignalRef
    from stlc.syntax.printer import to_text
    from stlc.syntax.walk import iter_nodes

    low, high = (np.asarray(b, dtype=np.float64).ravel() for b in (box.low, box.high))
    if margin <= 0 or low.size != len(spec.signals):
        return []
    checked = spec.checked
    out, seen = [], set()
    tightened = tighten_each(checked.formula, margin_of or (lambda predicate: margin))
    for written, tight in _predicate_pairs(checked.formula, tightened):
        texts = (to_text(written), to_text(tight))
        if texts in seen:
            continue
        seen.add(texts)
        used = sorted({n.index for n in iter_nodes(written) if isinstance(n, SignalRef)})
        if not used or not np.isfinite(low[used]).all() or not np.isfinite(high[used]).all():
            continue
        points = box_samples(low, high, used, seed)
        rho = [compile_spec(CheckedSpec(checked.module, checked.signals, checked.constants, node, 0,
                                        None)).robustness(points) for node in (written, tight)]
        sign = 1.0 if np.mean(rho[1] - rho[0]) < 0 else -1.0   # tightened against its polarity
        holds_written, holds_tight = (bool(np.any(sign * r >= 0)) for r in rho)
        if holds_written and not holds_tight:
            bounds = ", ".join(f"{spec.signals[i]} ∈ [{low[i]:g}, {high[i]:g}]" for i in used)
            out.append((*texts, bounds))
    return out


def _predicate_pairs(written: Any, tight: Any) -> list[tuple[Any, Any]]:
    """The predicates of ``written`` beside their tightened selves: the tightened formula has the
    same shape, so a walk of both pairs them up; a pair is visited once, so a formula whose named
    parts are shared (a DAG, exponentially large as a tree) costs its size."""
    from stlc.syntax.ast import Comparison
    from stlc.syntax.walk import children

    pairs, seen, stack = [], set(), [(written, tight)]
    while stack:
        w, t = stack.pop()
        if (id(w), id(t)) in seen:
            continue
        seen.add((id(w), id(t)))
        if isinstance(w, Comparison):
            pairs.append((w, t))
            continue
        stack.extend(zip(children(w), children(t)))
    return pairs


def room_warning(spec: Any, cfg: Any, box: Any) -> str | None:
    """The line a run prints at its start when its margin leaves a predicate no room (else None)."""
    if not cfg.spec_margin:
        return None
    from stlc.training.spec_units import margin_of

    ranges = cfg.signal_ranges()
    crowded = predicates_without_room(spec, cfg.spec_margin, box, margin_of=margin_of(spec, cfg))
    if not crowded:
        return None
    lost = ("the half of the reward for room (spec_margin_mode = \"bonus\")" if cfg.spec_margin_mode == "bonus"
            else "the reward for what it asks (the agent learns the tightened spec only)")
    listed = "; ".join(f"{text} → {tight} ({bounds})" for text, tight, bounds in crowded)
    units = ("in the spec's units" if ranges is None
             else "a fraction of each predicate's span (spec_units)")
    return (f"warning: spec_margin = {cfg.spec_margin} ({units}) leaves no room inside the "
            f"plant's observation space for: {listed}; the tightened predicate never holds, so {lost} "
            f"is out of reach. Set a smaller spec_margin, or 0 (--set spec_margin=0)")

