"""The signals' ranges that make ``spec_margin`` and the shaping's saturation unit-free.

A margin of 0.1 is a tenth of a metre on the paper's robot and more than a cosine can move on
a pendulum.  ``spec_units = "auto"`` measures each predicate in its own span instead
(:mod:`stlc.check.normalize`), over a box of signal values found here, once, at the start of a
run: per signal, the ranges the plant declares (``stlc_signal_ranges``), else its observation
bounds where they are finite, else the hull of the initial states of a few resets (seeds 0–15,
a plant of its own, so training's streams are untouched) and of the constants the spec compares
that signal with.  The paper's robot declares its 5 m arena: 2 % of a region edge's span is
0.1 m and 0.4 of it 2 m, the values measured there (undeclared, its starts and the regions' edges
give x, y ∈ [≈0.2, 5] and ≈ 0.095 m).  The resolved ranges go into the run's
config.toml, so evaluation and export rebuild the same agent spec without the plant.
"""
from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

RESETS = 16


def signal_ranges(plant: Any, spec: Any, reset_options: Mapping[str, Any] | None = None) -> list[list[float]]:
    """[low, high] per signal of ``spec`` (module doc); a range that would be a point is widened by 1."""
    from stlc.env.plant_interface import declared_signal_ranges

    declared = declared_signal_ranges(type(getattr(plant, "unwrapped", plant)))
    if declared is not None:
        if len(declared) != len(spec.signals):
            raise ValueError(f"the plant declares {len(declared)} signal ranges (stlc_signal_ranges), "
                             f"the spec has {len(spec.signals)} signals")
        return declared
    box = plant.observation_space
    low = np.asarray(box.low, dtype=np.float64).ravel().copy()
    high = np.asarray(box.high, dtype=np.float64).ravel().copy()
    open_ = ~(np.isfinite(low) & np.isfinite(high))
    if open_.any():
        seen = [np.asarray(plant.reset(seed=s, options=dict(reset_options) if reset_options else None)[0],
                           dtype=np.float64).ravel() for s in range(RESETS)]
        points = np.vstack(seen)
        lo, hi = points.min(axis=0), points.max(axis=0)
        for index, value in thresholds(spec):
            lo[index], hi[index] = min(lo[index], value), max(hi[index], value)
        low[open_], high[open_] = lo[open_], hi[open_]
    flat = high - low <= 0
    low[flat], high[flat] = low[flat] - 1.0, high[flat] + 1.0
    return [[float(a), float(b)] for a, b in zip(low, high)]


def thresholds(spec: Any) -> list[tuple[int, float]]:
    """(signal index, value) where a predicate on one signal changes truth (``abs(px - 14) <= 0.25``:
    13.75 and 14.25): the places where the spec's verdict turns, which a box for it must contain."""
    from stlc.check.crossings import spec_constants

    return [(index, value) for index, values in sorted(spec_constants(spec).items()) for value in sorted(values)]


def resolve(config: Any, plant: Any, spec: Any) -> Any:
    """``config`` with ``spec_units = "auto"`` replaced by the ranges of ``plant`` (else unchanged)."""
    if config.spec_units != "auto":
        return config
    return config.replace(spec_units=signal_ranges(plant, spec, config.reset_options))


def margin_of(spec: Any, config: Any) -> Callable[[Any], float]:
    """Each predicate's margin in the spec's own units: ``spec_margin`` × its span (or the margin
    itself in raw units), as the normalized spec's tightening asks for it."""
    ranges = config.signal_ranges()
    if ranges is None:
        return lambda predicate: config.spec_margin

    def margin(predicate: Any) -> float:
        span = spec.predicate_span(predicate, ranges)
        scaled: float = config.spec_margin * (span if 0 < span < float("inf") else 1.0)   # normalize's rule
        return scaled

    return margin


def tightened_as_written(spec: Any, config: Any) -> Any:
    """The formula the agent's margins ask for, in the spec's own units (for messages)."""
    from stlc.check.tighten import tighten_each, tighten_time

    return tighten_each(tighten_time(spec.checked, config.spec_time_margin).formula, margin_of(spec, config))


def describe(spec: Any, config: Any) -> str | None:
    """The start-of-run line that says what the margins are measured against (None: raw units)."""
    ranges = config.signal_ranges()
    if ranges is None or not (config.spec_margin or config.reward_shaping != "none"):
        return None
    box = ", ".join(f"{name} ∈ [{lo:.3g}, {hi:.3g}]" for name, (lo, hi) in zip(spec.signals, ranges))
    return (f"spec_margin = {config.spec_margin:g} and shaping_rho_scale = {config.shaping_rho_scale:g} are "
            f"fractions of each predicate's span over {box} (spec_units; --set spec_units=none for the "
            "spec's own units)")


def resolve_for(env_factory: Any, spec: Any, config: Any) -> Any:
    """:func:`resolve` with a plant of ``env_factory`` (an EnvFactory or a callable), for runs that
    do not come through ``stlc train``'s planning (which resolves it there).  A ready-made τd-MDP
    (a callable that returns one) carries its own margins: the config's are then in raw units."""
    if config.spec_units != "auto" or spec is None:
        return config
    from stlc.training.envs import EnvFactory

    if isinstance(env_factory, EnvFactory):
        plant = env_factory.make_plant(env_factory.env_options(config))
    else:
        plant = env_factory()
        if type(plant).__name__ == "TauDMDP":
            plant.close()
            return config.replace(spec_units="none")
    try:
        return resolve(config, plant, spec)
    finally:
        plant.close()
