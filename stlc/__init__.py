"""stlc: Signal Temporal Logic specs compiled to fast evaluators and delay-aware RL.

    >>> import stlc
    >>> spec = stlc.loads("signal x\\nspec G[0,2] x <= 1")
    >>> float(spec.robustness([[0.0], [0.5], [0.25]]))
    0.5

Heavy parts (torch, gymnasium) are imported only when first used.
"""
from __future__ import annotations

from typing import Any

__version__ = "0.1.0"

_LAZY = {
    "parse": ("stlc.syntax.parser", "parse"),
    "parse_file": ("stlc.syntax.parser", "parse_file"),
    "to_text": ("stlc.syntax.printer", "to_text"),
    "check": ("stlc.check.checker", "check"),
    "CheckedSpec": ("stlc.check.spec", "CheckedSpec"),
    "load": ("stlc.compile.api", "load"),
    "loads": ("stlc.compile.api", "loads"),
    "compile_spec": ("stlc.compile.api", "compile_spec"),
    "CompiledSpec": ("stlc.compile.compiled", "CompiledSpec"),
    "FlagTracker": ("stlc.compile.tracker", "FlagTracker"),
    "TauDMDP": ("stlc.env.taud_mdp", "TauDMDP"),
    "SpecError": ("stlc.errors", "SpecError"),
    "TraceError": ("stlc.errors", "TraceError"),
}

__all__ = sorted(_LAZY) + ["__version__"]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        module, attr = _LAZY[name]
        value = getattr(importlib.import_module(module), attr)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'stlc' has no attribute {name!r}")
