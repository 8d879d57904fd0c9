"""The benchmarks package (benchmarks/): the correctness checks, the statistics, the problem sets'
own tolerances, the whole-tick timer and its per-stage table, and a ``--quick`` suite run end to
end (output files present, numbers sane; timings are never asserted)."""

from __future__ import annotations

import ast
import csv
import json
import math
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from benchmarks import checks, stats, tick
from benchmarks.problem_sets import ProblemSet, saved_sets
from benchmarks.reference import Reference
from safety_filter import Command, FilterConfig, RobotState, SafetyFilter
from safety_filter.qp_problem import QPProblem

ROOT = Path(__file__).resolve().parents[1]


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
        [sys.executable, "-m", "benchmarks.run", "--quick", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=240,
        cwd=ROOT,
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


def test_a_problem_set_judges_answers_at_its_own_tolerances(tmp_path):
    """The set carries its check settings (qpbenchmark's TestSet shape), saved with it; the
    hard-row and reference checks stay."""

    def problem_set(tolerances: checks.Tolerances) -> ProblemSet:
        made = ProblemSet("projection", "none", 1, "scout_mini", "", 1, [projection_problem()], [])
        made.tolerances = tolerances
        made.solve_references()
        return made

    near = np.array([0.5 + 1e-3, 0.5])  # 1e-3 over the hard row, close to optimal otherwise
    strict = problem_set(checks.Tolerances())
    assert strict.check(0, X_STAR, True, Z_STAR).ok
    assert strict.check(0, near, True, None).reason == "primal residual"
    loose_tolerances = checks.Tolerances(primal=1e-2, dual=1e-2, gap=1e-2, objective_abs=1e-2)
    loose = problem_set(loose_tolerances)
    assert loose.check(0, near, True, None).ok
    assert [problem.n for problem in loose] == [2] and len(loose) == 1
    loose.save(tmp_path)
    assert ProblemSet.load(tmp_path, "projection").tolerances == loose_tolerances
    loose.references = [Reference(X_STAR, loose.references[0].objective, "disputed", 1.0)]
    disputed = loose.check(0, X_STAR, True, Z_STAR)
    assert not disputed.ok and disputed.reason == "reference disputed"


def tables(out: str) -> list[list[dict]]:
    """The tables the tick timer printed (comment lines left out), each row as {column: cell},
    the totals' statuses parsed."""
    found: list[list[dict]] = []
    header: list[str] = []
    for line in out.splitlines():
        if line[:1] == "#" or not line.strip():
            continue
        cells = line.split()
        if cells[0] == "robot":
            header = cells
            found.append([])
            continue
        if header[-1] == "statuses":
            row = dict(zip(header[:-1], cells, strict=False))
            row["statuses"] = ast.literal_eval(" ".join(cells[len(header) - 1 :]))
        else:
            row = dict(zip(header, cells, strict=True))
        found[-1].append(row)
    return found


TICK_ARGS = ["--robots", "scout_mini", "--samples", "20", "--warmup", "2", "--native", "off"]


def reports_stages() -> bool:
    """Whether the filter's diagnostics carry a per-stage timing record."""
    robot = RobotState((0.0, 0.0), 0.0, (0.0, 0.0), 0.0)
    result = SafetyFilter(FilterConfig(native="off")).step(Command(0.5), robot, [], t=0.0)
    return "stages" in result.diagnostics


def test_tick_timer_prints_one_row_per_case(capsys):
    """The seeded crowd end to end on a few samples: a row per (robot, solver, code, people) with
    positive timings and every tick accounted for in the statuses; the per-stage table exactly
    when the filter reports stages."""
    assert tick.main([*TICK_ARGS, "--people", "0", "3"]) == 0
    found = tables(capsys.readouterr().out)
    totals = found[0]
    assert [(r["robot"], r["code"], r["source"], r["people"]) for r in totals] == [
        ("scout_mini", "vm", "crowd", "0"),
        ("scout_mini", "vm", "crowd", "3"),
    ]
    for row in totals:
        assert float(row["median_us"]) > 0 and float(row["p99_us"]) >= float(row["median_us"])
        assert sum(row["statuses"].values()) == 20
    assert len(found) == (3 if reports_stages() else 1)  # totals, stages, tail


def test_crowd_loop_in_rounds_is_the_loop_run_through():
    """``--rounds``: a crowd loop continued in pieces drives the robot exactly as one run of
    the same ticks (same statuses, commands and pose), so alternating rounds change only when
    each tick is timed."""
    settings = {"time_limit": math.inf}  # no wall-clock decision: the loops must agree
    whole = tick.CrowdLoop("scout_mini", "daqp", 3, "off", settings=settings)
    pieces = tick.CrowdLoop("scout_mini", "daqp", 3, "off", settings=settings)
    rows = whole.run(24)
    pieced = [row for ticks in (5, 1, 10, 8) for row in pieces.run(ticks)]
    assert [r["status"] for r in pieced] == [r["status"] for r in rows]
    assert pieces.tick == whole.tick == 24
    assert pieces.command == whole.command
    assert (pieces.pose == whole.pose).all()


def test_paced_crowd_loop_sleeps_between_ticks_and_computes_the_same():
    """``--period``: the paced loop starts its ticks at least a period apart (a lower bound on
    the wall time, which holds on a loaded machine) and drives the robot exactly as the loop
    run back to back."""
    settings = {"time_limit": math.inf}  # no wall-clock decision: the loops must agree
    paced = tick.CrowdLoop("scout_mini", "daqp", 3, "off", settings=settings, period=0.02)
    plain = tick.CrowdLoop("scout_mini", "daqp", 3, "off", settings=settings)
    start = time.perf_counter()
    rows = paced.run(6)
    assert time.perf_counter() - start >= 5 * 0.02
    assert [r["status"] for r in rows] == [r["status"] for r in plain.run(6)]
    assert paced.command == plain.command
    assert (paced.pose == plain.pose).all()


def test_tick_timer_names_the_pacing_and_refuses_a_bad_period(capsys):
    assert tick.main([*TICK_ARGS, "--people", "1", "--period", "0", "0.001"]) == 0
    totals = tables(capsys.readouterr().out)[0]
    assert [row["source"] for row in totals] == ["crowd", "crowd@1ms"]
    for bad in (["-1"], ["nan"], ["11"], ["0.05", "--problems", "recorded"]):
        with pytest.raises(SystemExit) as exit_info:
            tick.main([*TICK_ARGS, "--period", *bad])
        assert exit_info.value.code == 2
        assert "argument --period" in capsys.readouterr().err


def test_tick_timer_splits_the_samples_into_rounds(capsys):
    """Every case gets exactly ``--samples`` timed ticks whatever the number of rounds."""
    assert tick.main([*TICK_ARGS, "--people", "0", "2", "--rounds", "3"]) == 0
    totals = tables(capsys.readouterr().out)[0]
    assert [sum(row["statuses"].values()) for row in totals] == [20, 20]


def test_tick_timer_prints_the_filter_stages_as_medians(capsys, monkeypatch):
    """Stages in ``diagnostics["stages"]`` [s] become a table of medians [us] per case, the
    filter's order first; a stage some ticks lack is the median over those that have it."""

    class StagedFilter(SafetyFilter):
        ticks = 0

        def step(self, *args, **kwargs):
            result = super().step(*args, **kwargs)
            StagedFilter.ticks += 1
            stages = {"solve": 2e-6, "validate": 1e-6, "extra": 5e-6}
            if StagedFilter.ticks % 2:
                stages["monitor"] = 4e-6
            result.diagnostics["stages"] = stages
            return result

    monkeypatch.setattr(tick, "SafetyFilter", StagedFilter)
    assert tick.main([*TICK_ARGS, "--people", "2", "--samples", "10"]) == 0
    totals, staged, tail = tables(capsys.readouterr().out)
    assert len(totals) == 1 and sum(totals[0]["statuses"].values()) == 10
    assert tail[0]["ticks"] == "1"  # 1 % of 10 ticks: the slowest one
    (row,) = staged
    assert list(row)[6:] == ["validate_us", "solve_us", "monitor_us", "extra_us"]
    assert [float(row[k]) for k in list(row)[6:]] == [1.0, 2.0, 4.0, 5.0]
    assert row["median_us"] == totals[0]["median_us"]


def test_tail_table_names_the_stage_that_grows_on_the_slowest_ticks():
    """The tail table divides each stage's median over the slowest 1 % of ticks (by CPU time)
    by its median over all: a code path that costs more in one stage shows as that stage alone
    far above 1, a slower machine as every stage up alike."""

    def row(cpu_us: float, stages: dict[str, float]) -> dict:
        nan = math.nan
        return {
            **{"time_us": cpu_us, "cpu_us": cpu_us, "status": "constrained", "stages": stages},
            **{"solver_status": "solved", "build_us": nan, "solve_us": 5.0, "rest_us": nan},
        }

    ordinary = [row(100.0 + k * 1e-3, {"validate": 10.0, "groups": 20.0}) for k in range(198)]
    case = {"robot": "r", "solver": "s", "code": "vm", "source": "crowd", "people": 5}
    path = tick.summarise([*ordinary, *(row(300.0, {"validate": 10.0, "groups": 80.0}),) * 2])
    machine = tick.summarise([*ordinary, *(row(300.0, {"validate": 30.0, "groups": 60.0}),) * 2])
    lines = tick.tail_table([(case, path), (case, machine)])
    (by_path, by_machine) = [line.split() for line in lines[2:]]
    head = lines[1].split()
    assert head[7:9] == ["validate_x", "groups_x"]
    assert by_path[4:9] == ["5", "2", "300.0", "1.00", "4.00"]  # people, ticks, cpu, x, x
    assert by_machine[7:9] == ["3.00", "3.00"]
    assert path["tail"]["statuses"] == {"constrained": 2}


def test_tick_rows_without_stages_give_no_stage_table():
    result = SimpleNamespace(
        status=SimpleNamespace(value="free"),
        diagnostics={"build_time": 2e-5, "solve_time": 0.0, "tick_time": 5e-5, "solver_status": ""},
    )
    row = tick.tick_row(result, 50_000, 40_000)
    assert row["time_us"] == 50.0 and row["rest_us"] == pytest.approx(30.0)
    assert row["stages"] == {}
    case = {"robot": "r", "solver": "s", "code": "vm", "source": "crowd", "people": 0}
    assert tick.stage_table([(case, tick.summarise([row]))]) == []
    assert tick.tail_table([(case, tick.summarise([row]))]) == []
    raised = tick.tick_row(ValueError("boom"), 1000, 1000)
    assert raised["status"] == "raised" and math.isnan(raised["build_us"])


def test_tick_timer_replays_recorded_ticks(quick_run: Path, capsys):
    """``--problems DIR``: the ticks the suite recorded, replayed per set (the suite's tick:
    cases), a row per set with that set's number of people."""
    problems = str(quick_run / "problems")
    assert tick.main([*TICK_ARGS, "--people", "1", "--samples", "5", "--problems", problems]) == 0
    totals = tables(capsys.readouterr().out)[0]
    one_person = [n for n in saved_sets(problems) if ProblemSet.load(problems, n).people == 1]
    assert [row["source"] for row in totals] == one_person
    for row in totals:
        assert row["people"] == "1" and sum(row["statuses"].values()) == 5
    assert tick.main([*TICK_ARGS, "--people", "7", "--problems", problems]) == 2


def test_hot_path_benchmark_prints_every_function_for_both_implementations(capsys):
    """``python -m benchmarks.hot_path`` end to end on a few calls, this checkout against itself
    as the baseline: a row per function with positive timings, and the same commands."""
    from benchmarks import hot_path

    argv = ["--robots", "scout_mini", "--people", "0", "3", "--calls", "40", "--ticks", "30"]
    argv += ["--warmup", "5", "--rounds", "2", "--native", "off", "--no-pin"]
    assert hot_path.main([*argv, "--baseline", str(ROOT)]) == 0
    out = capsys.readouterr().out
    rows = {line.split()[0]: line.split() for line in out.splitlines() if line.startswith("  ")}
    functions = ("tick_problem", "TrackHold.update", "detect_groups", "propose", "commit")
    for name in (*functions, "SafetyFilter.step"):
        cells = rows[name]
        assert float(cells[2]) > 0 and float(cells[3]) >= float(cells[2])  # median, p99
    assert out.count("same commands in the recorded closed loop: yes") == 2


def test_floor_benchmark_replays_the_function_and_daqp_as_the_filter_ran_them(capsys):
    """``python -m benchmarks.floor`` end to end on a short loop: a row per part with positive
    timings, the floor and the step/solve ratio, and replays equal to the filter's bit for bit."""
    from benchmarks import floor

    argv = ["--robots", "scout_mini", "--people", "4", "--ticks", "30", "--warmup", "5"]
    assert floor.main([*argv, "--rounds", "2", "--native", "off", "--no-pin"]) == 0
    out = capsys.readouterr().out
    rows = {line[:26].strip(): line[26:].split() for line in out.splitlines() if line[:2] == "  "}
    for name in (*floor.PARTS, "SafetyFilter.step"):
        calls, median, p99 = rows[name]
        assert int(calls) > 0 and 0 < float(median) <= float(p99)
    assert "step / filter's solve:" in out
    assert "replays equal the filter's: yes" in out


def test_floor_benchmark_paced_replays_equal_the_filter_and_take_their_periods(capsys):
    """``--period``: every replayed tick and every step waits for its period (a lower bound on
    the run's wall time, safe on a loaded machine); the replays still equal the filter's."""
    from benchmarks import floor

    argv = ["--robots", "scout_mini", "--people", "4", "--ticks", "10", "--warmup", "2"]
    start = time.perf_counter()
    assert floor.main([*argv, "--rounds", "1", "--native", "off", "--period", "0.005"]) == 0
    # the function's and DAQP's replays (12 ticks each) and the 12 steps, each paced
    assert time.perf_counter() - start >= 3 * 11 * 0.005
    out = capsys.readouterr().out
    assert "paced every 5 ms" in out and "replays equal the filter's: yes" in out


def test_pacer_waits_a_period_after_the_last_call_and_never_for_zero():
    from benchmarks.machine import Pacer

    pace = Pacer(0.01)
    start = time.perf_counter()
    for _ in range(4):
        pace()
    assert time.perf_counter() - start >= 3 * 0.01
    idle = Pacer(0.0)
    start = time.perf_counter()
    for _ in range(1000):
        idle()
    assert time.perf_counter() - start < 0.5  # no sleeping (a generous bound for a busy machine)
