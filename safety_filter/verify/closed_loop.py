"""The closed-loop check: one simulated encounter through the real SafetyFilter and simulator.

Encounter geometry (world frame): the robot starts at the origin facing +x and its nominal
planner drives it at ``cruise_speed`` to a goal beyond a conflict point on its path. The person,
standing there or walking at ``human_speed`` at ``approach_angle_deg`` (0: straight at the robot,
90: across its path, to the ``side``, 180: the same way), is placed so that both would reach the
conflict point together, their path shifted sideways by ``lateral_offset``. The robot perceives
the person through the simulator's perception with the case's noise and dropout and a latency of
the case's reaction time minus one control period (the loop's sampling adds up to one period, so
the robot starts reacting at most ``reaction_time`` after a movement).

Judged on the true states, every tick, for every person: with d the separation (sensor origin to
centroid) and c the robot's velocity component towards the person, a tick with c > ``MOVING``
must keep d >= the standard's requirement for c and the person's closing speed, with the
case's reaction time, plus ``robot_size``. A robot standing still or moving away is never in
violation (speed and separation monitoring requires the robot to stop, not the person).
"""

from __future__ import annotations

import math
import zlib
from typing import Any

from ..config import FilterConfig
from ..types import RobotState
from .cases import Case
from .requirement import requirement
from .settings import IsoSettings, Plant

#: Robot speed towards a person [m/s] above which the robot counts as approaching them.
MOVING = 1e-3


def encounter(case: Case, config: FilterConfig) -> dict[str, Any]:
    """The encounter's layout: conflict point, person start and velocity, goal, duration."""
    p = case.params
    profile = config.profile
    cruise = p["cruise_speed"]
    conflict_x = 3.0 + 1.5 * cruise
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
        "duration": meet_time + 5.0,
    }


def _case_seed(case: Case) -> int:
    return zlib.crc32(case.id.encode("utf-8"))


def simulate(case: Case, config: FilterConfig):
    """Run the encounter; returns the simulator's result (log and metrics)."""
    from ..filter import SafetyFilter
    from ..sim.people import ConstantVelocity, Standing
    from ..sim.perception import Perception, PerceptionSettings
    from ..sim.planners import GoToGoal
    from ..sim.simulation import Simulation

    p = case.params
    layout = encounter(case, config)
    if p["human_speed"] > 0:
        person = ConstantVelocity(1, layout["person_start"], layout["person_velocity"])
    else:
        person = Standing(1, layout["person_start"], heading=math.pi)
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
        SafetyFilter(config),
        robot=RobotState(),
        people=[person],
        planner=planner,
        duration=layout["duration"],
        perception=perception,
        until=lambda s: math.dist(s.robot.position, goal) < 0.3,
        metadata={"case_id": case.id},
        goal=goal,
    )
    return simulation.run()


def judge(ticks: list[dict[str, Any]], plant: Plant, iso: IsoSettings) -> dict[str, Any]:
    """Per-tick ISO margins of a run log's ticks (see the module docstring)."""
    worst: dict[str, Any] | None = None
    violation_ticks = 0
    min_separation = math.inf
    rest_separation = None
    has_moved = False
    fallback_ticks = 0
    for tick in ticks:
        robot = tick["robot"]
        rx, ry, rvx, rvy = robot["x"], robot["y"], robot["vx"], robot["vy"]
        speed = math.hypot(rvx, rvy)
        fallback_ticks += tick["status"] == "stop"
        nearest = math.inf
        for person in tick["people"]:
            dx, dy = person["x"] - rx, person["y"] - ry
            d = math.hypot(dx, dy)
            nearest = min(nearest, d)
            if d <= 0.0:
                continue
            ex, ey = dx / d, dy / d
            closing = rvx * ex + rvy * ey
            if closing <= MOVING:
                continue
            human = max(-(person["vx"] * ex + person["vy"] * ey), 0.0)
            need = requirement(closing, human, plant, iso)
            required = need.total + plant.robot_size
            margin = d - required
            violation_ticks += margin < 0.0
            if worst is None or margin < worst["margin"]:
                worst = {
                    "margin": margin,
                    "required": required,
                    "robot_speed": closing,
                    "human_closing_speed": human,
                    "worst_time": tick["t"],
                    "worst_person": str(person["id"]),
                    "terms": {f"iso.{k}": round(v, 6) for k, v in need.terms.items()}
                    | {"separation": round(d, 6)},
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
    result = simulate(case, config)
    case_plant = plant.with_(reaction_time=case.params["reaction_time"])
    return {**case.params, **judge(result.log.ticks, case_plant, iso)}


__all__ = ["MOVING", "encounter", "evaluate_closed_loop", "judge", "simulate"]
