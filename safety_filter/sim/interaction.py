"""The robot's interaction with the engaged person in a run log (docs/filter.md section 11).

From a log's ground truth: when the robot came to rest in front of the engaged person, how far
it travelled after that, how often its motion towards or away from them changed sign, when the
person next moved (a step) and how long the robot took to be back within a tolerance of their
comfortable distance for good. The ``step-closer`` and ``step-back`` scenarios and the
equilibrium tests read these; ``python -m safety_filter.sim.interaction`` prints them for the
step scenarios and for ``approach-standing`` with their tracker noise and no step.

Definitions (SI units):

- *at rest*: speed below :data:`~.metrics.STOP_SPEED`; *arrival*: the first tick, after the robot
  has moved, from which it stays at rest for ``rest`` seconds;
- *reversal*: a sign change of the robot's velocity component towards the engaged person, over
  the ticks where its magnitude exceeds STOP_SPEED (the approach, then a back-off, is one);
- *comfortable distance*: the engaged person's stop distance standing (:func:`comfortable`);
- *restore time*: from the start of the step to the last tick at which the distance is more than
  ``tolerance`` from the comfortable distance, plus one tick (None: still outside at the end).
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..arrival import stop_distance
from ..people import engaged_stop_terms
from ..proxemics.params import ProxemicParams
from ..proxemics.zones import safety_distance_towards
from ..types import Person
from .log import RunLog
from .metrics import STOP_SPEED

#: How close [m] to the comfortable distance counts as re-established.
TOLERANCE = 0.1


@dataclass(frozen=True)
class Interaction:
    """What :func:`interaction` finds in a log (times [s] from the run's start, distances [m]).

    Attributes:
        comfortable: the comfortable distance (of the person where they stand at the end).
        arrival: when the robot came to rest in front of them (None: never).
        arrival_distance: the distance then.
        step: when the person started to move after the arrival (None: they did not).
        settled_distance: the distance at the start of the step.
        restore_time: time from the step's start until back within the tolerance for good.
        reversals: sign changes of the motion towards the person over the whole run.
        reversals_after_step: the same from the step's start.
        travel_after_arrival: path length [m] of the robot from the arrival to the end.
        travel_after_step: path length [m] from the step's start to the end.
        final_distance: the distance at the end.
        fastest_reverse: the largest speed [m/s] away from the person (0: never).
    """

    comfortable: float
    arrival: float | None
    arrival_distance: float | None
    step: float | None
    settled_distance: float | None
    restore_time: float | None
    reversals: int
    reversals_after_step: int
    travel_after_arrival: float
    travel_after_step: float
    final_distance: float
    fastest_reverse: float


def comfortable(person: Person, params: ProxemicParams) -> float:
    """The engaged ``person``'s stop distance standing [m]: the rubber-sheet or zone terms of
    :func:`~safety_filter.people.engaged_stop_terms` (for a robot straight in front of them)
    applied to their safety distance at rest (Eq. 1 at speed 0)."""
    r_min = max(person.radius or 0.0, params.r_p)
    d_rest = float(safety_distance_towards(0.0, 0.0, r_min, params))
    ahead = 0.0 if person.heading is None else person.heading
    front = np.array(person.position) + np.array([math.cos(ahead), math.sin(ahead)])
    offset, factor = engaged_stop_terms(person, front, params)
    return float(stop_distance(offset, factor, d_rest))


def _reversals(values: NDArray[np.float64]) -> int:
    signs = np.sign(values[np.abs(values) > STOP_SPEED])
    return int(np.count_nonzero(signs[1:] != signs[:-1]))


def _path(positions: NDArray[np.float64]) -> float:
    return float(np.sum(np.hypot(*np.diff(positions, axis=0).T))) if len(positions) > 1 else 0.0


def interaction(log: RunLog, *, tolerance: float = TOLERANCE, rest: float = 1.0) -> Interaction:
    """The robot's interaction with the engaged person of ``log`` (see the module docstring)."""
    pid = log.engaged_id()
    if pid is None:
        raise ValueError("the run has no engaged person")
    track = log.people_tracks()[pid]
    if len(track.tick) != len(log.ticks):
        raise ValueError("the engaged person is not in every tick")
    t, position, velocity = log.t, log.robot_position, log.robot_velocity
    offset = track.position - position
    distance = np.hypot(*offset.T)
    towards = np.sum(velocity * offset, axis=1) / np.maximum(distance, 1e-9)
    speed = np.hypot(*velocity.T)
    last = log.ticks[-1]["people"]
    record = next(p for p in last if p["id"] == pid)
    person = Person(pid, (record["x"], record["y"]), heading=record["heading"], engaged=True)
    target = comfortable(person, log.params)

    hold = max(1, round(rest / log.dt))
    moved = np.flatnonzero(speed >= STOP_SPEED)
    arrival = None
    if len(moved):
        at_rest = speed < STOP_SPEED
        for k in range(int(moved[0]), len(t) - hold + 1):
            if at_rest[k : k + hold].all():
                arrival = k
                break
    step = None
    if arrival is not None:
        shifted = np.hypot(*(track.position[arrival:] - track.position[arrival]).T) > 1e-6
        if shifted.any():
            step = arrival + int(np.argmax(shifted)) - 1
    restore = None
    if step is not None:
        outside = np.flatnonzero(np.abs(distance[step:] - target) > tolerance)
        if not len(outside):
            restore = 0.0
        elif step + int(outside[-1]) + 1 < len(t):
            restore = float(t[step + int(outside[-1]) + 1] - t[step])
    return Interaction(
        comfortable=target,
        arrival=None if arrival is None else float(t[arrival]),
        arrival_distance=None if arrival is None else float(distance[arrival]),
        step=None if step is None else float(t[step]),
        settled_distance=None if step is None else float(distance[step]),
        restore_time=restore,
        reversals=_reversals(towards),
        reversals_after_step=0 if step is None else _reversals(towards[step:]),
        travel_after_arrival=0.0 if arrival is None else _path(position[arrival:]),
        travel_after_step=0.0 if step is None else _path(position[step:]),
        final_distance=float(distance[-1]),
        fastest_reverse=float(max(-towards.min(initial=0.0), 0.0)),
    )


def blocked_fraction(
    robot: str, velocity_noise: float, gap: float, *, ticks: int = 2000, seed: int = 0
) -> float:
    """How often tracker velocity noise alone forbids any approach to a standing person.

    The robot (``robot``'s paper settings) rests ``gap`` [m] beyond the comfortable distance of
    an engaged person who stands straight ahead facing it; their tracked position is exact,
    their tracked velocity white noise of ``velocity_noise`` [m/s] per axis (seeded). Returns
    the fraction of ``ticks`` (after 1 s in which the equilibrium rule learns that they stand)
    in which the braking rows allow no approach at all (braking bound 0): Eq. 1 reads the
    noise as the person walking, so their safety distance grows with the perceived speed.
    """
    from .. import Command, RobotState
    from .scenarios import make_filter

    safety_filter = make_filter(robot)
    dt = safety_filter.config.dt
    standing = Person(1, (1.0, 0.0), heading=math.pi, engaged=True)
    distance = comfortable(standing, safety_filter.params) + gap
    rng = np.random.default_rng(seed)
    state = RobotState((0.0, 0.0), 0.0, (0.0, 0.0), 0.0)
    warmup = round(1.0 / dt)
    blocked = 0
    noise = rng.normal(0.0, velocity_noise, (warmup + ticks, 2)).tolist()
    for tick, velocity in enumerate(noise):
        seen = Person(1, (distance, 0.0), tuple(velocity), math.pi, engaged=True)
        result = safety_filter.step(Command.zero(), state, [seen], t=tick * dt)
        (record,) = result.diagnostics["people"]
        if tick >= warmup and record["braking_bound"] <= 0.0:
            blocked += 1
    return blocked / ticks


def _run(name: str, robot: str, seed: int, noise: tuple[float, float], duration: float):
    from .perception import PerceptionSettings, default_latency
    from .scenarios import make_filter, run_scenario

    safety_filter = make_filter(robot)
    settings = PerceptionSettings(
        default_latency(safety_filter.profile.t1, safety_filter.config.dt), *noise
    )
    scenario = "approach-standing" if name == "no-step" else name
    return run_scenario(
        scenario,
        robot=robot,
        seed=seed,
        duration=duration,
        perception=settings,
        settle=False,
        safety_filter=safety_filter,
    )


def main(argv: Sequence[str] | None = None) -> None:
    """Print the interaction of each (robot, scenario, seed) as a table row."""
    from .scenarios import ROBOTS, STEP_NOISE

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", nargs="+", default=list(ROBOTS))
    parser.add_argument("--scenarios", nargs="+", default=["step-closer", "step-back", "no-step"])
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2, 3])
    parser.add_argument("--position-noise", type=float, default=STEP_NOISE[0])
    parser.add_argument("--velocity-noise", type=float, default=STEP_NOISE[1])
    parser.add_argument("--duration", type=float, default=40.0)
    parser.add_argument(
        "--blocked",
        nargs="+",
        type=float,
        metavar="V",
        help="instead of the scenarios: for each velocity noise V [m/s], how often it alone "
        "forbids any approach to a standing person 0.05, 0.10 and 0.20 m beyond their "
        "comfortable distance (blocked_fraction)",
    )
    args = parser.parse_args(argv)
    if args.blocked:
        print("robot | velocity noise m/s | no approach allowed at +0.05 m | +0.10 m | +0.20 m")
        for robot in args.robots:
            for noise in args.blocked:
                shares = [blocked_fraction(robot, noise, gap) for gap in (0.05, 0.10, 0.20)]
                print(" | ".join([robot, f"{noise:.2f}", *[f"{share:.1%}" for share in shares]]))
        return
    noise = (args.position_noise, args.velocity_noise)
    print(
        "robot | scenario | seed | comfortable m | arrival s | at m | step s | restore s | "
        "reversals (after step) | travel after arrival m | end m | e-stops"
    )
    for robot in args.robots:
        for name in args.scenarios:
            for seed in args.seeds:
                result = _run(name, robot, seed, noise, args.duration)
                found = interaction(result.log)
                print(
                    " | ".join(
                        [
                            robot,
                            name,
                            str(seed),
                            f"{found.comfortable:.3f}",
                            _fmt(found.arrival, 2),
                            _fmt(found.arrival_distance, 3),
                            _fmt(found.step, 2),
                            _fmt(found.restore_time, 2),
                            f"{found.reversals} ({found.reversals_after_step})",
                            f"{found.travel_after_arrival:.4f}",
                            f"{found.final_distance:.3f}",
                            str(result.metrics.fallback_count),
                        ]
                    ),
                    flush=True,
                )


def _fmt(value: float | None, digits: int) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


if __name__ == "__main__":
    main()


__all__ = ["TOLERANCE", "Interaction", "blocked_fraction", "comfortable", "interaction", "main"]
