"""``stlc check FILE``: verdicts, exit codes, and clean errors (never a traceback)."""
from __future__ import annotations

import os
import pathlib
import subprocess
import sys
from pathlib import Path

import pytest

from stlc.cli.main import main

ROOT = Path(__file__).parents[2]
PAPER = ROOT / "specs" / "two_wheeled_robot.stl"


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return code, out, err


def write(tmp_path: Path, text: str, name: str = "spec.stl") -> str:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return str(path)


def test_fragment_spec(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "check", str(PAPER))
    assert code == 0
    assert out.splitlines()[0] == f"{PAPER}: valid spec; in the τd-MDP fragment"
    assert "T = 999" in out and "τ = 100" in out and "M = 2" in out


def test_valid_spec_outside_the_fragment(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = write(tmp_path, "signal x\nspec G[0,900] F[0,99] G[0,50] (x >= 0 or F[0,3] x >= 1)\n")
    code, out, _ = run(capsys, "check", path)
    assert code == 0
    first = out.splitlines()[0]
    assert first.startswith(f"{path}: valid spec; outside the τd-MDP fragment: nested temporal operator")
    assert "note:" in out and "^" in out and "more than 512 sub-formulae" in out and "error" not in out


def test_unrolled_spec_shows_the_rewrite_and_its_numbers(capsys: pytest.CaptureFixture[str],
                                                        tmp_path: Path) -> None:
    path = write(tmp_path, "signal x\nspec G[0,9] not F[0,5] x <= 1\n")
    code, out, _ = run(capsys, "check", path, "--nu", "1", "--d", "2")
    assert code == 0
    lines = out.splitlines()
    assert lines[0] == (f"{path}: valid spec; outside the τd-MDP fragment as written; unrolled exactly "
                        "into Φ' = G[0,9] φ' with M = 1, τ = 6, T = 14")
    assert lines[1] == "  Φ' = G[0,9] G[0,5] not x <= 1"
    assert "n_x + M + d·n_u = 4" in out and "G[0,5] not (x <= 1)" in out and "error" not in out
    import json

    code, out, _ = run(capsys, "check", path, "--json", "--nu", "1", "--d", "2")
    report = json.loads(out)
    assert not report["in_fragment"] and report["tau_d"] and report["preprocessed_state_dim"] == 4
    assert report["unrolled"]["subformulas"] == ["G[0,5] not x <= 1"]
    assert (report["unrolled"]["M"], report["unrolled"]["tau"], report["unrolled"]["horizon"]) == (1, 6, 14)


def test_invalid_spec_exits_2_with_the_message(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = write(tmp_path, "signal x, y\nspec G[0,10] z <= 1 and G[10,0] y\n")
    code, out, err = run(capsys, "check", path)
    assert code == 2 and out == ""
    assert f"{path}:2:14: error: unknown signal or constant `z`" in err
    assert "reversed" in err and "3 problems found" in err and "hint:" in err


def test_syntax_errors_exit_2(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    code, _, err = run(capsys, "check", write(tmp_path, "signal x\nspec G[0,10 x <= 1\n"))
    assert code == 2 and "error" in err


def test_missing_file(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    code, _, err = run(capsys, "check", str(tmp_path / "nope.stl"))
    assert code == 2 and "no such file" in err


def test_directory(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    code, _, err = run(capsys, "check", str(tmp_path))
    assert code == 2 and "is a directory" in err


def test_unreadable_file(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                         monkeypatch: pytest.MonkeyPatch) -> None:
    path = write(tmp_path, "signal x\nspec G[0,1] x <= 1\n")

    def refuse(*args: object, **kwargs: object) -> None:
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(pathlib.Path, "open", refuse)
    monkeypatch.setattr(pathlib.Path, "read_text", refuse)
    code, _, err = run(capsys, "check", path)
    assert code == 2 and "Permission denied" in err


def test_binary_file(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = tmp_path / "mesh.stl"
    path.write_bytes(b"solid cube\n\xff\xfe\x00\x01")
    code, _, err = run(capsys, "check", str(path))
    assert code == 2 and "byte" in err


def test_real_process_prints_no_traceback(tmp_path: Path) -> None:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    bad = write(tmp_path, "signal x\nspec G[0,1e12] x <= 1e400\n")
    for argv, code in (([str(PAPER)], 0), ([bad], 2), ([str(tmp_path)], 2)):
        done = subprocess.run([sys.executable, "-m", "stlc.cli.main", "check", *argv],
                              capture_output=True, text=True, cwd=ROOT, env=env, timeout=120)
        assert done.returncode == code, done.stderr
        assert "Traceback" not in done.stdout + done.stderr
    assert "horizon cap" in done.stderr or "directory" in done.stderr


def test_json_gives_every_problem_with_its_place(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    """For editors and CI: one JSON object on stdout, spec errors included (exit 2), each with
    its 1-based start and end and its hint; only a file that cannot be read stays a message."""
    import json

    path = write(tmp_path, "signal x, y\nspec G[0,10] z <= 1 and G[10,0] y\n")
    code, out, err = run(capsys, "check", path, "--json")
    report = json.loads(out)
    assert code == 2 and err == "" and report["valid"] is False
    spans = [(e["line"], e["column"], e["end_column"]) for e in report["errors"]]
    assert spans == [(2, 14, 15), (2, 26, 32), (2, 33, 34)]
    assert report["errors"][0]["message"] == "unknown signal or constant `z`"
    assert report["errors"][1]["hint"] == "write [0, 10]"
    code, out, _ = run(capsys, "check", write(tmp_path, "signal x\nspec G[0,3] (x <=\n", "syntax.stl"), "--json")
    assert code == 2 and json.loads(out)["errors"][0]["line"] == 2
    code, out, _ = run(capsys, "check", str(PAPER), "--json")
    report = json.loads(out)
    assert code == 0 and report["in_fragment"] and report["horizon"] == 999
    assert report["fragment"] == {"kind": "G", "outer_end": 900, "tau": 100, "M": 2}
    neg = write(tmp_path, "signal x\nspec G[0,9] not F[0,5] x <= 1\n", "neg.stl")
    code, out, _ = run(capsys, "check", neg, "--json")
    report = json.loads(out)
    assert code == 0 and not report["in_fragment"] and report["fragment"] is None
    assert report["fragment_problems"][0]["hint"].startswith("push the negation inside")
    assert report["tau_d"] and report["unrolled"]["M"] == 1
    code, out, err = run(capsys, "check", str(tmp_path / "missing.stl"), "--json")
    assert code == 2 and out == "" and "no such file" in err
