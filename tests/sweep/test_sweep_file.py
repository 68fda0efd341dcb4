"""Reading SWEEP.toml: precedence, names, and a clear error (file, key) for every mistake."""
from __future__ import annotations

from pathlib import Path

import pytest

from stlc.cli.main import main
from stlc.errors import UsageError
from stlc.sweep import sweep_file
from tests.sweep.conftest import BASE, TWO_VARIANTS, write_sweep


def test_trials_in_file_order_with_their_folders(two_by_two: Path, tmp_path: Path) -> None:
    sweep = sweep_file.load(two_by_two)
    assert [t.name for t in sweep.trials] == ["proposed/seed0", "proposed/seed1",
                                               "tau_mdp/seed0", "tau_mdp/seed1"]
    assert sweep.trials[2].folder(tmp_path) == tmp_path / "tau_mdp" / "seed0"
    assert sweep.trials[0].config.past_actions and not sweep.trials[2].config.past_actions
    assert {t.config.steps for t in sweep.trials} == {96}
    assert sweep.total_steps == 4 * 96


def test_precedence_preset_then_base_then_variant(tmp_path: Path) -> None:
    body = """\
[variants."authors/proposed"]
preset = "authors"
[variants."authors/slow"]
preset = "authors"
learning_starts = 7
steps = 50
[variants.plain]
"""
    path = write_sweep(tmp_path, body, base=BASE.replace("learning_starts = 0", "learning_starts = 3"))
    a, slow, plain = (sweep_file.load(path).trials[i] for i in (0, 2, 4))
    assert a.variant == "authors/proposed" and a.config.preset == "authors"
    assert a.config.update_order == "sequential" and a.config.env_options == {"wrap_angle": True}
    assert a.config.learning_starts == 3          # [base] overrides the preset
    assert slow.config.learning_starts == 7 and slow.config.steps == 50   # the variant overrides both
    assert plain.config.preset == "" and plain.config.learning_starts == 3
    assert a.folder(tmp_path) == tmp_path / "authors" / "proposed" / "seed0"


def test_seed_ranges_and_a_variant_s_own_seeds(tmp_path: Path) -> None:
    path = write_sweep(tmp_path, '[variants.a]\n[variants.b]\nseeds = [7]\n', seeds='"0-2,5"')
    assert [t.name for t in sweep_file.load(path).trials] == [
        "a/seed0", "a/seed1", "a/seed2", "a/seed5", "b/seed7"]


def test_seed_major_order_gives_every_variant_its_first_seeds_first(tmp_path: Path) -> None:
    path = write_sweep(tmp_path, '[variants.a]\n[variants.b]\nseeds = [7]\n[variants.c]\n', seeds='"0-2"')
    path.write_text('order = "seeds"\n' + path.read_text())
    assert [t.name for t in sweep_file.load(path).trials] == [
        "a/seed0", "b/seed7", "c/seed0", "a/seed1", "c/seed1", "a/seed2", "c/seed2"]


@pytest.mark.parametrize("body, top, message", [
    (TWO_VARIANTS + "[variants.x]\nhiden = 3\n", "",
     r"\[variants\.x\]: unknown key 'hiden'"),
    (TWO_VARIANTS, "colour = 1\n", r"key 'colour': unknown key; known keys: spec, env"),
    (TWO_VARIANTS, 'order = "random"\n', r"order: expected one of 'variants', 'seeds', got 'random'"),
    (TWO_VARIANTS + "[variants.y]\nseeds = []\n", "", r"\[variants\.y\] seeds: no seeds"),
    (TWO_VARIANTS + "[variants.z]\npreset = \"mine\"\n", "", r"unknown preset 'mine'"),
    (TWO_VARIANTS + "[variants.w]\nbatch_size = 0\n", "", r"\[variants\.w\]: batch_size must be > 0"),
    (TWO_VARIANTS + "[variants.v]\nspec = \"nowhere.stl\"\n", "", r"spec file .*nowhere\.stl not found"),
    ("", "", r"variants: missing"),
    (TWO_VARIANTS + '[variants."bad name"]\n', "", r"a variant name is letters"),
])
def test_a_bad_sweep_file_names_the_file_and_the_key(tmp_path: Path, body: str, top: str,
                                                    message: str) -> None:
    path = write_sweep(tmp_path, body)
    path.write_text(top + path.read_text())
    with pytest.raises(UsageError, match=message) as err:
        sweep_file.load(path)
    assert str(path) in str(err.value)


def test_empty_seeds_at_the_top(tmp_path: Path) -> None:
    with pytest.raises(UsageError, match=r"seeds: no seeds"):
        sweep_file.load(write_sweep(tmp_path, TWO_VARIANTS, seeds="[]"))


def test_missing_spec_key_and_missing_spec_file(tmp_path: Path) -> None:
    path = tmp_path / "s.toml"
    path.write_text("seeds = [0]\n[variants.a]\n")
    with pytest.raises(UsageError, match=r"s\.toml: spec: missing"):
        sweep_file.load(path)
    path.write_text('spec = "gone.stl"\n[variants.a]\n')
    with pytest.raises(UsageError, match=r"spec file .*gone\.stl not found"):
        sweep_file.load(path)


def test_a_spec_outside_the_fragment_is_refused_with_its_position(tmp_path: Path) -> None:
    path = write_sweep(tmp_path, TWO_VARIANTS)
    (tmp_path / "small.stl").write_text("signal x\nspec (x <= 1) U[0,600] (x >= 2)\n")   # M > 512 unrolled
    with pytest.raises(UsageError, match=r"small\.stl:2:"):
        sweep_file.load(path)


def test_cli_exits_2_and_starts_nothing(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write_sweep(tmp_path, TWO_VARIANTS + "[variants.x]\nhiden = 3\n")
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "unknown key 'hiden'" in err and str(path) in err and "Traceback" not in err
    assert not out.exists()


def test_only_selects_trials_and_says_when_nothing_matches(two_by_two: Path, tmp_path: Path,
                                                           capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sweep", str(two_by_two), "--out", str(tmp_path / "o"), "--dry-run",
                 "--only", "tau_mdp"]) == 0
    listed = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in listed] == ["tau_mdp/seed0", "tau_mdp/seed1"]
    assert main(["sweep", str(two_by_two), "--out", str(tmp_path / "o"), "--only", "nope"]) == 2
    assert "matches no trial; variants: proposed, tau_mdp" in capsys.readouterr().err


def test_env_problems_are_found_before_anything_starts(tmp_path: Path) -> None:
    path = write_sweep(tmp_path, '[variants.a]\nenv_options = {colour = "red"}\n')
    with pytest.raises(UsageError, match=r"\[variants\.a\]: .*bad env_options"):
        sweep_file.load(path)
    path = write_sweep(tmp_path, '[variants.b]\nenv = "NoSuchEnv-v9"\n')
    with pytest.raises(UsageError, match=r"\[variants\.b\]: --env NoSuchEnv-v9"):
        sweep_file.load(path)


def test_env_options_merge_between_base_and_variant(tmp_path: Path) -> None:
    path = write_sweep(tmp_path, "[variants.a]\nenv_options = {wrap_angle = true}\n",
                       base=BASE + "env_options = {noise_std = 0.02}\n")
    (trial,) = sweep_file.load(path).trials[:1]
    assert trial.variant == "a" and trial.config.env_options == {"noise_std": 0.02, "wrap_angle": True}


def test_a_changed_variant_is_not_mistaken_for_its_finished_trials(
        two_by_two: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    small = two_by_two.read_text().replace("steps = 96", "steps = 24")
    two_by_two.write_text(small)
    assert main(["sweep", str(two_by_two), "--out", str(out), "--serial", "--only", "tau_mdp"]) == 0
    two_by_two.write_text(small.replace("past_actions = false", "past_actions = false\nlr = 0.001"))
    capsys.readouterr()
    assert main(["sweep", str(two_by_two), "--out", str(out), "--resume"]) == 2
    err = capsys.readouterr().err
    assert "tau_mdp/seed0: lr 0.0003 → 0.001" in err and "give the changed variant a new name" in err


def test_an_auto_critic_matches_the_plant_critic_it_trained(
        two_by_two: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A trial's config.toml keeps ``auto`` resolved (the plant critic: a sweep always builds the
    τd-MDP); resuming under ``auto`` is the same trial, under ``observation`` a changed one."""
    out = tmp_path / "out"
    small = two_by_two.read_text().replace("steps = 96", "steps = 24")
    auto = small.replace("past_actions = false", 'past_actions = false\ncritic_input = "auto"')
    two_by_two.write_text(auto)
    assert main(["sweep", str(two_by_two), "--out", str(out), "--serial", "--only", "tau_mdp"]) == 0
    assert 'critic_input = "plant"' in (out / "tau_mdp" / "seed0" / "config.toml").read_text()
    assert main(["sweep", str(two_by_two), "--out", str(out), "--serial", "--only", "tau_mdp", "--resume"]) == 0
    two_by_two.write_text(auto.replace('critic_input = "auto"', 'critic_input = "observation"'))
    capsys.readouterr()
    assert main(["sweep", str(two_by_two), "--out", str(out), "--resume"]) == 2
    assert "tau_mdp/seed0: critic_input 'plant' → 'observation'" in capsys.readouterr().err


def test_a_stale_start_is_cleared_but_nothing_with_content(tmp_path: Path) -> None:
    from stlc.sweep.trial import _clear_stale_start

    stale = tmp_path / "stale"
    (stale / "checkpoints").mkdir(parents=True)
    (stale / "spec.stl").write_text("x")
    (stale / ".config.toml.tmp123").write_text("x")
    _clear_stale_start(stale)
    assert not stale.exists()
    kept = tmp_path / "kept"
    (kept / "checkpoints" / "ckpt_10").mkdir(parents=True)
    _clear_stale_start(kept)
    assert kept.exists()
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("x")
    _clear_stale_start(mine)
    assert (mine / "notes.txt").exists()
