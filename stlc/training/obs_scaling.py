"""The observation scaling (x − shift)/scale the agent sees, for any plant.

The actor and critics learn fastest on inputs of size about 1; a plant in volts, km or
radians per second does not give them that.  ``obs_scale`` (config field, ``--obs-scale``):

* ``"SHIFT;SCALE"`` — given: each a number or one per signal, comma-separated (``"2.5,2.5,0;1"``);
* ``"none"`` — the plant's values as they are;
* ``"plant"`` — the plant's declared ``stlc_obs_scale`` (:mod:`stlc.env.plant_interface`), else none
  (what stlc did before this field existed, so the paper preset pins it);
* ``"auto"`` (the default) — the plant's declared scaling; else, per signal, from its observation
  bounds where both are finite (the box maps onto [−1, 1]); else from the constants the spec
  compares that signal against (their range maps onto [−1, 1]; one constant: scale 1 around it);
  else shift 0, scale 1.  The spec always reads the raw values: only the agent's input moves.

    >>> import numpy as np, stlc
    >>> from gymnasium import spaces
    >>> spec = stlc.loads("signal x, v\\nspec G[0,5] (x <= 40 and v >= 10)")
    >>> box = spaces.Box(np.array([0.0, -np.inf]), np.array([4.0, np.inf]), dtype=np.float64)
    >>> shift, scale, origin = derive_obs_scale(box, spec)
    >>> shift, scale, origin
    ([2.0, 10.0], [2.0, 1.0], ['the observation box', 'the spec (one constant)'])
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from stlc.check.crossings import spec_constants
from stlc.errors import UsageError

CHOICES = ("auto", "plant", "none")
UNBOUNDED = 1e6
"""A bound this large is a stand-in for ∞ (``np.finfo(np.float32).max`` and the like)."""
FAR_FROM_ONE = 1e3
"""A scale beyond this factor from 1 gets a warning: the agent's inputs are then tiny or huge."""
HOW_TO_SET = "set it with --obs-scale \"SHIFT;SCALE\" (or none) or obs_scale in the config"


def parse_obs_scale_text(text: str) -> tuple[Any, Any] | None:
    """``"none"`` → None; ``"SHIFT;SCALE"`` → (shift, scale), each a float or a list of floats."""
    if text == "none":
        return None
    parts = text.split(";")
    try:
        if len(parts) != 2:
            raise ValueError
        values = [[float(v) for v in p.split(",")] for p in parts]
    except ValueError:
        raise UsageError(f"config: obs_scale must be one of {', '.join(CHOICES)} or \"SHIFT;SCALE\" "
                         f"(numbers, comma-separated per signal, e.g. \"2.5,2.5,0;1\"), got {text!r}") from None
    shift, scale = (v[0] if len(v) == 1 else v for v in values)
    if not np.all(np.isfinite(values[0] + values[1])) or 0.0 in values[1]:
        raise UsageError(f"config: obs_scale {text!r}: shift and scale must be finite, scale nonzero")
    return shift, scale


def resolve_obs_scale(setting: str, declared: tuple[Any, Any] | None, box: Any,
                      spec: Any) -> tuple[tuple[Any, Any] | None, str]:
    """The TauDMDP's ``obs_scale`` for the config's ``setting``, and where it came from."""
    if setting not in ("auto", "plant"):
        return parse_obs_scale_text(setting), "given (obs_scale)"
    if declared is not None:
        return declared, "declared by the plant (stlc_obs_scale)"
    if setting == "plant":
        return None, "none (obs_scale = \"plant\" and the plant declares none)"
    shift, scale, origin = derive_obs_scale(box, spec)
    return (shift, scale), "derived: " + ", ".join(f"{n} from {o}" for n, o in zip(spec.signals, origin))


def derive_obs_scale(box: Any, spec: Any) -> tuple[list[float], list[float], list[str]]:
    """Per signal: (shift, scale, where from), from the box's finite bounds, else the spec."""
    low, high = (np.asarray(b, dtype=np.float64).ravel() for b in (box.low, box.high))
    constants = spec_constants(spec)
    shift: list[float] = []
    scale: list[float] = []
    origin: list[str] = []
    for i in range(len(spec.signals)):
        lo, hi = (low[i], high[i]) if i < low.size else (-np.inf, np.inf)
        if np.isfinite([lo, hi]).all() and max(abs(lo), abs(hi)) < UNBOUNDED and hi > lo:
            shift.append(float((lo + hi) / 2))
            scale.append(float((hi - lo) / 2))
            origin.append("the observation box")
            continue
        values = sorted(constants.get(i, ()))
        if values and values[-1] > values[0]:
            shift.append(float((values[0] + values[-1]) / 2))
            scale.append(float((values[-1] - values[0]) / 2))
            origin.append("the spec's constants")
        elif values:
            shift.append(float(values[0]))
            scale.append(1.0)
            origin.append("the spec (one constant)")
        else:
            shift.append(0.0)
            scale.append(1.0)
            origin.append("nothing (unbounded, in no predicate)")
    return shift, scale, origin


def describe_obs_scale(obs_scale: tuple[Any, Any] | None, origin: str, signals: Sequence[str]) -> str:
    """The one line a run prints at its start: the scaling per signal and how to change it."""
    if obs_scale is None:
        return f"observations unscaled (obs_scale: {origin}); {HOW_TO_SET}"
    n = len(signals)
    shift, scale = (np.broadcast_to(np.asarray(v, dtype=np.float64), (n,)) for v in obs_scale)
    each = "; ".join(f"{s}: shift {a:.4g}, scale {b:.4g}" for s, a, b in zip(signals, shift, scale))
    line = f"observations scaled as (x − shift)/scale: {each} ({origin}); {HOW_TO_SET}"
    far = [s for s, b in zip(signals, scale) if not 1 / FAR_FROM_ONE <= abs(b) <= FAR_FROM_ONE]
    if far:
        line = (f"warning: the scale of {', '.join(far)} is far from 1, so the agent's inputs are tiny "
                f"or huge there; " + line)
    return line


def as_json(obs_scale: tuple[Any, Any] | None) -> list[Any] | None:
    """run.json's ``obs_scale``: [shift, scale] (lists or numbers) or null."""
    return None if obs_scale is None else [_plain(v) for v in obs_scale]


def _plain(value: Any) -> Any:
    return np.asarray(value, dtype=np.float64).tolist() if np.ndim(value) else float(value)
