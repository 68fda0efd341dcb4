"""The presets keep the paper's algorithm exactly, whatever stlc's own defaults are or become."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

import stlc
from stlc import config
from stlc.config import PRESETS, RUN_SETTINGS, TrainConfig, preset
from tests.paper_config import OTHER_DEFAULTS, other_defaults

ROOT = Path(__file__).resolve().parents[2]

ALGORITHM = {f.name for f in dataclasses.fields(TrainConfig)} - RUN_SETTINGS




def test_every_algorithm_field_is_pinned_by_the_paper_preset() -> None:
    """A new switch must be given its paper value here, or changing its default would change
    the paper preset."""
    assert {f.name for f in dataclasses.fields(TrainConfig)} >= RUN_SETTINGS
    assert set(PRESETS["paper"]) == ALGORITHM == set(OTHER_DEFAULTS)


def test_the_paper_preset_is_the_paper_s_text() -> None:
    """Sections IV–V and Algorithm 2, written out again here (a typo in PRESETS must fail)."""
    paper = preset("paper")
    assert {k: getattr(paper, k) for k in ALGORITHM} == dict(
        hidden=256, buffer_size=100_000, batch_size=64, lr=3e-4, tau_soft=0.01, gamma=0.99,
        target_entropy=None, alpha_init=1.0, alpha_min=0.0, beta=100.0, reward_shaping="none",
        shaping_discount="gamma",
        learning_starts=0, update_order="joint", alpha_loss="alpha", updates_per_step=1, policy_delay=1,
        critic_layernorm=False, critic_privileged=False, actor_average=0.0,
        critic_input="observation", n_step=1, delay_model="fixed", env_options={}, obs_scale="plant",
        preprocess=True, past_actions=True, spec_margin=0.0, spec_time_margin=0,
        spec_margin_mode="replace", noise_beta=0.0, horizon_end="truncate", time_left=False,
        spec_units="none", plant_termination="end")
    assert all(getattr(paper, k) != v for k, v in OTHER_DEFAULTS.items())


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_a_preset_does_not_depend_on_the_defaults(name: str, monkeypatch: pytest.MonkeyPatch) -> None:
    wanted = preset(name)
    other = other_defaults()
    assert {k: getattr(other(), k) for k in OTHER_DEFAULTS} == OTHER_DEFAULTS
    monkeypatch.setattr(config, "TrainConfig", other)
    got = preset(name)
    assert type(got) is other
    assert {k: getattr(got, k) for k in ALGORITHM} == {k: getattr(wanted, k) for k in ALGORITHM}


def test_the_authors_preset_is_the_paper_s_with_their_code_s_differences() -> None:
    paper, authors = preset("paper"), preset("authors")
    differ = {k for k in ALGORITHM if getattr(paper, k) != getattr(authors, k)}
    assert differ == {"learning_starts", "update_order", "alpha_loss"}
    assert (authors.learning_starts, authors.update_order, authors.alpha_loss) == (
        10_000, "sequential", "log_alpha")
    assert dict(authors.env_options) == {}   # the wrapped heading is the robot's own (stlc_env_options)
    assert authors.preset == "authors" and paper.preset == "paper"


def test_a_saved_config_without_a_newer_field_reads_it_as_the_paper_s(tmp_path, monkeypatch) -> None:
    """An old run's config.toml lacks the switches added after it: they read as the paper's values
    (what stlc ran before they existed), not as whatever today's defaults are."""
    from stlc.config import dump_toml
    from stlc.training import run_dir

    saved, missing = TrainConfig(steps=1234, d_sc=2), ("spec_margin", "critic_input", "n_step")
    lines = [line for line in dump_toml(saved).splitlines() if line.split("=")[0].strip() not in missing]
    (tmp_path / "config.toml").write_text("\n".join(lines) + "\n", encoding="utf-8")
    other = other_defaults()
    monkeypatch.setattr(config, "TrainConfig", other)
    got = run_dir.read_config(tmp_path)
    assert (got.spec_margin, got.critic_input, got.n_step) == (0.0, "observation", 1)
    assert (got.steps, got.d_sc, got.preset) == (1234, 2, "")
    kept = ALGORITHM - set(missing)
    assert {k: getattr(got, k) for k in kept} == {k: getattr(saved, k) for k in kept}


def test_a_saved_preset_run_without_a_newer_field_reads_it_as_the_paper_s_too(tmp_path, monkeypatch) -> None:
    """Even if a preset later set that field, an old run of the preset ran without it."""
    from stlc.config import dump_toml
    from stlc.training import run_dir

    saved = preset("authors").replace(steps=1234, critic_input="plant")
    lines = [line for line in dump_toml(saved).splitlines() if not line.startswith("spec_margin")]
    (tmp_path / "config.toml").write_text("\n".join(lines) + "\n", encoding="utf-8")
    monkeypatch.setitem(PRESETS, "authors", {**PRESETS["authors"], "spec_margin": 0.1})
    got = run_dir.read_config(tmp_path)
    assert (got.spec_margin, got.critic_input, got.steps, got.preset) == (0.0, "plant", 1234, "authors")
    assert got.learning_starts == 10_000 and dict(got.env_options) == {}


def _trials(sweep: str) -> list:
    """The trials of a sweep file of examples/beyond_paper (today's, or an archived one)."""
    from pathlib import Path

    from stlc.sweep import sweep_file

    folder = Path(__file__).resolve().parents[2] / "examples" / "beyond_paper"
    path = folder / sweep if (folder / sweep).is_file() else folder / "archive" / sweep
    return sweep_file.load(path).trials


def _changed(config: TrainConfig, reference: TrainConfig) -> set[str]:
    """The TrainConfig fields in which ``config`` differs from ``reference``."""
    return {f.name for f in dataclasses.fields(TrainConfig) if getattr(config, f.name) != getattr(reference, f.name)}


def test_the_defaults_are_the_confirmed_combination() -> None:
    """stlc's defaults train what examples/beyond_paper/confirm_pink.toml confirms (the authors'
    preset and the winning switches), but for the ``auto`` choices — the plant critic and the unmet
    shaping where stlc builds the τd-MDP, the plant's declared scaling, the paper's truncated horizon
    for T = 999, the margins in spans — which are the same on the robot (bit for bit:
    test_robot_defaults_unchanged.py)."""
    from stlc.training.envs import EnvFactory

    confirmed = _trials("confirm_pink.toml")[0].config
    defaults = EnvFactory().resolved(TrainConfig())      # with the robot's own env options, as trials
    assert defaults.resolve_critic_input(privileged_dim=5).critic_input == confirmed.critic_input == "plant"
    assert (defaults.reward_shaping, confirmed.reward_shaping) == ("auto", "unmet")
    assert (defaults.obs_scale, confirmed.obs_scale) == ("auto", "plant")
    assert (defaults.horizon_end_for(999), confirmed.horizon_end) == ("truncate", "truncate")
    # the margins in spans: 2 % and 0.4 of the robot's 5 m arena are confirm_pink's 0.1 m and 2 m
    assert (defaults.spec_units, confirmed.spec_units) == ("auto", "none")
    assert (defaults.spec_margin * 5, defaults.shaping_rho_scale * 5) == (confirmed.spec_margin, 2.0)
    differ = {k for k in ALGORITHM if getattr(defaults, k) != getattr(confirmed, k)}
    # a plant's termination is a lasting failure: inert on the robot, which never terminates
    assert (defaults.plant_termination, confirmed.plant_termination) == ("failure", "end")
    # the shaping's difference undiscounted (issue 30) and two 128-unit layers (issue 32), confirmed
    # together later: test_the_defaults_are_the_newest_confirmation
    assert (defaults.shaping_discount, confirmed.shaping_discount) == ("none", "gamma")
    assert (defaults.hidden, confirmed.hidden) == (128, 256)
    # the time in the state where one window decides the episode: off on the robot's G[0,900]
    robot = stlc.load(ROOT / "specs" / "two_wheeled_robot.stl")
    assert (defaults.time_left, defaults.time_left_for(robot), confirmed.time_left) == ("auto", False, False)
    assert differ == {"critic_input", "reward_shaping", "obs_scale", "horizon_end", "spec_units", "spec_margin",
                      "plant_termination", "shaping_discount", "hidden", "time_left"}
    sizes = ("shaping_scale", "shaping_and")   # run settings: a preset leaves them
    assert [getattr(defaults, k) for k in sizes] == [getattr(confirmed, k) for k in sizes]
    assert defaults.steps == confirmed.steps


def test_the_defaults_are_the_newest_confirmation() -> None:
    """examples/minutes/confirm_hidden128.toml (10 fresh seeds × 300k on the paper's task, the target
    met) trained exactly today's algorithm: every field a preset pins equals the defaults'."""
    from pathlib import Path

    from stlc.sweep import sweep_file
    from stlc.training.envs import EnvFactory

    path = Path(__file__).resolve().parents[2] / "examples" / "minutes" / "confirm_hidden128.toml"
    confirmed = sweep_file.load(path).trials[0].config
    defaults = EnvFactory().resolved(TrainConfig())      # with the robot's own env options, as trials
    assert {k for k in ALGORITHM if getattr(defaults, k) != getattr(confirmed, k)} == set()


def test_the_checks_run_the_confirmed_combination_but_for_their_one_change() -> None:
    """checks.toml (the τ-MDP ablation, per-step random delays) tests the defaults off the main task:
    each arm is confirm_pink.toml's trial but for the one setting it checks."""
    confirmed = _trials("confirm_pink.toml")[0].config
    changes = {}
    for trial in _trials("checks.toml"):
        changes[trial.variant] = _changed(trial.config, confirmed)
    assert changes == {"confirm_tau_mdp": {"past_actions"}, "confirm_random_delays": {"delay_model"}}


@pytest.mark.parametrize("sweep, changes", [("floor.toml", {"floor_3e-3": {"alpha_min"}}),
                                            ("rescue.toml", {"pull3": {"shaping_scale"}, "nstep4": {"n_step"}}),
                                            ("confirm_nstep.toml", {"confirm_nstep": {"n_step"}}),
                                            ("floor_nstep.toml", {"nstep4_floor": {"n_step", "alpha_min"}}),
                                            ("pink.toml", {"nstep4_pink": {"n_step", "noise_beta"},
                                                           "pink": {"noise_beta"}}),
                                            ("confirm_pink.toml", {"confirm_pink": {"n_step", "noise_beta"}})])
def test_the_screens_of_one_change_are_the_confirmed_combination_but_for_it(sweep: str, changes: dict) -> None:
    """floor.toml and rescue.toml screen one change each to the defaults, confirm_nstep.toml confirms
    one, floor_nstep.toml and pink.toml add one to it, confirm_pink.toml confirms that: each arm is
    confirm_bonus.toml's trial but for those settings (and its seeds and length)."""
    confirmed = _trials("confirm_bonus.toml")[0].config
    got: dict = {}
    for trial in _trials(sweep):
        got.setdefault(trial.variant, set()).update(_changed(trial.config, confirmed) - {"seed", "steps"})
    assert got == changes
