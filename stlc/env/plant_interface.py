"""What a plant may tell stlc about itself: optional attributes of its gymnasium ``Env`` class.

stlc's generic path never tests a plant's id; a plant that wants more than "N wrapped copies,
scaled from its observation box" says so on its class (the env's ``unwrapped`` class), and
every attribute is optional:

``stlc_batched(n, **env_options) -> BatchedPlant`` (a classmethod)
    N plants stepped as arrays (:class:`~stlc.env.vector.BatchedPlant`), taking the same options
    as the class; stlc then runs N episodes in one lock-step vector env instead of N copies.
``stlc_obs_scale = (shift, scale)``
    The observation scaling (x − shift)/scale the agent sees, each a number or one per signal;
    it comes before the one stlc derives from the observation box (:mod:`stlc.training.obs_scaling`).
``stlc_arena = (xmin, xmax, ymin, ymax)``
    The plane of the first two signals that ``stlc eval``'s path plots and gifs show.
``stlc_signal_ranges = ((low, high), …)``
    Where each signal lives, one pair per signal: the box over which ``spec_units = "auto"`` measures
    each predicate's span (:mod:`stlc.training.spec_units`), for a plant whose observation box is
    infinite; it comes before the ranges stlc finds from resets and the spec's thresholds.
``stlc_env_options = {preset: {option: value}}``
    The plant's own keyword arguments under each config preset (``""``: stlc's defaults); the
    user's ``env_options`` are laid over them, and config.toml keeps the result.

    >>> class Rover:
    ...     stlc_env_options = {"": {"wrap": True}, "paper": {}}
    >>> declared_env_options(Rover, "authors", {"authors": "paper"}), declared_env_options(Rover, "")
    ({}, {'wrap': True})
"""
from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

Arena = tuple[float, float, float, float]


def batched_form(cls: type | None) -> Callable[..., Any] | None:
    """The plant's ``stlc_batched(n, **options)``, or None (stlc steps N copies in turn)."""
    make = getattr(cls, "stlc_batched", None)
    return make if callable(make) else None


def declared_obs_scale(cls: type | None) -> tuple[Any, Any] | None:
    """The plant's ``(shift, scale)``, or None where it declares none."""
    scale = getattr(cls, "stlc_obs_scale", None)
    if scale is None:
        return None
    if not isinstance(scale, (tuple, list)) or len(scale) != 2:
        raise ValueError(f"{getattr(cls, '__name__', cls)}.stlc_obs_scale must be a (shift, scale) "
                         f"pair, got {scale!r}")
    return scale[0], scale[1]


def declared_arena(cls: type | None) -> Arena | None:
    """The plant's plot arena ``(xmin, xmax, ymin, ymax)``, or None."""
    arena = getattr(cls, "stlc_arena", None)
    if arena is None:
        return None
    xmin, xmax, ymin, ymax = (float(v) for v in arena)
    return xmin, xmax, ymin, ymax


def declared_signal_ranges(cls: type | None) -> list[list[float]] | None:
    """The plant's ``stlc_signal_ranges`` as [low, high] per signal, or None."""
    ranges = getattr(cls, "stlc_signal_ranges", None)
    if ranges is None:
        return None
    out = [[float(lo), float(hi)] for lo, hi in ranges]
    if not all(lo < hi for lo, hi in out):
        raise ValueError(f"{getattr(cls, '__name__', cls)}.stlc_signal_ranges must be (low, high) pairs "
                         f"with low < high, got {ranges!r}")
    return out


def declared_env_options(cls: type | None, preset: str,
                         bases: Mapping[str, str] | None = None) -> dict[str, Any]:
    """The plant's own options under ``preset``: its entry for the preset, else for the preset's
    base (``bases``, e.g. ``{"authors": "paper"}``), …, else for ``""`` (stlc's defaults)."""
    table = getattr(cls, "stlc_env_options", None) or {}
    name: str | None = preset
    while name is not None:
        if name in table:
            return dict(table[name])
        name = (bases or {}).get(name)
    return dict(table.get("", {}))
