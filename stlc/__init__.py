"""stlc: Signal Temporal Logic specs compiled to fast evaluators and delay-aware RL.

    >>> import stlc
    >>> spec = stlc.loads("signal x\\nspec G[0,2] x <= 1")
    >>> float(spec.robustness([[0.0], [0.5], [0.25]]))
    0.5

Heavy parts (torch, gymnasium) are imported only when first used.  The package's gymnasium
envs (:data:`ENVS`) are registered as soon as gymnasium is imported, before or after stlc,
without ``import stlc`` importing gymnasium itself (about 0.2 s).
"""
from __future__ import annotations

import sys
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
    "UsageError": ("stlc.errors", "UsageError"),
    "train": ("stlc.api", "train"),
    "open_run": ("stlc.api", "open_run"),
    "Run": ("stlc.api", "Run"),
    "load_policy": ("stlc.policy.policy", "load_policy"),
    "Policy": ("stlc.policy.policy", "Policy"),
    "Controller": ("stlc.policy.controller", "Controller"),
}

#: gymnasium id -> entry point; a string entry point imports no env code until ``make``
ENVS = {"stlc/TwoWheeledRobot-v0": "stlc.env.robot:TwoWheeledRobot",
        "stlc/Rover-v0": "stlc.env.bench_plants:Rover",
        "stlc/DoubleIntegrator-v0": "stlc.env.bench_plants:DoubleIntegrator",
        "stlc/ContinuousCartPole-v0": "stlc.env.bench_plants:ContinuousCartPole"}
#: the plant ``stlc train`` uses when no ``--env`` is given: the paper's robot
DEFAULT_ENV = "stlc/TwoWheeledRobot-v0"

__all__ = [*sorted(_LAZY), "DEFAULT_ENV", "ENVS", "__version__", "register_envs"]


def register_envs() -> None:
    """Register :data:`ENVS` with gymnasium (idempotent; imports gymnasium)."""
    from gymnasium.envs.registration import register, registry

    for env_id, entry_point in ENVS.items():
        if env_id not in registry:
            register(id=env_id, entry_point=entry_point)


class _AfterGymnasium:
    """Wraps gymnasium's loader: once its module has run, :func:`register_envs`."""

    def __init__(self, loader: Any) -> None:
        self._loader = loader

    def __getattr__(self, name: str) -> Any:
        return getattr(self._loader, name)

    def create_module(self, spec: Any) -> Any:
        return self._loader.create_module(spec)

    def exec_module(self, module: Any) -> None:
        self._loader.exec_module(module)
        register_envs()


class _RegisterOnImport:
    """A one-shot ``sys.meta_path`` finder that hooks the first import of gymnasium."""

    def find_spec(self, fullname: str, path: Any = None, target: Any = None) -> Any:
        if fullname != "gymnasium":
            return None
        sys.meta_path[:] = [f for f in sys.meta_path if not isinstance(f, _RegisterOnImport)]
        for finder in sys.meta_path:                       # whoever would have found it
            find = getattr(finder, "find_spec", None)
            spec = find(fullname, path, target) if find is not None else None
            if spec is not None:
                if spec.loader is not None and hasattr(spec.loader, "exec_module"):
                    spec.loader = _AfterGymnasium(spec.loader)
                return spec
        return None


if "gymnasium" in sys.modules:
    register_envs()
elif not any(isinstance(f, _RegisterOnImport) for f in sys.meta_path):
    sys.meta_path.insert(0, _RegisterOnImport())


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        module, attr = _LAZY[name]
        value = getattr(importlib.import_module(module), attr)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'stlc' has no attribute {name!r}")
