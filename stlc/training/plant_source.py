"""``--env``: from the name of a plant to the plant, the way gymnasium names a user's env.

Three forms, as ``gymnasium.make`` and its entry points spell them:

* ``EnvId`` — an id already registered (``Pendulum-v1``, or one of :data:`stlc.ENVS`);
* ``module:EnvId`` — ``module`` is imported first, and registers ``EnvId`` when it is;
* ``module:ClassName`` — a ``gymnasium.Env`` subclass of ``module``, built with the env options.

The current folder comes first on ``sys.path`` while ``module`` is imported (as ``python -m``
does), so a ``plants.py`` beside the user's spec imports without ``PYTHONPATH``.  Whatever goes
wrong — no such module, an error inside it, an id it does not register, a constructor that
raises — is one line naming the module or id and the fix, never a traceback.

    >>> split_env("plants:Rover-v0"), split_env("Pendulum-v1")
    (('plants', 'Rover-v0'), (None, 'Pendulum-v1'))
"""
from __future__ import annotations

import difflib
import importlib
import inspect
import os
import sys
from collections.abc import Mapping
from types import ModuleType
from typing import Any

from stlc.errors import PlantError, UsageError

FORMS = ("--env takes a registered gymnasium id (Pendulum-v1), module:EnvId (the module registers "
         "EnvId when imported) or module:ClassName (a gymnasium.Env subclass, built with env_options)")
PYTHON = "python:"
"""Prefix of a plant given from Python as an object (``stlc.train(env=...)``): not rebuildable."""
LEGACY_OPTIONS = {"wrap_angle": True}
"""stlc's default env options before plants declared their own (the robot's wrapped heading):
runs of other plants saved them in config.toml; a plant that takes no such keyword is built
without them (:func:`built_options`)."""


def split_env(env: str) -> tuple[str | None, str]:
    """``module:name`` → (module, name); a bare id → (None, id)."""
    module, sep, name = env.partition(":")
    return (module.strip(), name.strip()) if sep else (None, env.strip())


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def import_plant_module(module: str, env: str) -> ModuleType:
    """Import ``module`` with the current folder first on ``sys.path``; failures as one line."""
    cwd = os.getcwd()
    if cwd not in sys.path and "" not in sys.path:
        sys.path.insert(0, cwd)
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if exc.name is not None and (module == exc.name or module.startswith(exc.name + ".")):
            raise PlantError(
                env, f"no module named {module!r} on the path (the current folder {cwd}, "
                "PYTHONPATH, the installed packages); run stlc where its file is, add its folder to "
                "PYTHONPATH or `pip install -e` its package", FORMS) from None
        raise PlantError(env, f"importing module {module!r} failed: {_one_line(exc)} "
                         "(a module it imports is missing: install it)") from None
    except Exception as exc:   # a user's module may raise anything at import time
        raise PlantError(env, f"importing module {module!r} failed: {_one_line(exc)}") from None


def _registry() -> Any:
    import gymnasium  # noqa: F401  (the import registers stlc's own envs)
    from gymnasium.envs.registration import registry

    return registry


def plant_class(env: str) -> type | None:
    """The class ``env`` builds, without building it (None: an entry point that is a function)."""
    from gymnasium.envs.registration import load_env_creator

    module, name = split_env(env)
    if env.startswith(PYTHON):
        return None
    found = import_plant_module(module, env) if module else None
    if found is not None and name.isidentifier() and isinstance(cls := getattr(found, name, None), type):
        return cls
    spec = _registered(env, name, module)
    creator = spec.entry_point
    if isinstance(creator, str):
        try:
            creator = load_env_creator(creator)
        except Exception as exc:
            raise PlantError(env, f"its entry point {spec.entry_point!r} does not load: "
                             f"{_one_line(exc)}") from None
    return creator if isinstance(creator, type) else None


def _registered(env: str, name: str, module: str | None) -> Any:
    registry = _registry()
    if name in registry:
        return registry[name]
    if module:   # suggest only what that module offers: another package's plant is not a fix
        found = sys.modules.get(module)
        offered = [i for i, spec in registry.items() if _entry_module(spec.entry_point) == module]
        offered += [n for n, v in vars(found).items()   # its own classes, not those it imports
                    if isinstance(v, type) and _is_env(v) and v.__module__ == module] if found else []
        near = difflib.get_close_matches(name, offered, n=3)
        hint = f" (did you mean {', '.join(near)}?)" if near else ""
        raise PlantError(env, f"module {module!r} registers no env {name!r} and has no "
                         f"gymnasium.Env class of that name{hint}", FORMS)
    near = difflib.get_close_matches(name, list(registry), n=3)
    hint = f" (did you mean {', '.join(near)}?)" if near else ""
    raise PlantError(env, f"no gymnasium env has this id{hint}", "if a module of yours registers it, "
                     f"name the module: --env yourmodule:{name}; {FORMS}")


def _entry_module(entry_point: Any) -> str | None:
    """The module an entry point (``pkg.mod:Class`` or a callable) lives in."""
    if isinstance(entry_point, str):
        return entry_point.partition(":")[0]
    return getattr(entry_point, "__module__", None)


def _is_env(cls: type) -> bool:
    import gymnasium

    return issubclass(cls, gymnasium.Env) and cls is not gymnasium.Env


def from_run_json(exc: UsageError) -> UsageError:
    """``exc`` from rebuilding a saved run's plant, said as what it is: the user gave no ``--env``
    here, the id is the one the run's run.json recorded (so how ``--env`` names a plant is no fix);
    any other error is returned as it is."""
    if not isinstance(exc, PlantError):
        return exc
    return UsageError(f"this run's plant {exc.env!r} (recorded in its run.json) cannot be built: "
                      f"{exc.problem}; stlc rebuilds it from that id, so make it importable as it was "
                      "when the run trained")


def built_options(env: str, options: Mapping[str, Any]) -> dict[str, Any]:
    """``options`` less the :data:`LEGACY_OPTIONS` at their old default that the plant's
    constructor does not take (an old run of another plant saved them; it never got them)."""
    legacy = [k for k, v in LEGACY_OPTIONS.items() if k in options and options[k] == v]
    return _without_legacy(plant_class(env) if legacy else None, options)


def _without_legacy(cls: type | None, options: Mapping[str, Any]) -> dict[str, Any]:
    """``options`` less the legacy ones at their old default that ``cls`` does not take."""
    out = dict(options)
    for key, value in LEGACY_OPTIONS.items():
        if cls is not None and key in out and out[key] == value and not _accepts(cls, key):
            del out[key]
    return out


def _accepts(cls: type, key: str) -> bool:
    try:
        params = inspect.signature(cls).parameters.values()
    except (TypeError, ValueError):
        return True
    return any(p.name == key or p.kind is inspect.Parameter.VAR_KEYWORD for p in params)


def make_plant(env: str, options: Mapping[str, Any]) -> Any:
    """One plant of ``env`` built with ``options``; every failure is a :class:`UsageError`."""
    import gymnasium as gym

    if env.startswith(PYTHON):
        raise UsageError(f"this run's plant was given from Python ({env[len(PYTHON):]}), so stlc cannot "
                         "build it again: pass it yourself, e.g. stlc.load_policy(DIR).make_env(plant)")
    module, name = split_env(env)
    cls = plant_class(env)     # imports the module, finds the id or the class (or says why not)
    kwargs = _without_legacy(cls, options)
    try:
        if module and name.isidentifier() and cls is not None and name not in _registry():
            return cls(**kwargs)
        return gym.make(name, disable_env_checker=True, **kwargs)
    except TypeError as exc:   # most often an env option the constructor does not take
        raise PlantError(env, f"bad env_options {dict(kwargs)}? building the plant failed: "
                         f"{_one_line(exc)}") from None
    except Exception as exc:   # a user's constructor may raise anything
        raise PlantError(env, f"building the plant failed: {_one_line(exc)}") from None


def plant_record(env: str) -> dict[str, Any]:
    """run.json's ``plant``: what rebuilds it (``env``) and the module to import first."""
    module, _ = split_env(env)
    return {"env": env, "module": None if env.startswith(PYTHON) else module}
