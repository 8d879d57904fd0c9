"""``safety-filter run``: a scenario's people and planner, through the filter, out to a robot.

The scenario runs in real time: each control period the people, perception and planner of the
simulation produce the nominal command, the SafetyFilter makes it safe, and a platform client
sends it to the robot (``go1-sim`` and ``scout-mini-sim`` start a simulated robot on loopback
UDP or a python-can virtual bus; ``go1`` and ``scout-mini`` drive the real one). The robot's own
feedback (its odometry and measured velocity) is the robot state the filter and the metrics see.
Prints a summary of the run (``--json``: the metrics, the platform faults and the late ticks as
one JSON object) and the platform's faults to stderr; ``--log`` writes the run log (JSON Lines)
tick by tick. Closing, interrupted or failed, always leaves the robot stopped. Every argument is
checked before the robot is connected.

Exit codes: 0 the run went as planned; 1 the platform reported faults, ticks ran late (the loop
missed its control period) or the filter fell back to a stop; 2 usage or input error; 130
interrupted.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from collections import Counter
from contextlib import ExitStack
from pathlib import Path
from typing import Any

from ..exceptions import ConfigError, InvalidInputError, PlatformError
from ..types import Command, RobotState
from . import _args

#: --platform choices -> robot profile.
PLATFORMS: dict[str, str] = {
    "go1-sim": "go1",
    "scout-mini-sim": "scout_mini",
    "go1": "go1",
    "scout-mini": "scout_mini",
}


def register(subparsers: argparse._SubParsersAction) -> None:
    from ..sim.scenarios import SCENARIOS

    parser = subparsers.add_parser(
        "run",
        help="run a scenario through the filter to a (simulated or real) robot, in real time",
        description="\n\n".join(__doc__.split("\n\n")[1:3]),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--platform", choices=tuple(PLATFORMS), required=True)
    parser.add_argument("--scenario", required=True, choices=SCENARIOS, help="scenario name")
    parser.add_argument("--duration", type=_args.positive, help="longest run time [s]")
    parser.add_argument("--seed", type=_args.seed, default=0, help="perception noise seed (>= 0)")
    parser.add_argument(
        "--people-file", type=_args.input_file, help="trajectory file for crowd-replay"
    )
    parser.add_argument(
        "--log",
        type=_args.output_file(".jsonl"),
        help="JSON Lines run log, written tick by tick (its folder must exist)",
    )
    parser.add_argument("--no-settle", action="store_true", help="run the full duration")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    go1 = parser.add_argument_group("go1")
    go1.add_argument("--host", default="192.168.123.161", help="Go1 high-level address")
    go1.add_argument("--port", type=_args.port(), default=8082, help="Go1 high-level UDP port")
    go1.add_argument(
        "--local-port", type=_args.port(0), default=8080, help="local UDP port (0: any)"
    )
    scout = parser.add_argument_group("scout-mini")
    scout.add_argument("--channel", default="can0", help="CAN channel")
    scout.add_argument("--interface", default="socketcan", help="python-can interface")
    parser.set_defaults(func=run)


def limits_of(profile: Any):
    """The profile's velocity range as platform limits (vy = 0 for a unicycle)."""
    from platforms.base import VelocityLimits

    low, high = profile.min_velocity, profile.max_velocity
    if profile.kinematics == "unicycle":
        return VelocityLimits(vx=(low[0], high[0]), vy=(0.0, 0.0), wz=(low[1], high[1]))
    return VelocityLimits(vx=(low[0], high[0]), vy=(low[1], high[1]), wz=(low[2], high[2]))


class PlatformBase:
    """Stands in for the simulator's base: the state is the robot's feedback, a step sends.

    The robot's odometry is mapped into the scenario's world frame so that the pose it reports
    when the run starts is the scenario's start pose. :meth:`step` sends the command and waits
    for the next control period (real-time pacing).

    Args:
        platform: a connected :class:`platforms.base.Platform`.
        start: the scenario's initial robot state (world frame).
    """

    def __init__(self, platform: Any, start: RobotState) -> None:
        self.platform = platform
        first = platform.state()
        if first.odometry is None:
            raise PlatformError(f"{type(platform).__name__} reports no odometry")
        self._origin = first.odometry
        self._start = (start.position[0], start.position[1], start.yaw)
        self._deadline: float | None = None
        self.faults: Counter[str] = Counter()
        self.late_ticks = 0

    @property
    def state(self) -> RobotState:
        """The robot's state in the scenario's world frame, from its latest feedback."""
        return self._world(self.platform.state())

    def step(self, command: Command, dt: float) -> RobotState:
        """Send ``command``, wait until the next period of ``dt`` [s], count the active faults
        (once per tick) and return the new state."""
        self.platform.send(command)
        now = time.monotonic()
        self._deadline = (now if self._deadline is None else self._deadline) + dt
        delay = self._deadline - now
        if delay > 0:
            time.sleep(delay)
        else:
            self.late_ticks += 1
            if delay < -dt:  # more than a period behind: resume from now, do not rush
                self._deadline = now
        feedback = self.platform.state()
        self.faults.update(feedback.fault_codes)
        return self._world(feedback)

    def _world(self, feedback: Any) -> RobotState:
        ox, oy, oyaw = feedback.odometry
        x0, y0, yaw0 = self._origin
        sx, sy, syaw = self._start
        turn = syaw - yaw0
        c, s = math.cos(turn), math.sin(turn)
        dx, dy = ox - x0, oy - y0
        yaw = math.remainder(syaw + oyaw - yaw0, math.tau)
        bvx, bvy, wz = feedback.velocity
        cy, sy_ = math.cos(yaw), math.sin(yaw)
        return RobotState(
            (sx + c * dx - s * dy, sy + s * dx + c * dy),
            yaw,
            (cy * bvx - sy_ * bvy, sy_ * bvx + cy * bvy),
            wz,
        )


def _platform(name: str, profile: Any, connection: dict[str, Any], stack: ExitStack):
    """The platform client for ``name`` (starting the simulated robot it talks to)."""
    limits = limits_of(profile)
    if name == "go1-sim":
        from platforms.go1 import Go1, SimulatedGo1

        sim = stack.enter_context(SimulatedGo1())
        return Go1(*sim.address, 0, local_host="127.0.0.1", limits=limits)
    if name == "go1":
        from platforms.go1 import Go1

        return Go1(**connection, limits=limits)
    from platforms.scout_mini import ScoutMini, SimulatedScoutMini

    if name == "scout-mini-sim":
        channel = f"safety-filter-run-{os.getpid()}-{time.monotonic_ns()}"
        stack.enter_context(SimulatedScoutMini(channel))
        return ScoutMini(channel, "virtual", limits=limits)
    return ScoutMini(**connection, limits=limits)


def run_on_platform(
    scenario: str,
    platform_name: str,
    *,
    seed: int = 0,
    duration: float | None = None,
    people_file: Path | None = None,
    log_path: Path | None = None,
    settle: bool = True,
    connection: dict[str, Any] | None = None,
):
    """Run ``scenario`` through the filter to the platform ``platform_name`` (see the module
    docstring) and return ``(SimResult, PlatformBase)``; the robot is stopped on return.

    ``connection`` holds the real robot's client arguments (``host``, ``port``, ``local_port``
    of :class:`platforms.go1.Go1`; ``channel``, ``interface`` of
    :class:`platforms.scout_mini.ScoutMini`); the simulated robots need none.
    """
    from ..sim import SCENARIOS
    from ..sim.scenarios import make_filter, scenario_simulation

    if platform_name not in PLATFORMS:
        raise InvalidInputError("platform", f"expected one of {', '.join(PLATFORMS)}")
    if scenario not in SCENARIOS:
        raise InvalidInputError("scenario", f"expected one of {', '.join(SCENARIOS)}")
    robot = PLATFORMS[platform_name]
    safety_filter = make_filter(robot, real_time=True)
    with ExitStack() as stack:

        def platform_base(start: RobotState) -> PlatformBase:
            """The robot, through its platform, replaces the simulated base."""
            platform = _platform(
                platform_name, safety_filter.profile, dict(connection or {}), stack
            )
            stack.enter_context(platform)
            return PlatformBase(platform, start)

        simulation = scenario_simulation(
            scenario,
            robot=robot,
            seed=seed,
            duration=duration,
            people_file=people_file,
            log_path=log_path,
            settle=settle,
            safety_filter=safety_filter,
            base_factory=platform_base,
            metadata={"platform": platform_name},
        )
        result = simulation.run()
    return result, simulation.base


def run(args: argparse.Namespace) -> int:
    from .simulate import summary_lines

    if args.people_file is not None and args.scenario != "crowd-replay":
        raise ConfigError("--people-file applies to the crowd-replay scenario only")
    if args.log is not None:
        try:  # before the robot moves: a log that cannot be written stops the run here
            args.log.touch()
        except OSError as err:
            raise ConfigError(f"--log {args.log}: cannot write: {err.strerror or err}") from None
    if args.platform == "go1":
        connection = {"host": args.host, "port": args.port, "local_port": args.local_port}
    elif args.platform == "scout-mini":
        connection = {"channel": args.channel, "interface": args.interface}
    else:
        connection = {}
    result, base = run_on_platform(
        args.scenario,
        args.platform,
        seed=args.seed,
        duration=args.duration,
        people_file=args.people_file,
        log_path=args.log,
        settle=not args.no_settle,
        connection=connection,
    )
    faults = dict(sorted(base.faults.items()))
    fallbacks = result.metrics.fallback_count
    if faults:
        seen = ", ".join(f"{code} ({count} ticks)" for code, count in faults.items())
        print(f"safety-filter run: platform faults: {seen}", file=sys.stderr)
    if base.late_ticks:
        print(
            f"safety-filter run: {base.late_ticks} ticks ran late (missed the control period)",
            file=sys.stderr,
        )
    if fallbacks:
        print(
            f"safety-filter run: the filter fell back to a stop on {fallbacks} ticks",
            file=sys.stderr,
        )
    late_solves = result.metrics.late_count
    if late_solves:
        print(
            f"safety-filter run: the solver overran its wall-clock time_limit on {late_solves}"
            " ticks (a stop each)",
            file=sys.stderr,
        )
    if args.json:
        body = {"platform": args.platform, "platform_faults": faults, "late_ticks": base.late_ticks}
        print(json.dumps({**body, "metrics": result.metrics.to_dict()}, allow_nan=False))
    else:
        for line in summary_lines(result.metrics, result.log, paced=True):
            print(line)
    return 1 if faults or base.late_ticks or fallbacks or late_solves else 0


__all__ = ["PLATFORMS", "PlatformBase", "limits_of", "run_on_platform"]
