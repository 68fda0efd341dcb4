"""Emitted modules: standalone, injection-free, deep-formula safe, equal to the in-process evaluator."""
from __future__ import annotations

import ast
import importlib.util
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

import stlc
from stlc.check.checker import check
from stlc.check.spec import CheckedSpec
from stlc.cli.main import main
from stlc.compile.codegen import emit_module
from stlc.compile.plan import horizon
from stlc.syntax.ast import Always, And, BinOp, Comparison, Eventually, Interval, Module, Not, Number, Or, SignalRef
from stlc.syntax.parser import parse

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests/ → `reference`
from reference.strategies import cases, checked_spec

ROOT = Path(__file__).parents[2]
PAPER = ROOT / "specs" / "two_wheeled_robot.stl"
_count = iter(range(10**9))


def load_module(source: str, directory: Path):
    name = f"stlc_emitted_{next(_count)}"
    path = directory / f"{name}.py"
    path.write_text(source, encoding="utf-8")
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_paper_module_equals_in_process(tmp_path):
    compiled = stlc.load(PAPER)
    mod = load_module(emit_module(compiled.checked), tmp_path)
    assert (mod.SIGNALS, mod.HORIZON, mod.TAU, mod.KIND, mod.M) == (("x", "y", "theta"), 999, 100, "G", 2)
    assert compiled.subformulas == mod.SUBFORMULAS
    x = np.random.default_rng(0).uniform(0, 6, (7, 1003, 3))
    for args in ((x,), (x[0],), (x.astype(np.float32),)):
        np.testing.assert_array_equal(mod.robustness(*args), compiled.robustness(*args))
        np.testing.assert_array_equal(mod.satisfied(*args), compiled.satisfied(*args))
    np.testing.assert_array_equal(mod.robustness(x, all_times=True), compiled.robustness(x, all_times=True))
    w = x[:, 200:300]
    np.testing.assert_array_equal(mod.flags(w, raw=True), compiled.flags(w, raw=True))
    np.testing.assert_array_equal(mod.reward(w, beta=7.0), compiled.reward(w, beta=7.0))
    with pytest.raises(mod.TraceError, match="horizon\\+1 = 1000"):
        mod.robustness(x[:, :10])
    assert issubclass(mod.TraceError, ValueError)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(case=cases(fragment=True) | cases())
def test_generated_specs_emit_equal_modules(case, tmp_path):
    compiled = stlc.compile_spec(checked_spec(case.formula, case.signals, case.fragment))
    mod = load_module(emit_module(compiled), tmp_path)
    x = np.asarray(case.traces)
    np.testing.assert_array_equal(mod.robustness(x, all_times=True), compiled.robustness(x, all_times=True))
    np.testing.assert_array_equal(mod.satisfied(x, all_times=True), compiled.satisfied(x, all_times=True))
    if compiled.tau is not None and x.shape[1] >= compiled.tau:
        w = x[:, :compiled.tau]
        np.testing.assert_array_equal(mod.flags(w), compiled.flags(w))
        np.testing.assert_array_equal(mod.reward(w), compiled.reward(w))


def test_deep_formula_compiles_one_operation_per_line(tmp_path):
    """3,000 nested operators (past the parser's limit, built directly): nested Python
    expressions would not compile beyond ~200 levels; one operation per line does."""
    x = SignalRef("x", 0)
    body = Comparison("<=", x, Number(0.0))
    for i in range(1, 3000):
        right = Comparison(">=", BinOp("*", x, Number(float(i))), Number(0.5))
        body = ((And if i % 2 else Or)(body, right) if i % 3
                else Not(Eventually(Interval(Number(0.0), Number(1.0)), body)))
    phi = Always(Interval(Number(0.0), Number(3.0)), body)
    compiled = stlc.compile_spec(CheckedSpec(Module(()), ("x",), {}, phi, horizon(phi), None))
    source = emit_module(compiled)
    mod = load_module(source, tmp_path)
    traces = np.random.default_rng(1).uniform(-2, 2, (3, compiled.horizon + 5, 1))
    np.testing.assert_array_equal(mod.robustness(traces, all_times=True),
                                  compiled.robustness(traces, all_times=True))
    depth = max(len(line) - len(line.lstrip()) for line in source.splitlines())
    assert depth <= 16                                    # straight-line code, no nesting


def test_no_user_text_becomes_code(tmp_path):
    """Signal names that are Python builtins only ever appear inside string literals."""
    text = "signal os, sys, evil\nspec F[0,2] os + sys <= 1 and G[0,1] evil > -1"
    source = emit_module(check(parse(text)))
    tree = ast.parse(source)
    names = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}
    names |= {n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute)}
    assert not names & {"os", "sys", "evil"}
    strings = {n.value for n in ast.walk(tree) if isinstance(n, ast.Constant)}
    assert {"os", "sys", "evil"} <= strings
    mod = load_module(source, tmp_path)
    assert mod.SIGNALS == ("os", "sys", "evil")
    assert mod.robustness(np.zeros((3, 3))) == 1.0


def test_standalone_imports_numpy_only(tmp_path):
    path = tmp_path / "robot_spec.py"
    assert main(["compile", str(PAPER), "-o", str(path)]) == 0
    probe = ("import sys, numpy as np; sys.path.insert(0, sys.argv[1]); import robot_spec as m; "
             "r = m.robustness(np.full((1000, 3), 4.0)); "
             "print(float(r), 'stlc' in sys.modules, 'torch' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", probe, str(tmp_path)], capture_output=True,
                         text=True, check=True, cwd=tmp_path).stdout.split()
    assert out == [repr(-1.5), "False", "False"]            # region 2: 2.5 - 4


def test_cli_emit_python_prints_the_module(capsys):
    assert main(["compile", str(PAPER), "--emit", "python"]) == 0
    out = capsys.readouterr().out
    assert out.startswith('"""Evaluators for one Signal Temporal Logic spec') and "def robustness(" in out
    compile(out, "<emitted>", "exec")
