"""The solver benchmark suite (benchmarks/): its correctness checks, its statistics, and a
``--quick`` run end to end (output files present, numbers sane; timings are never asserted)."""

from __future__ import annotations

import ast
import csv
import importlib.util
import json
import math
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

from safety_filter.qp_problem import QPProblem

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"


def load(name: str) -> ModuleType:
    """A self-contained benchmark module by file (benchmarks/ is scripts, not a package)."""
    spec = importlib.util.spec_from_file_location(f"benchmarks_{name}", BENCHMARKS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


checks = load("checks")
stats = load("stats")


def projection_problem() -> QPProblem:
    """min 1/2 |x - (1, 1)|^2  s.t.  x0 + x1 <= 1 (hard),  x0 <= 10 (always-true filler row),
    0 <= x <= 2. Optimum x* = (0.5, 0.5), multipliers z = (0.5, 0), z_box = 0."""
    return QPProblem(
        P=np.eye(2),
        q=-np.ones(2),
        G=np.array([[1.0, 1.0], [1.0, 0.0]]),
        h=np.array([1.0, 10.0]),
        lb=np.zeros(2),
        ub=np.full(2, 2.0),
        hard_rows=np.array([True, False]),
    )


X_STAR = np.array([0.5, 0.5])
Z_STAR = checks.Multipliers(np.array([0.5, 0.0]), np.zeros(2))


def verdict(x, multipliers, found=True):
    problem = projection_problem()
    objective = problem.objective(X_STAR)
    return checks.check_solution(
        problem, x, found, multipliers, X_STAR, objective, checks.Tolerances(), nu=1
    )


def test_exact_answer_passes_with_solver_multipliers():
    result = verdict(X_STAR, Z_STAR)
    assert result.ok, result.reason
    assert result.dual_source == "solver"
    assert result.dual_residual < 1e-12 and result.duality_gap < 1e-12


def test_multipliers_recovered_when_missing_or_wrong():
    missing = verdict(X_STAR, None)
    assert missing.ok and missing.dual_source == "recovered"
    wrong = verdict(X_STAR, checks.Multipliers(np.array([0.2, 0.0]), np.zeros(2)))
    assert wrong.ok and wrong.dual_source == "recovered"  # x is optimal, its duals were not


def test_recovered_multipliers_match_the_true_ones():
    recovered = checks.recover_multipliers(projection_problem(), X_STAR, 1e-9)
    np.testing.assert_allclose(recovered.z, Z_STAR.z, atol=1e-12)
    np.testing.assert_allclose(recovered.z_box, 0.0, atol=1e-12)


def test_reported_success_with_a_wrong_answer_fails():
    interior = verdict(np.array([0.45, 0.45]), None)  # feasible, not optimal
    assert not interior.ok and interior.reason == "dual residual"
    outside = verdict(np.array([0.5 + 1e-3, 0.5]), None)  # violates the hard row
    assert not outside.ok and outside.reason == "primal residual"
    assert outside.hard_violation == pytest.approx(1e-3)
    assert outside.u0_error == pytest.approx(1e-3)


def test_negative_multiplier_and_solver_failure_are_caught():
    # x optimal but the solver's multipliers have the wrong sign; recovery fixes the
    # certificate, so x itself passes. A non-optimal x with negative multipliers fails.
    bad_sign = checks.Multipliers(np.array([-0.5, 0.0]), np.zeros(2))
    assert verdict(X_STAR, bad_sign).ok
    assert not verdict(np.array([0.4, 0.4]), bad_sign).ok
    failed = verdict(X_STAR, Z_STAR, found=False)
    assert not failed.ok and failed.reason == "solver reported failure"
    none = verdict(None, None, found=False)
    assert not none.ok and none.reason == "no answer"


def test_shifted_geometric_mean_and_profile():
    assert stats.shifted_geometric_mean(np.array([10.0, 10.0])) == pytest.approx(10.0)
    assert stats.shifted_geometric_mean(np.array([0.0, 30.0]), 10.0) == pytest.approx(10.0)
    profile = stats.performance_profile(
        {"a": np.array([1.0, 2.0, np.inf]), "b": np.array([2.0, 1.0, 4.0])},
        np.array([1.0, 2.0, 10.0]),
    )
    np.testing.assert_allclose(profile["a"], [1 / 3, 2 / 3, 2 / 3])
    np.testing.assert_allclose(profile["b"], [2 / 3, 1.0, 1.0])
    summary = stats.time_summary(np.arange(1.0, 1001.0), budget_us=900.0)
    assert summary["median"] == pytest.approx(500.5)
    assert summary["max"] == 1000.0
    assert summary["deadline_miss"] == pytest.approx(0.1)


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("bench")
    completed = subprocess.run(
        [sys.executable, str(BENCHMARKS / "run.py"), "--quick", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=240,
        cwd=BENCHMARKS.parent,
    )
    assert completed.returncode == 0, completed.stderr[-3000:]
    return out


def test_quick_run_writes_every_output(quick_run: Path):
    for name in (
        "results.json",
        "results.md",
        "summary.csv",
        "tick_summary.csv",
        "samples.csv",
        "ticks.csv",
        "nlp.csv",
        "readme_table.md",
        "percentiles.png",
        "profiles.png",
    ):
        assert (quick_run / name).stat().st_size > 0, name
    assert list((quick_run / "problems").glob("*.npz"))


def test_quick_run_numbers_are_sane(quick_run: Path):
    results = json.loads((quick_run / "results.json").read_text())
    assert {s["people"] for s in results["problem_sets"]} >= {1}
    for problem_set in results["problem_sets"]:  # a set may be empty if all its QPs had NaN
        assert problem_set["qps"] + problem_set["invalid_qps"] > 0
        assert set(problem_set["references"]) <= {"daqp", "quadprog", "clarabel"}
    assert any(problem_set["qps"] for problem_set in results["problem_sets"])
    rows = results["solve"]
    assert rows and results["tick"]
    for row in rows + results["tick"]:
        assert row["samples"] > 0
        assert 0 < row["median"] <= row["p90"] <= row["p99"] <= row["p99.9"] <= row["max"]
        assert 0.0 <= row["deadline_miss"] <= 1.0
    for row in rows:
        assert 0.0 <= row["success_rate"] <= 1.0
        assert row["wrong"] + row["not_solved"] <= row["samples"]
    # The exact active-set solvers must be right on every recorded QP (these are the references'
    # own algorithms, called through the same benchmark path).
    for row in rows:
        if row["backend"] in ("qpsolvers:daqp", "qpsolvers:quadprog", "filter:daqp"):
            assert row["success_rate"] == 1.0, row
            assert row["max_hard_violation"] <= 1e-6
    with (quick_run / "samples.csv").open() as sink:
        assert sum(1 for _ in csv.DictReader(sink)) == sum(row["samples"] for row in rows)
    names = {row["backend"] for row in rows}
    assert {"qpsolvers:daqp", "filter:daqp", "filter:osqp", "casadi:qpoases"} <= names
    assert results["recommendation"]["backend"] is not None
    for row in results["nlp"]:
        assert row["compared"] + row["failures"] > 0
        assert row["u0_gap_max"] >= 0.0
    assert math.isfinite(results["duration_s"])


def test_tick_benchmark_prints_one_row_per_case(capsys):
    """benchmarks/tick.py end to end on a few samples: a row per (robot, solver, code, people)
    with positive timings and every tick accounted for in the statuses."""
    tick = load("tick")
    assert (
        tick.main(
            [
                "--robots",
                "scout_mini",
                "--people",
                "0",
                "3",
                "--samples",
                "20",
                "--warmup",
                "2",
                "--native",
                "off",
            ]
        )
        == 0
    )
    rows = [line.split() for line in capsys.readouterr().out.splitlines() if line[:1] != "#"]
    header, body = rows[0], rows[1:]
    assert header[:4] == ["robot", "solver", "code", "people"]
    assert [(r[0], r[2], r[3]) for r in body] == [
        ("scout_mini", "vm", "0"),
        ("scout_mini", "vm", "3"),
    ]
    for row in body:
        assert float(row[4]) > 0 and float(row[5]) >= float(row[4])
        statuses = ast.literal_eval(" ".join(row[11:]))  # the printed dict
        assert sum(statuses.values()) == 20
