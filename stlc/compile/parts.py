"""A part of a spec (its inner formula φ, a sub-formula φ_i) compiled as a spec of its own.

Shaping reads ρ(x^τ, φ) of the current window, and ``stlc eval`` explains a failing episode by
each φ_i's robustness in the window that broke the spec: both need a part evaluated on its own
(robustness and satisfaction of windows, or of a whole path at every time), compiled once per
spec and part.
"""
from __future__ import annotations

import weakref
from typing import Any

_PARTS: weakref.WeakKeyDictionary[Any, dict[int, Any]] = weakref.WeakKeyDictionary()


def compiled_part(spec: Any, node: Any) -> Any:
    """``node`` (a resolved formula inside ``spec.checked.formula``) as a CompiledSpec."""
    parts = _PARTS.setdefault(spec, {})
    if id(node) not in parts:
        from stlc.check.spec import CheckedSpec
        from stlc.compile.api import compile_spec
        from stlc.compile.plan import horizon

        checked = spec.checked
        parts[id(node)] = (node, compile_spec(CheckedSpec(checked.module, checked.signals,
                                                          checked.constants, node, horizon(node), None)))
    return parts[id(node)][1]   # the node is kept with it: its id stays its own
