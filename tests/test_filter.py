"""SafetyFilter API: free passage, statuses, invalid input, failures -> flagged stop."""

from __future__ import annotations

import math

import numpy as np
import pytest

from safety_filter import Command, FilterConfig, Person, RobotState, SafetyFilter
from safety_filter.filter import FilterResult, FilterStatus
from safety_filter.solvers import SolveResult, SolveStatus

ROBOTS = ["scout_mini", "go1"]


def fresh(robot="scout_mini", **kwargs) -> SafetyFilter:
    return SafetyFilter(FilterConfig(robot=robot, **kwargs))


@pytest.mark.parametrize("robot", ROBOTS)
def test_nobody_near_passes_the_nominal_shaped_only(robot):
    filt = fresh(robot)
    nominal = Command(0.6, 0.2 if robot == "go1" else 0.0, 0.3)
    far = [Person(1, (40.0, 0.0)), Person(2, (-30.0, 10.0), (0.5, 0.0))]
    for k in range(80):
        result = filt.step(nominal, RobotState(), far, t=k * 0.05)
        assert result.status == "free" and result.status is FilterStatus.FREE
        assert result.reason == ""
    assert result.command.vx == pytest.approx(nominal.vx, abs=1e-9)
    assert result.command.vy == pytest.approx(nominal.vy, abs=1e-9)
    assert result.command.wz == pytest.approx(nominal.wz, abs=1e-9)
    assert filt.last_problem is None
    assert result.diagnostics["ignored_people"] == [1, 2]


def test_constrained_tick_exposes_problem_and_diagnostics():
    filt = fresh()
    result = filt.step(
        Command(1.0), RobotState(velocity=(0.5, 0.0)), [Person("a", (1.2, 0.1))], t=0.0
    )
    assert result.status in ("constrained", "stop")
    diag = result.diagnostics
    person = diag["people"][0]
    assert person["id"] == "a" and person["zone"] in ("physical_interaction", "near_social")
    assert person["d_safety"] == pytest.approx(0.65)
    assert 0.0 <= person["speed_cap"] <= 1.0
    assert diag["solver"] == "daqp" and diag["solver_status"] == "solved"
    assert diag["tick_time"] >= diag["solve_time"] >= 0.0
    assert "braking" in diag["active_constraints"] or result.command.vx < 1.0
    problem = filt.last_problem
    assert problem is not None and problem.hard_rows.any() and problem.meta["nu"] == 2


class _Broken:
    """A stand-in backend that always fails (or raises)."""

    name = "broken"
    is_setup = True

    def __init__(self, mode):
        self.mode = mode

    def setup(self, problem):
        pass

    def solve(self, problem, warm_start=None):
        if self.mode == "raise":
            raise RuntimeError("backend exploded")
        if self.mode == "wrong":  # says solved, returns a point violating the braking rows
            x = np.zeros(problem.n)
            x[0] = 5.0
            return SolveResult(x, SolveStatus.SOLVED, 1, 0.0, solver="broken")
        return SolveResult(None, SolveStatus.INFEASIBLE, 3, 0.0, solver="broken")


@pytest.mark.parametrize("mode", ["infeasible", "raise", "wrong"])
def test_solver_failure_gives_a_flagged_stop_never_the_nominal(mode):
    filt = fresh()
    for k in range(30):  # drive at speed first, far from anyone
        filt.step(Command(1.0), RobotState(velocity=(1.0, 0.0)), [], t=k * 0.05)
    speed = filt.smoother.velocity[0]
    filt.backend = _Broken(mode)
    result = filt.step(
        Command(1.0), RobotState(velocity=(1.0, 0.0)), [Person(1, (2.0, 0.0))], t=2.0
    )
    assert result.status == "stop" and result.reason
    assert result.command.vx < speed  # braking, at the emergency limits
    assert result.diagnostics["fallback"] == "emergency stop"


@pytest.mark.parametrize("robot", ROBOTS)
def test_person_facing_the_robot_head_on_gives_finite_qp_data(robot):
    """The robot on a person's heading line (standing, facing it): the speed field's gradient
    along the plan must stay finite (acos' is infinite there)."""
    filt = fresh(robot)
    person = Person(1, (3.0, 0.0), heading=math.pi)
    for k in range(3):
        result = filt.step(Command(0.5), RobotState(), [person], t=k * 0.05)
        assert result.status in ("free", "constrained")
        problem = filt.last_problem
        assert all(np.isfinite(getattr(problem, name)).all() for name in ("q", "G", "h"))


def test_non_finite_qp_data_gives_a_flagged_stop():
    filt = fresh("go1")
    build = filt.builder.build

    def poisoned(data, *args):
        problem = build(data, *args)
        problem.h[-1] = math.nan  # a soft row: the hard-row check alone would not see it
        return problem

    filt.builder.build = poisoned
    result = filt.step(Command(0.5), RobotState(), [Person(1, (2.0, 0.5))], t=0.0)
    assert result.status == "stop" and "not finite" in result.reason
    assert filt.last_solution is None


def _mutated(obj, name, value):
    object.__setattr__(obj, name, value)
    return obj


BAD_INPUTS = {
    "array nominal": lambda: dict(nominal=np.array([0.5, 0.0, 0.0])),
    "tuple robot": lambda: dict(robot=((0.0, 0.0), 0.0)),
    "nan in command": lambda: dict(nominal=_mutated(Command(0.5), "vx", math.nan)),
    "nan in robot": lambda: dict(robot=_mutated(RobotState(), "yaw", math.nan)),
    "array position": lambda: dict(robot=_mutated(RobotState(), "position", np.zeros(2))),
    "person without position": lambda: dict(
        people=[_mutated(Person(1, (1.0, 1.0)), "position", None)]
    ),
    "inf person velocity": lambda: dict(
        people=[_mutated(Person(1, (1.0, 1.0)), "velocity", (math.inf, 0.0))]
    ),
    "duplicate ids": lambda: dict(people=[Person(1, (1.0, 1.0)), Person(1, (2.0, 1.0))]),
    "not a person": lambda: dict(people=[{"id": 1, "position": (1.0, 1.0)}]),
    "people not a list": lambda: dict(people=Person(1, (1.0, 1.0))),
    "array of people": lambda: dict(people=np.zeros((2, 2))),
    "bool id": lambda: dict(people=[_mutated(Person(1, (1.0, 1.0)), "id", True)]),
    "sideways unicycle": lambda: dict(nominal=Command(0.5, 0.3)),
    "nan time": lambda: dict(t=math.nan),
    "string time": lambda: dict(t="now"),
}


@pytest.mark.parametrize("case", sorted(BAD_INPUTS))
def test_invalid_input_is_a_flagged_stop(case):
    filt = fresh()
    for k in range(20):
        filt.step(Command(0.8), RobotState(velocity=(0.8, 0.0)), [], t=k * 0.05)
    speed = filt.smoother.velocity[0]
    args = dict(nominal=Command(0.8), robot=RobotState(velocity=(0.8, 0.0)), people=[], t=5.0)
    args.update(BAD_INPUTS[case]())
    result = filt.step(**args)
    assert isinstance(result, FilterResult)
    assert result.status == "invalid_input" and result.reason
    assert result.command.vx < speed


def test_time_must_increase():
    filt = fresh()
    assert filt.step(Command(0.3), RobotState(), [], t=1.0).status == "free"
    assert filt.step(Command(0.3), RobotState(), [], t=1.0).status == "invalid_input"
    assert filt.step(Command(0.3), RobotState(), [], t=0.5).status == "invalid_input"
    assert filt.step(Command(0.3), RobotState(), [], t=1.05).status == "free"
    filt.reset()
    assert filt.step(Command(0.3), RobotState(), [], t=0.0).status == "free"


def test_reset_forgets_state():
    filt = fresh("go1")
    for k in range(10):
        filt.step(Command(0.5), RobotState(), [Person(1, (2.0, 0.5))], t=k * 0.05)
    assert filt.last_problem is not None and np.any(filt.smoother.velocity != 0)
    filt.reset()
    assert filt.last_problem is None and filt.last_solution is None
    assert np.all(filt.smoother.velocity == 0)
    assert filt.config.robot.name == "go1" and filt.profile.kinematics == "holonomic"


@pytest.mark.parametrize("robot", ROBOTS)
def test_first_tick_after_construction_or_reset_starts_from_the_measured_velocity(robot):
    """A filter started (or reset) under a moving robot shapes from its speed, not from rest."""
    filt = fresh(robot)
    moving = RobotState(velocity=(0.8, 0.0))
    for _ in range(2):
        result = filt.step(Command(1.0), moving, [], t=0.0)
        assert result.status == "free"
        assert 0.8 <= result.command.vx <= 0.8 + filt.profile.max_acceleration[0] * 0.05
        filt.reset()


def test_personalization_file_is_used(tmp_path):
    from safety_filter.proxemics.personalization import RubberSheet

    path = tmp_path / "row.toml"
    RubberSheet.from_table(("theta", "height"), "whole").save(path)
    filt = fresh(personalization=str(path))
    assert filt.stop_model is not None
