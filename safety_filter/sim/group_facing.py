"""The robot's heading at an engaged group in a run log: how the facing rule turned it.

The rule is docs/filter.md section 11. From a log's ground truth and diagnostics: the heading
error to the engaged conversation's o-space centre at the end, when the rule first acted, how
long the turn took, how far the robot moved while the rule acted, and whether its yaw rate kept
changing sign once it faced the group. The facing tests read these;
``python -m safety_filter.sim.group_facing`` prints them for ``approach-group`` and
``approach-group-near``, without tracker noise, with the step scenarios' noise
(:data:`~.scenarios.STEP_NOISE`, ``--duration`` long), each also with the rule off.

Definitions (SI units):

- *o-space centre*: that of the conversational group with the engaged person among the true
  people of the last tick (:func:`~safety_filter.groups.find_groups`);
- *heading error*: the bearing from the robot's reference point to the centre minus its yaw,
  in (-pi, pi];
- *facing ticks*: the ticks whose ``diagnostics["facing"]`` is true (the rule set the command);
- *faced*: the first tick from which the heading error stays within ``deadband`` to the end;
  *time to turn*: from the first facing tick to it;
- *at rest*: from the first tick after which the robot's speed stays at most
  :data:`~safety_filter.arrival.STILL_SPEED` to the end;
- *yaw reversals*: sign changes of the commanded yaw rate once at rest and faced (the later of
  the two), over the ticks where its magnitude exceeds :data:`YAW_RATE_FLOOR` (with the rule
  on or off);
- *approach while facing*: the largest velocity component of the robot towards any person over
  the facing ticks (0: it never moved towards anyone);
- *o-space gap*: the smallest distance from the footprint (its farthest corner around the
  reference point) to a true group's o-space disc over the run (< 0: inside).
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..arrival import STILL_SPEED
from ..groups import find_groups
from ..types import Person
from .log import RunLog

#: Commanded yaw rates below this [rad/s] count as none (the QP's tolerance, not a turn).
YAW_RATE_FLOOR = 1e-3


@dataclass(frozen=True)
class GroupFacing:
    """What :func:`group_facing` finds in a log (times [s] from the run's start, angles [rad]).

    Attributes:
        final_error: the heading error at the end.
        first_facing: the first facing tick's time (None: the rule never acted).
        faced: when the heading error came within the deadband for good (None: not at the end).
        time_to_turn: from ``first_facing`` to ``faced`` (None: either is missing).
        facing_ticks: how many ticks the rule set the command.
        yaw_reversals: sign changes of the commanded yaw rate once at rest and faced.
        travel_while_facing: path length [m] of the robot over the facing ticks (from each to
            the next).
        approach_while_facing: the largest speed [m/s] towards any person over them.
        o_space_gap: the smallest footprint-to-o-space distance [m] over the run.
    """

    final_error: float
    first_facing: float | None
    faced: float | None
    time_to_turn: float | None
    facing_ticks: int
    yaw_reversals: int
    travel_while_facing: float
    approach_while_facing: float
    o_space_gap: float


def _people(tick: dict) -> list[Person]:
    return [
        Person(p["id"], (p["x"], p["y"]), (p["vx"], p["vy"]), p["heading"], engaged=p["engaged"])
        for p in tick["people"]
    ]


def heading_error(robot: dict, centre: tuple[float, float]) -> float:
    """The heading error [rad] of a logged ``robot`` state to ``centre`` (x, y) [m]."""
    bearing = math.atan2(centre[1] - robot["y"], centre[0] - robot["x"])
    return math.remainder(bearing - robot["yaw"], math.tau)


def group_facing(log: RunLog, reach: float, deadband: float) -> GroupFacing:
    """The robot's heading at the engaged group of ``log`` (see the module docstring); ``reach``
    is the footprint's farthest corner [m], ``deadband`` the facing rule's [rad]."""
    engaged = [g for g in find_groups(_people(log.ticks[-1])) if g.engaged]
    if not engaged:
        raise ValueError("the run ends without an engaged group")
    centre = engaged[0].centre
    errors = np.array([heading_error(tick["robot"], centre) for tick in log.ticks])
    facing = np.array([bool(tick["diagnostics"]["facing"]) for tick in log.ticks])
    t, position, velocity = log.t, log.robot_position, log.robot_velocity
    outside = np.flatnonzero(np.abs(errors) > deadband)
    faced = int(outside[-1]) + 1 if len(outside) else 0
    first = int(np.argmax(facing)) if facing.any() else None
    moving = np.flatnonzero(np.hypot(*velocity.T) > STILL_SPEED)
    rest = int(moving[-1]) + 1 if len(moving) else 0
    yaw_rate = log.commands()[max(faced, rest) :, -1]
    signs = np.sign(yaw_rate[np.abs(yaw_rate) > YAW_RATE_FLOOR])
    steps = np.hypot(*np.diff(position, axis=0).T)  # the motion over each tick but the last
    travel = float(steps[facing[:-1]].sum())
    approach, gap = 0.0, math.inf
    for k, tick in enumerate(log.ticks):
        people = _people(tick)
        if facing[k]:
            for person in people:
                offset = np.array(person.position) - position[k]
                towards = float(velocity[k] @ offset) / max(float(np.hypot(*offset)), 1e-9)
                approach = max(approach, towards)
        for group in find_groups(people):
            distance = math.dist(position[k], group.centre)
            gap = min(gap, distance - group.radius - reach)
    time_to_turn = None
    if first is not None and faced < len(t):
        time_to_turn = float(t[faced] - t[first]) if faced > first else 0.0
    return GroupFacing(
        final_error=float(errors[-1]),
        first_facing=None if first is None else float(t[first]),
        faced=float(t[faced]) if faced < len(t) else None,
        time_to_turn=time_to_turn,
        facing_ticks=int(facing.sum()),
        yaw_reversals=int(np.count_nonzero(signs[1:] != signs[:-1])),
        travel_while_facing=travel,
        approach_while_facing=approach,
        o_space_gap=gap,
    )


def main(argv: Sequence[str] | None = None) -> None:
    """Print the heading at the group of each (robot, scenario, setting, seed) as a table row."""
    from dataclasses import replace

    from ..config import FilterConfig
    from .perception import PerceptionSettings, default_latency
    from .scenarios import ROBOTS, STEP_NOISE, make_filter, run_scenario

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", nargs="+", default=list(ROBOTS))
    parser.add_argument("--scenarios", nargs="+", default=["approach-group", "approach-group-near"])
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2, 3])
    parser.add_argument("--duration", type=float, default=25.0)
    args = parser.parse_args(argv)
    print(
        "robot | scenario | setting | seed | end s | final error deg | first facing s | "
        "time to turn s | yaw reversals | travel while facing m | approach while facing m/s | "
        "o-space gap m"
    )
    for robot in args.robots:
        config = FilterConfig(robot=robot)
        deadband = config.facing.deadband if config.facing is not None else 0.0
        reach = config.profile.footprint_radius
        for name in args.scenarios:
            for setting in ("no noise", "noise", "off", "off, noise"):
                noisy = setting in ("noise", "off, noise")
                for seed in args.seeds if noisy else args.seeds[:1]:
                    off = setting.startswith("off")
                    chosen = replace(config, facing=None) if off else config
                    safety_filter = make_filter(robot, chosen)
                    latency = default_latency(config.profile.t1, config.dt)
                    noise = STEP_NOISE if noisy else (0.0, 0.0)
                    result = run_scenario(
                        name,
                        robot=robot,
                        seed=seed,
                        duration=args.duration,
                        perception=PerceptionSettings(latency, *noise),
                        settle=not noisy,
                        safety_filter=safety_filter,
                    )
                    found = group_facing(result.log, reach, deadband)
                    row = [
                        robot,
                        name,
                        setting,
                        str(seed),
                        f"{result.log.t[-1]:.2f}",
                        f"{math.degrees(found.final_error):.2f}",
                        _fmt(found.first_facing),
                        _fmt(found.time_to_turn),
                        str(found.yaw_reversals),
                        f"{found.travel_while_facing:.4f}",
                        f"{found.approach_while_facing:.4f}",
                        f"{found.o_space_gap:.3f}",
                    ]
                    print(" | ".join(row), flush=True)


def _fmt(value: float | None) -> str:
    return "-" if value is None else f"{value:.2f}"


if __name__ == "__main__":
    main()


__all__ = ["YAW_RATE_FLOOR", "GroupFacing", "group_facing", "heading_error", "main"]
