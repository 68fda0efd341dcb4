"""``stlc compile FILE [--nu N --d D] [--json]``: the summary, Table I, and clean errors."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from stlc.check.checker import check
from stlc.cli.main import main
from stlc.syntax.parser import parse

ROOT = Path(__file__).parents[2]
PAPER = str(ROOT / "specs" / "two_wheeled_robot.stl")


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return code, out, err


def as_json(capsys: pytest.CaptureFixture[str], *argv: str) -> dict:
    code, out, _ = run(capsys, "compile", *argv, "--json")
    assert code == 0
    return json.loads(out)


def test_the_papers_numbers_in_json(capsys: pytest.CaptureFixture[str]) -> None:
    info = as_json(capsys, PAPER, "--nu", "2", "--d", "10")
    assert (info["horizon"], info["tau"], info["subformulas"], info["fragment"]) == (999, 100, 2, True)
    assert (info["extended_state_dim"], info["preprocessed_state_dim"]) == (320, 25)
    assert info["signals"] == ["x", "y", "theta"] and info["kind"] == "G"
    assert len(info["subformula_texts"]) == 2 and info["subformula_texts"][0].startswith("F[0,99]")


def test_tau_mdp_without_past_actions(capsys: pytest.CaptureFixture[str]) -> None:
    info = as_json(capsys, PAPER, "--nu", "2", "--d", "0")
    assert (info["extended_state_dim"], info["preprocessed_state_dim"]) == (300, 5)


def test_dims_keys_only_with_nu_and_d(capsys: pytest.CaptureFixture[str]) -> None:
    assert "extended_state_dim" not in as_json(capsys, PAPER)


def test_the_formula_is_normalised_and_reparses(capsys: pytest.CaptureFixture[str]) -> None:
    info = as_json(capsys, PAPER)
    assert "region1" not in info["formula"] and "3.75 <= x <= 5" in info["formula"]
    again = check(parse("signal x, y, theta\nspec " + info["formula"] + "\n"))
    assert again.horizon == 999 and again.require_fragment().M == 2


def test_text_output(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "compile", PAPER, "--nu", "2", "--d", "10")
    assert code == 0
    for piece in ("T = hrz(Φ) = 999", "τ = hrz(φ) + 1 = 100", "2 sub-formulae", "φ_1 = F[0,99]",
                  "φ_2 = F[0,99]", "= 320", "= 25"):
        assert piece in out


def test_outside_the_fragment(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = tmp_path / "nested.stl"
    path.write_text("const c = 2\nsignal p\nspec G[0,10] G[0,5] F[0,3] p > c\n", encoding="utf-8")
    info = as_json(capsys, str(path), "--nu", "1", "--d", "3")      # unrolled exactly: G[0,10] ⋀ F[t,t+3]
    assert info["fragment"] and info["unrolled"] and (info["tau"], info["subformulas"]) == (9, 6)
    assert info["subformula_texts"][:2] == ["F[0,3] p > 2", "F[1,4] p > 2"]
    assert info["preprocessed_state_dim"] == 1 + 6 + 3
    path.write_text("const c = 2\nsignal p\nspec G[0,10] G[0,500] F[0,3] p > c\n", encoding="utf-8")
    info = as_json(capsys, str(path), "--nu", "1", "--d", "3")      # 501 sub-formulae: within the limit
    assert info["subformulas"] == 501
    path.write_text("const c = 2\nsignal p\nspec G[0,10] G[0,5] F[0,3] (p > c or G[0,99] F[0,1] p < c)\n",
                    encoding="utf-8")
    info = as_json(capsys, str(path), "--nu", "1", "--d", "3")      # too large to unroll
    assert info["fragment"] is False and info["horizon"] == 118
    assert info["tau"] is None and info["subformulas"] is None and info["subformula_texts"] is None
    assert info["extended_state_dim"] is None and info["preprocessed_state_dim"] is None
    assert "full STL" in info["fragment_problems"][0]
    assert info["formula"] == "G[0,10] G[0,5] F[0,3] (p > 2 or G[0,99] F[0,1] p < 2)"   # constant folded
    code, out, _ = run(capsys, "compile", str(path))
    assert code == 0 and "outside the τd-MDP fragment" in out and "n/a" in out


@pytest.mark.parametrize("argv, message", [
    (["--nu", "2"], "--nu and --d go together"),
    (["--d", "3"], "--nu and --d go together"),
    (["--nu", "0", "--d", "3"], "--nu must be >= 1"),
    (["--nu", "2", "--d", "-1"], "--d must be >= 0"),
])
def test_bad_dimension_options(capsys: pytest.CaptureFixture[str], argv: list[str], message: str) -> None:
    code, out, err = run(capsys, "compile", PAPER, *argv)
    assert code == 2 and message in err and out == ""


def test_invalid_spec_and_missing_file(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    bad = tmp_path / "bad.stl"
    bad.write_text("signal x\nspec G[0,1.5] x\n", encoding="utf-8")
    code, _, err = run(capsys, "compile", str(bad))
    assert code == 2 and "not an integer" in err and "expected a formula" in err
    code, _, err = run(capsys, "compile", str(tmp_path / "missing.stl"), "--json")
    assert code == 2 and "no such file" in err


@pytest.mark.parametrize("name, message", [
    *[(bad, "must be a Python identifier ending in .py, e.g. robot_spec.py")
      for bad in ("my-spec.py", "spec.stl.py", "module.txt", "1st.py", "class.py")],
    *[(shadow, "would shadow it") for shadow in ("numpy.py", "torch.py", "json.py", "stlc.py")],
])
def test_a_module_name_python_cannot_import_is_refused(capsys: pytest.CaptureFixture[str],
                                                       tmp_path: Path, name: str, message: str) -> None:
    code, out, err = run(capsys, "compile", PAPER, "-o", str(tmp_path / name))
    assert code == 2 and message in err and out == ""
    assert list(tmp_path.iterdir()) == []


def test_a_module_written_before_may_be_written_again(capsys: pytest.CaptureFixture[str],
                                                      tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Regenerating robot_spec.py in the folder that imports it is not "shadowing" it."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    for _ in range(2):
        code, _, err = run(capsys, "compile", PAPER, "-o", "robot_spec.py")
        assert code == 0, err


def test_exponentially_shared_formula_is_summarised(capsys: pytest.CaptureFixture[str],
                                                     tmp_path: Path) -> None:
    lines = ["signal x", "a0 = F[0,1] x > 0"]
    lines += [f"a{i} = a{i - 1} and a{i - 1}" for i in range(1, 41)]
    path = tmp_path / "dag.stl"
    path.write_text("\n".join([*lines, "spec G[0,5] a40", ""]), encoding="utf-8")
    info = as_json(capsys, str(path))
    assert info["horizon"] == 6 and info["formula"].startswith("<more than 100,000 nodes")
