"""The cases of a campaign: the analytic grid and the seeded closed-loop sweep, with stable ids.

A case is a kind ("analytic" or "closed_loop"), a robot profile name and a flat mapping of its
parameters (SI units, angles in degrees). Its id is derived from exactly these, so the same case
always has the same id: ``--resume`` skips the ids already in the results file, and a larger
``--cases N`` (or another worker count) extends a campaign without redoing what is done.

Geometry, in both kinds: ``approach_angle_deg`` is the robot's bearing in the person's motion
frame, 0 = the person walks straight at the robot (head-on), 90 = the person crosses the robot's
path, 180 = the person walks away ahead of the robot (the robot overtakes).
"""

from __future__ import annotations

import hashlib
import json
import math
import zlib
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .settings import IsoSettings, Plant

KINDS: tuple[str, ...] = ("analytic", "closed_loop")


@dataclass(frozen=True)
class Case:
    """One case. ``params`` holds plain numbers and strings only (it is written to the CSV)."""

    kind: str
    robot: str
    params: dict[str, Any] = field(hash=False)

    @property
    def id(self) -> str:
        """Stable id: kind, robot and a digest of the parameters, e.g. ``c-go1-3fa2b19c0d``."""
        body = json.dumps({"kind": self.kind, "robot": self.robot, **self.params}, sort_keys=True)
        digest = hashlib.sha1(body.encode("utf-8")).hexdigest()[:10]
        return f"{self.kind[0]}-{self.robot}-{digest}"


@dataclass(frozen=True)
class SweepSettings:
    """Sizes and ranges of the sweep.

    Attributes:
        robot_speeds: analytic grid points from 0 to the robot's top speed.
        human_speeds: analytic grid points from 0 to the declared maximum (the close-range speed
            is added on top).
        approach_angles: analytic grid points from 0 to 180 degrees.
        closed_loop: closed-loop cases per robot profile.
        min_cruise: slowest cruise speed of a closed-loop robot [m/s].
        standing_fraction: share of closed-loop people who stand still.
        max_offset: largest lateral miss distance of a person's path [m].
        max_position_noise: [m]. max_velocity_noise: [m/s]. max_dropout: probability.
        min_reaction_fraction: the sampled real reaction time lies between this fraction of the
            declared one and the declared one.
        stepping_out_fraction: share of closed-loop people hidden until the robot is within the
            filter's budgeted distance (for the geometry of that instant) plus ``appear_extra``
            (see :mod:`.closed_loop`).
        max_appear_extra: largest ``appear_extra`` [m].
    """

    robot_speeds: int = 16
    human_speeds: int = 9
    approach_angles: int = 7
    closed_loop: int = 100
    min_cruise: float = 0.3
    standing_fraction: float = 0.15
    max_offset: float = 0.3
    max_position_noise: float = 0.05
    max_velocity_noise: float = 0.1
    max_dropout: float = 0.2
    min_reaction_fraction: float = 0.5
    stepping_out_fraction: float = 0.5
    max_appear_extra: float = 0.3

    @classmethod
    def quick(cls, closed_loop: int = 6) -> SweepSettings:
        """A small sweep for tests and smoke runs."""
        return cls(robot_speeds=5, human_speeds=3, approach_angles=3, closed_loop=closed_loop)


def _r(value: float) -> float:
    """Round a parameter so that its id does not depend on float noise."""
    return round(float(value), 6)


def analytic_cases(
    robot: str, max_speed: float, iso: IsoSettings, sweep: SweepSettings
) -> list[Case]:
    """The analytic grid: robot speed (0 to ``max_speed`` [m/s]) x human speed (plus the
    close-range speed) x approach angle."""
    robot_speeds = np.linspace(0.0, max_speed, sweep.robot_speeds)
    human_speeds = [*np.linspace(0.0, iso.human_speed_max, sweep.human_speeds)]
    if iso.close_speed > iso.human_speed_max:
        human_speeds.append(iso.close_speed)
    angles = np.linspace(0.0, 180.0, sweep.approach_angles)
    return [
        Case(
            "analytic",
            robot,
            {"robot_speed": _r(c), "human_speed": _r(v), "approach_angle_deg": _r(a)},
        )
        for c in robot_speeds
        for v in human_speeds
        for a in angles
    ]


def closed_loop_case(
    robot: str,
    index: int,
    seed: int,
    max_speed: float,
    plant: Plant,
    iso: IsoSettings,
    sweep: SweepSettings,
) -> Case:
    """Closed-loop case ``index`` of the seeded sweep (independent of how many are drawn).

    ``max_speed`` [m/s] bounds the cruise speed; ``plant.reaction_time`` the reaction time.
    """
    rng = np.random.default_rng([seed, index, zlib.crc32(robot.encode("utf-8"))])
    standing = rng.random() < sweep.standing_fraction
    human_speed = 0.0 if standing else rng.uniform(0.2, iso.human_speed_max)
    params = {
        "index": index,
        "seed": seed,
        "approach_angle_deg": _r(rng.uniform(0.0, 180.0)),
        "side": int(rng.choice((-1, 1))),
        "cruise_speed": _r(rng.uniform(min(sweep.min_cruise, max_speed), max_speed)),
        "human_speed": _r(human_speed),
        "lateral_offset": _r(rng.uniform(-sweep.max_offset, sweep.max_offset)),
        "reaction_time": _r(plant.reaction_time * rng.uniform(sweep.min_reaction_fraction, 1.0)),
        "position_noise": _r(rng.uniform(0.0, sweep.max_position_noise)),
        "velocity_noise": _r(rng.uniform(0.0, sweep.max_velocity_noise)),
        "dropout": _r(rng.uniform(0.0, sweep.max_dropout)),
        "appear_extra": -1.0,
    }
    if rng.random() < sweep.stepping_out_fraction:
        # A person stepping out is detected within the reaction time (which covers the
        # tracker's confirmation of a new person); dropout models losing an existing track.
        params["appear_extra"] = _r(rng.uniform(0.0, sweep.max_appear_extra))
        params["dropout"] = 0.0
    return Case("closed_loop", robot, params)


def closed_loop_cases(
    robot: str, seed: int, max_speed: float, plant: Plant, iso: IsoSettings, sweep: SweepSettings
) -> list[Case]:
    """The first ``sweep.closed_loop`` cases of the seeded sweep for ``robot``."""
    return [
        closed_loop_case(robot, i, seed, max_speed, plant, iso, sweep)
        for i in range(sweep.closed_loop)
    ]


def human_closing_speed(human_speed: float, approach_angle_deg: float) -> float:
    """Component [m/s] of a person's velocity towards a robot at that bearing (never < 0)."""
    return max(human_speed * math.cos(math.radians(approach_angle_deg)), 0.0)


__all__ = [
    "KINDS",
    "Case",
    "SweepSettings",
    "analytic_cases",
    "closed_loop_case",
    "closed_loop_cases",
    "human_closing_speed",
]
