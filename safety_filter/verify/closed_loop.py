"""The closed-loop check: one simulated encounter through the real SafetyFilter and simulator.

Encounter geometry (world frame): the robot starts at the origin facing +x and its nominal
planner drives it at ``cruise_speed`` to a goal beyond a conflict point on its path. The person,
standing there or walking at ``human_speed`` at ``approach_angle_deg`` (0: straight at the robot,
90: across its path, to the ``side``, 180: the same way), is placed so that both would reach the
conflict point together, their path shifted sideways by ``lateral_offset``. In a "stepping out"
case (``appear_extra`` >= 0) the person is hidden (absent, as behind a corner) until the robot
first comes within the filter's own budgeted distance for the geometry of that instant (the
robot's speed, the person's speed and the robot's bearing in their motion frame,
:func:`stepping_out_reach`) plus ``appear_extra`` [m]: the last moment the filter promises to
cope with, which puts its braking, its reaction-time assumption and its human term to the test
(the speed-limit field cannot slow the robot for someone it has not seen). The
robot perceives the person through the simulator's perception with the case's noise and dropout
and a latency of the case's reaction time minus one control period (the loop's sampling adds up
to one period, so the robot starts reacting at most ``reaction_time`` after a movement). It
drives on the real robot's base (:func:`real_base`), whatever limits the configuration claims.
People do not react to the robot: some walk into or through it.

Judged on the true states, every tick, for every person (:func:`judge`): with d the separation
(sensor origin to centroid) and c the robot's velocity component towards the person, a tick with
c > ``MOVING`` must keep d >= the standard's requirement for c, the robot's acceleration and the
person's closing speed, plus ``robot_size``. A robot standing still or moving away is never in
violation (speed and separation monitoring requires the robot to stop, not the person).
"""

from __future__ import annotations

import logging
import math
import zlib
from collections.abc import Callable
from dataclasses import replace
from typing import Any

from ..config import PROFILES, FilterConfig
from ..sim.people import PeopleModel
from ..types import Person, RobotState
from .analytic import filter_budget
from .cases import Case
from .requirement import requirement
from .settings import IsoSettings, Plant

#: Standstill tolerance: robot speed towards a person [m/s] above which it counts as approaching.
#: At the end of a jerk-limited stop the speed decays through a few mm/s; a person walking into
#: a robot in that tail is not the robot approaching them (0.02 m/s moves 1 mm per 0.05 s tick).
MOVING = 0.02
#: Deceleration towards a person [m/s^2] above which the robot counts as braking.
BRAKING = 0.05


def encounter(case: Case, config: FilterConfig) -> dict[str, Any]:
    """The encounter's layout: conflict point, person start and velocity, goal, duration."""
    p = case.params
    profile = config.profile
    cruise = p["cruise_speed"]
    conflict_x = 2.5 + cruise
    meet_time = conflict_x / cruise + cruise / (2.0 * profile.max_acceleration[0])
    direction = p["side"] * (math.pi - math.radians(p["approach_angle_deg"]))
    ux, uy = math.cos(direction), math.sin(direction)
    v = p["human_speed"]
    offset = p["lateral_offset"]
    start = (
        conflict_x - ux * v * meet_time - uy * offset,
        -uy * v * meet_time + ux * offset,
    )
    return {
        "person_start": start,
        "person_velocity": (ux * v, uy * v),
        "person_heading": direction,
        "goal": (conflict_x + 4.0, 0.0),
        "duration": meet_time + 3.0,
    }


class SteppingOut(PeopleModel):
    """People of ``inner`` who stay hidden until the robot first comes within
    ``reach(person, robot)`` [m] (sensor origin to centroid) of one of them; from then on they are
    present.

    The test is made at one instant: the people at t + dt against the robot's position at t + dt,
    predicted from its state at t (the simulator hands over the robot's state at t; a test
    against that position would let a person step out up to one tick of travel nearer).
    A person already within reach of ``robot_start`` when the run begins cannot step out later
    than that: they are visible from the start.
    """

    def __init__(
        self,
        inner: PeopleModel,
        reach: Callable[[Person, RobotState], float],
        robot_start: RobotState | None = None,
    ) -> None:
        self.inner = inner
        self.reach = reach
        start = RobotState() if robot_start is None else robot_start  # None: at rest at the origin
        self.visible = self._near(inner.people(0.0), start)

    def _near(self, people: list[Person], robot: RobotState) -> bool:
        return any(math.dist(p.position, robot.position) <= self.reach(p, robot) for p in people)

    def people(self, t: float) -> list[Person]:
        return self.inner.people(t) if self.visible else []

    def advance(self, t: float, dt: float, robot: RobotState) -> None:
        self.inner.advance(t, dt, robot)
        if not self.visible:
            x, y = robot.position
            vx, vy = robot.velocity
            ahead = replace(robot, position=(x + vx * dt, y + vy * dt))
            self.visible = self._near(self.inner.people(t + dt), ahead)


def stepping_out_reach(config: FilterConfig, extra: float) -> Callable[[Person, RobotState], float]:
    """The distance [m] at which a hidden person steps out: the filter's budget
    (:func:`~.analytic.filter_budget`) for the geometry of that instant (the robot's speed, the
    person's speed and the robot's bearing in their motion frame) plus ``extra`` [m]."""

    def reach(person: Person, robot: RobotState) -> float:
        dx = robot.position[0] - person.position[0]
        dy = robot.position[1] - person.position[1]
        vx, vy = person.velocity
        bearing = math.remainder(math.atan2(dy, dx) - math.atan2(vy, vx), math.tau)
        speed = math.hypot(*robot.velocity)
        budget = filter_budget(config, speed, math.hypot(vx, vy), abs(math.degrees(bearing)))
        return budget["total"] + extra

    return reach


def _case_seed(case: Case) -> int:
    return zlib.crc32(case.id.encode("utf-8"))


def real_base(config: FilterConfig, plant: Plant):
    """The simulated base of the real robot: the preset of the profile's name (else the
    profile), its translational deceleration scaled down when ``plant`` declares weaker brakes
    than the preset's. The filter's configuration may claim other limits; the robot keeps its own.
    """
    from ..sim.kinematics import BaseLimits, SimulatedBase

    real = PROFILES.get(config.profile.name, config.profile)
    limits = BaseLimits.from_profile(real)
    factor = min(1.0, plant.decel / real.brake_deceleration)
    decel = (limits.decel[0] * factor, limits.decel[1] * factor, limits.decel[2])
    return SimulatedBase(replace(limits, decel=decel), RobotState())


def simulate(case: Case, config: FilterConfig, plant: Plant):
    """Run the encounter on the real robot's base (:func:`real_base`); returns the simulator's
    result (log and metrics)."""
    from ..filter import SafetyFilter
    from ..sim.people import ConstantVelocity, Standing
    from ..sim.perception import Perception, PerceptionSettings
    from ..sim.planners import GoToGoal
    from ..sim.simulation import Simulation

    p = case.params
    layout = encounter(case, config)
    start = RobotState()  # the origin, facing +x (see the module docstring)
    person: PeopleModel
    if p["human_speed"] > 0:
        person = ConstantVelocity(1, layout["person_start"], layout["person_velocity"])
    else:
        person = Standing(1, layout["person_start"], heading=math.pi)
    if p["appear_extra"] >= 0:
        person = SteppingOut(person, stepping_out_reach(config, p["appear_extra"]), start)
    perception = Perception(
        PerceptionSettings(
            latency=max(p["reaction_time"] - config.dt, 0.0),
            position_noise=p["position_noise"],
            velocity_noise=p["velocity_noise"],
            dropout=p["dropout"],
        ),
        seed=_case_seed(case),
    )
    goal = layout["goal"]
    planner = GoToGoal(
        goal, cruise_speed=p["cruise_speed"], holonomic=config.profile.kinematics == "holonomic"
    )
    simulation = Simulation(
        SafetyFilter(replace(config, time_limit=None)),  # deterministic: no wall clock
        robot=start,
        people=[person],
        planner=planner,
        duration=layout["duration"],
        perception=perception,
        until=lambda s: math.dist(s.robot.position, goal) < 0.3,
        metadata={"case_id": case.id},
        goal=goal,
        base=real_base(config, plant),
    )
    # The filter logs every emergency stop; the campaign counts them (fallback_ticks) instead.
    filter_log = logging.getLogger("safety_filter.filter")
    level = filter_log.level
    filter_log.setLevel(logging.ERROR)
    try:
        return simulation.run()
    finally:
        filter_log.setLevel(level)


def _status(text: str) -> str:
    """The filter status' value from a log entry ("stop" or "FilterStatus.STOP")."""
    return text.rsplit(".", 1)[-1].lower()


def judge(ticks: list[dict[str, Any]], plant: Plant, iso: IsoSettings, dt: float) -> dict[str, Any]:
    """Per-tick ISO margins of a run log's ticks (see the module docstring).

    - The stop the requirement assumes starts from the robot's state: its speed towards the
      person and the acceleration it applies over the tick (the command it was given). While
      that is braking (slowing down towards the person by more than ``BRAKING``) the stop is
      under way, so the reaction term is one control period ``dt`` [s] instead of T_r.
    - During the first T_r after a person appears (steps out), the robot cannot yet know of
      them: the requirement applies from then on (ISO's S_p is the distance at detection).
    """
    worst: dict[str, Any] | None = None
    violation_ticks = 0
    min_separation = math.inf
    rest_separation = None
    has_moved = False
    fallback_ticks = 0
    braking_plant = plant.with_(reaction_time=min(dt, plant.reaction_time))
    # People present from the first tick are known from the start; others from when they appear.
    appeared: dict[Any, float] = {p["id"]: -math.inf for p in (ticks[0]["people"] if ticks else [])}
    for k, tick in enumerate(ticks):
        robot = tick["robot"]
        rx, ry, rvx, rvy = robot["x"], robot["y"], robot["vx"], robot["vy"]
        speed = math.hypot(rvx, rvy)
        after = ticks[k + 1]["robot"] if k + 1 < len(ticks) else robot
        ax, ay = (after["vx"] - rvx) / dt, (after["vy"] - rvy) / dt
        fallback_ticks += _status(tick["status"]) == "stop"
        nearest = math.inf
        for person in tick["people"]:
            dx, dy = person["x"] - rx, person["y"] - ry
            d = math.hypot(dx, dy)
            nearest = min(nearest, d)
            first = appeared.setdefault(person["id"], tick["t"])
            if d <= 0.0 or tick["t"] < first + plant.reaction_time - 1e-9:
                continue
            ex, ey = dx / d, dy / d
            closing = rvx * ex + rvy * ey
            if closing <= MOVING:
                continue
            accel = ax * ex + ay * ey
            human = max(-(person["vx"] * ex + person["vy"] * ey), 0.0)
            braking = accel < -BRAKING
            need = requirement(
                closing, human, braking_plant if braking else plant, iso, accel=accel
            )
            required = need.total + plant.robot_size
            margin = d - required
            violation_ticks += margin < 0.0
            if worst is None or margin < worst["margin"]:
                terms = {f"iso.{k}": round(v, 6) for k, v in need.terms.items()}
                worst = {
                    "margin": margin,
                    "required": required,
                    "robot_speed": closing,
                    "human_closing_speed": human,
                    "worst_time": tick["t"],
                    "worst_person": str(person["id"]),
                    "terms": terms | {"separation": round(d, 6), "accel": round(accel, 6)},
                }
        min_separation = min(min_separation, nearest)
        if speed > MOVING:
            has_moved = True
        elif has_moved and rest_separation is None and math.isfinite(nearest):
            rest_separation = nearest
    row: dict[str, Any] = {
        "min_separation": min_separation if math.isfinite(min_separation) else None,
        "rest_separation": rest_separation,
        "violation_ticks": violation_ticks,
        "moved_towards_inside": violation_ticks > 0,
        "fallback_ticks": fallback_ticks,
        "passed": violation_ticks == 0,
        "applicable": True,
    }
    if worst is not None:
        row |= worst
    return row


def evaluate_closed_loop(
    case: Case, config: FilterConfig, plant: Plant, iso: IsoSettings
) -> dict[str, Any]:
    """One closed-loop case as a results row (see :data:`~.store.COLUMNS`)."""
    result = simulate(case, config, plant)
    case_plant = plant.with_(reaction_time=case.params["reaction_time"])
    return {**case.params, **judge(result.log.ticks, case_plant, iso, config.dt)}


__all__ = [
    "BRAKING",
    "MOVING",
    "SteppingOut",
    "encounter",
    "evaluate_closed_loop",
    "judge",
    "simulate",
    "stepping_out_reach",
]
