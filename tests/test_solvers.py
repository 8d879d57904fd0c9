"""Every backend returns the same u_0 (within its own tolerance) on the filter's QPs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from safety_filter import Command, FilterConfig, Person, RobotState, SafetyFilter
from safety_filter.exceptions import ConfigError, MissingDependencyError
from safety_filter.qp_problem import QPProblem, load_problems, save_problems
from safety_filter.solvers import SolveStatus, available_solvers, make_backend

REFERENCE = "qpsolvers:quadprog" if "qpsolvers:quadprog" in available_solvers() else "daqp"


def recorded_problems(robot: str, ticks: int = 40) -> list[QPProblem]:
    """The filter's own QPs from a seeded closed-loop crowd run (copies, tick order)."""
    rng = np.random.default_rng(11)
    filt = SafetyFilter(FilterConfig(robot=robot, time_limit=None))
    start = rng.uniform([1.0, -2.0], [4.0, 2.0], (6, 2))
    velocity = rng.uniform(-0.6, 0.6, (6, 2))
    x, problems = 0.0, []
    for k in range(ticks):
        people = [
            Person(i, tuple(start[i] + velocity[i] * k * 0.05), tuple(velocity[i]))
            for i in range(6)
        ]
        result = filt.step(
            Command(0.7, 0.0, 0.3 * math.sin(0.1 * k)),
            RobotState((x, 0.0), 0.0, (0.4, 0.0), 0.0),
            people,
            t=k * 0.05,
        )
        x += result.command.vx * 0.05
        if filt.last_problem is not None:
            problems.append(filt.last_problem)
    return problems


@pytest.fixture(scope="module", params=["scout_mini", "go1"])
def problems(request):
    return recorded_problems(request.param)


@pytest.mark.parametrize("name", available_solvers())
def test_backends_agree_on_u0(name, problems):
    reference = make_backend(REFERENCE, time_limit=1.0)
    backend = make_backend(name, time_limit=1.0)
    nu = problems[0].meta["nu"]
    worst = 0.0
    for problem in problems:
        ref = reference.solve(problem)
        got = backend.solve(problem)
        assert ref.status is SolveStatus.SOLVED
        assert got.status is SolveStatus.SOLVED, (name, got.raw_status)
        assert problem.max_violation(got.x, problem.hard_rows) <= max(backend.tolerance, 1e-6)
        worst = max(worst, float(np.max(np.abs(got.x[:nu] - ref.x[:nu]))))
        assert got.solve_time >= 0.0 and got.solver == name
    assert worst <= backend.tolerance, f"{name}: max |u0 - ref| = {worst:.2e}"


def test_unknown_and_missing_backends(monkeypatch):
    from safety_filter import solvers

    for name in ("simplex", "qpsolvers:notasolver", "casadi:notaplugin"):
        with pytest.raises(ConfigError, match=r"unknown solver.*available: .*daqp"):
            make_backend(name)
    monkeypatch.delitem(solvers._FACTORIES, "qpsolvers:clarabel", raising=False)
    with pytest.raises(MissingDependencyError, match=r"safety-filter\[solvers\]"):
        make_backend("qpsolvers:clarabel")  # a solver of the extra
    # daqp is a dependency of safety-filter, not of an extra: a broken install says so.
    monkeypatch.delitem(solvers._FACTORIES, "daqp")
    monkeypatch.setitem(solvers._BROKEN, "daqp", "No module named 'daqp'")
    with pytest.raises(MissingDependencyError) as err:
        make_backend("daqp")
    assert "dependency of safety-filter" in str(err.value) and "[" not in str(err.value)


def _infeasible() -> QPProblem:
    # x <= -1 and -x <= -1 (x >= 1): empty.
    return QPProblem(
        np.eye(1),
        np.zeros(1),
        np.array([[1.0], [-1.0]]),
        np.array([-1.0, -1.0]),
        np.array([-10.0]),
        np.array([10.0]),
    )


@pytest.mark.parametrize("name", ["daqp", "osqp", "qpsolvers:quadprog", "casadi:qpoases"])
def test_infeasible_problem_is_not_solved(name):
    if name not in available_solvers():
        pytest.skip(f"{name} not installed")
    result = make_backend(name, time_limit=1.0).solve(_infeasible())
    assert result.status is not SolveStatus.SOLVED
    assert result.x is None


def test_time_limit_marks_late_solutions():
    problem = recorded_problems("scout_mini", ticks=5)[-1]
    backend = make_backend("qpsolvers:quadprog" if REFERENCE != "daqp" else "daqp", time_limit=1e-9)
    result = backend.solve(problem)
    assert result.status is SolveStatus.TIME_LIMIT and result.x is None


def test_persistent_backends_follow_changing_values():
    """daqp and osqp keep their workspace: after solving other problems they still give the
    reference answer (updates overwrite every value, including filler rows becoming real)."""
    problems = recorded_problems("go1")
    for name in ("daqp", "osqp"):
        backend = make_backend(name, time_limit=1.0)
        reference = make_backend(REFERENCE, time_limit=1.0)
        for problem in problems[::-1]:
            got, ref = backend.solve(problem), reference.solve(problem)
            nu = problem.meta["nu"]
            assert np.max(np.abs(got.x[:nu] - ref.x[:nu])) <= backend.tolerance


def test_problems_round_trip_through_npz(tmp_path):
    problems = recorded_problems("scout_mini", ticks=5)
    path = tmp_path / "qps.npz"
    save_problems(path, problems)
    again = load_problems(path)
    assert len(again) == len(problems)
    np.testing.assert_array_equal(again[-1].G, problems[-1].G)
    np.testing.assert_array_equal(again[-1].pattern, problems[-1].pattern)


def test_casadi_osqp_takes_the_iteration_limit():
    from safety_filter.solvers import available_solvers

    if "casadi:osqp" not in available_solvers():
        pytest.skip("casadi has no osqp plugin here")
    # min |x - (5, 5)|^2 / 2 subject to x1 + x2 <= 1: OSQP needs more than one iteration.
    problem = QPProblem(
        np.eye(2),
        np.array([-5.0, -5.0]),
        np.array([[1.0, 1.0]]),
        np.array([1.0]),
        np.full(2, -10.0),
        np.full(2, 10.0),
    )
    assert make_backend("casadi:osqp").solve(problem).status is SolveStatus.SOLVED
    capped = make_backend("casadi:osqp", max_iterations=1).solve(problem)
    assert capped.raw_status == "maximum iterations reached"
    assert make_backend("casadi:osqp").max_iterations == 4000
