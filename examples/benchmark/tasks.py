"""The benchmark's tasks (``tasks.toml``) as typed records, and the τd-MDP env each is judged on.

A task is data: a spec, a plant, its options, the delays and a budget.  :meth:`Task.make_env` builds the
env exactly as ``stlc eval`` does (the plant stlc would make, wrapped by
:func:`stlc.training.envs.wrap` under the task's config for evaluation), so a feasibility
controller that satisfies the spec on it satisfies it where the agent is scored.

    >>> [t.name for t in load_tasks()][:2]
    ['robot_paper', 'robot_gf']
"""
from __future__ import annotations

import importlib.util
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
TASKS = HERE / "tasks.toml"
DELAY_KEYS = ("d_sc", "d_ca", "d_sc_max", "d_ca_max", "delay_model")


@dataclass(frozen=True)
class Task:
    """One row of ``tasks.toml``; the field comments are that file's header."""

    name: str
    about: str
    spec: Path
    env: str
    d_sc: int
    d_ca: int
    d_sc_max: int
    d_ca_max: int
    delay_model: str
    steps: int
    controller: str
    env_options: dict[str, Any] = field(default_factory=dict)
    reset_options: dict[str, Any] = field(default_factory=dict)
    requires: str | None = None

    @property
    def delays(self) -> dict[str, Any]:
        return {key: getattr(self, key) for key in DELAY_KEYS}

    @property
    def delay_text(self) -> str:
        """``3+4`` (fixed) or ``U[0,2]+U[0,3]/step`` (redrawn per decision)."""
        if self.delay_model == "fixed":
            return f"{self.d_sc}+{self.d_ca}"
        return f"U[0,{self.d_sc_max}]+U[0,{self.d_ca_max}]/{self.delay_model}"

    def missing(self) -> str | None:
        """Why the task cannot run here (its ``requires`` does not import), or None."""
        if self.requires and importlib.util.find_spec(self.requires) is None:
            return f"{self.name}: needs the {self.requires!r} package (pip install {self.requires})"
        return None

    def config(self, **overrides: Any) -> dict[str, Any]:
        """The task's part of a run's config (``stlc.train(**task.config(), ...)``): its delays and
        options; the method's fields are left to stlc's defaults or to ``overrides``."""
        return {**self.delays, "env_options": dict(self.env_options),
                "reset_options": dict(self.reset_options), **overrides}

    def make_env(self, **overrides: Any) -> Any:
        """The τd-MDP env of one evaluation episode, built as ``stlc eval`` builds it."""
        from stlc.config import from_mapping
        from stlc.training import spec_units
        from stlc.training.envs import EnvFactory, for_evaluation, wrap
        from stlc.training.run_setup import load_spec

        spec = load_spec(self.spec)[0]
        config = for_evaluation(from_mapping(self.config(**overrides)))
        factory = EnvFactory(self.env)
        units = factory.make_plant(factory.env_options(config))   # a plant of its own, as a run measures
        config = spec_units.resolve(config, units, spec)          # its signals' ranges (spec_units)
        units.close()
        plant = factory.make_plant(factory.env_options(config))
        return wrap(plant, spec, config, factory.resolved_obs_scale(spec, config, plant)[0])


def load_tasks(path: Path = TASKS) -> list[Task]:
    """Every task of ``path``, in file order, with the spec paths made absolute."""
    from stlc.config import read_toml

    tasks = []
    for name, row in read_toml(path, "benchmark task file").items():
        row = dict(row)
        row["spec"] = (path.parent / row["spec"]).resolve()
        tasks.append(Task(name=name, **row))
    return tasks


def task(name: str) -> Task:
    """The task called ``name``."""
    found = {t.name: t for t in load_tasks()}
    if name not in found:
        raise KeyError(f"no task {name!r}; the tasks are {', '.join(found)}")
    return found[name]
