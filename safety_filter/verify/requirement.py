"""What the standards require: the separation [m] a case must keep, term by term.

Every distance here is measured from the robot's leading edge to the person's tracked position
(the filter's own distances run from the sensor origin, ``robot_size`` further back; the callers
add it). The robot's own travel is that of the real robot (:class:`~.settings.Plant`): its
reaction time T_r and its jerk-limited stop (ruckig, exact).

- ISO/TS 15066 (speed and separation monitoring): S_p = S_h + S_r + S_s + C + Z_d + Z_r from
  :func:`safety_filter.iso.iso15066_separation`, with the person's speed as measured in the case.
- ISO 13855 (``S = K T + C``) with T = T_r + T_s(v) the reaction plus stopping time of the robot at
  its speed v. The standard's K is the person's approach speed; here it is the case's human speed
  (docs/model.md section 8: K -> v_rel), capped by the declared maximum (1.6 m/s; 2.0 m/s while
  S <= 0.5 m). With the human speed equal to the standard's K the human part is exactly
  :func:`safety_filter.iso.iso13855_distance`. ISO 13855 positions a safeguard of a stationary
  machine; a mobile robot also travels towards the person, so its reaction travel S_r and
  stopping distance S_s are added (as ISO/TS 15066 does), and the 2024 edition's allowances Z
  as Z_d + Z_r.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from ..exceptions import InvalidInputError
from ..iso import iso15066_separation
from ..stopping import stop_trajectory, stopping_distance
from .settings import IsoSettings, Plant

#: The standards this module knows, as the CLI spells them.
STANDARDS: tuple[str, ...] = ("iso13855", "iso15066")

#: Orthogonal approach of ISO 13855: S floor with K = 2000 mm/s, and with K = 1600 mm/s [m].
_FLOOR_CLOSE = 0.100
_FLOOR_FAR = 0.500


@dataclass(frozen=True)
class Requirement:
    """A required separation [m] (leading edge to person) and the named terms it adds up.

    Attributes:
        total: the required distance [m].
        terms: each named term [m] (and the times [s] it used), for the report.
        applicable: False when the case lies outside what the standard covers (a close-range
            human speed above the declared maximum where the required distance exceeds the close
            range); such a case is reported but neither passes nor fails.
    """

    total: float
    terms: dict[str, float]
    applicable: bool = True


def stop_time(speed: float, plant: Plant, accel: float = 0.0) -> float:
    """Duration [s] of the real robot's jerk-limited stop from ``speed`` [m/s] and ``accel``
    [m/s^2] (negative: already braking) (ruckig)."""
    trajectory = stop_trajectory(max(speed, 0.0), decel=plant.decel, jerk=plant.jerk, accel=accel)
    return float(trajectory.duration)


def stop_distance(speed: float, plant: Plant, accel: float = 0.0) -> float:
    """Travel [m] of the real robot's jerk-limited stop from ``speed`` and ``accel`` (ruckig)."""
    return float(
        stopping_distance(max(speed, 0.0), decel=plant.decel, jerk=plant.jerk, accel=accel)
    )


def iso15066_requirement(
    robot_speed: float,
    human_speed: float,
    plant: Plant,
    iso: IsoSettings,
    *,
    close: bool = False,
    accel: float = 0.0,
) -> Requirement:
    """ISO/TS 15066 S_p [m] for a robot closing at ``robot_speed`` and a person at ``human_speed``.

    Speeds are the components towards each other [m/s]; negative counts as 0. ``close``: the
    person moves faster than the declared maximum, which the standards allow only while the
    required distance is within the close range (else the case is not applicable). ``accel``:
    the robot's acceleration towards the person [m/s^2]; the stop starts from it.
    """
    speed = max(robot_speed, 0.0)
    sep = iso15066_separation(
        robot_speed=speed,
        reaction_time=plant.reaction_time,
        decel=plant.decel,
        jerk=plant.jerk,
        human_speed=max(human_speed, 0.0),
        stopping_time=stop_time(speed, plant, accel),
        intrusion=iso.intrusion_distance(),
        human_uncertainty=iso.human_uncertainty,
        robot_uncertainty=iso.robot_uncertainty,
    )
    if accel != 0.0:
        sep = replace(sep, robot_stopping_distance=stop_distance(speed, plant, accel))
    terms = {
        "S_h": sep.human_travel,
        "S_r": sep.robot_reaction_travel,
        "S_s": sep.robot_stopping_distance,
        "C": sep.intrusion,
        "Z_d": sep.human_uncertainty,
        "Z_r": sep.robot_uncertainty,
        "T_r": sep.reaction_time,
        "T_s": sep.stopping_time,
    }
    return Requirement(sep.total, terms, not close or sep.total <= iso.close_range)


def iso13855_requirement(
    robot_speed: float,
    human_speed: float,
    plant: Plant,
    iso: IsoSettings,
    *,
    close: bool = False,
    accel: float = 0.0,
) -> Requirement:
    """ISO 13855 S = K T + C [m] (K the person's approach speed) plus the robot's own travel.

    ``close`` and ``accel`` as for :func:`iso15066_requirement`; ``close`` also selects the
    orthogonal approach's floor of S (0.1 m with K = 2000 mm/s, else 0.5 m).
    """
    speed = max(robot_speed, 0.0)
    v_h = max(human_speed, 0.0)
    t_s = stop_time(speed, plant, accel)
    big_t = plant.reaction_time + t_s
    c = iso.intrusion_distance()
    s_human = v_h * big_t + c
    if iso.approach == "orthogonal":
        s_human = max(s_human, _FLOOR_CLOSE if close else _FLOOR_FAR)
    s_r = speed * plant.reaction_time
    s_s = stop_distance(speed, plant, accel)
    total = s_human + s_r + s_s + iso.human_uncertainty + iso.robot_uncertainty
    terms = {
        "KT": v_h * big_t,
        "C": c,
        "S": s_human,
        "S_r": s_r,
        "S_s": s_s,
        "Z_d": iso.human_uncertainty,
        "Z_r": iso.robot_uncertainty,
        "T_r": plant.reaction_time,
        "T_s": t_s,
    }
    return Requirement(total, terms, not close or s_human <= iso.close_range)


def requirement(
    robot_speed: float,
    human_speed: float,
    plant: Plant,
    iso: IsoSettings,
    *,
    close: bool = False,
    accel: float = 0.0,
) -> Requirement:
    """The required separation [m] of ``iso.standard`` (see the module docstring)."""
    for name, value in (
        ("robot_speed", robot_speed),
        ("human_speed", human_speed),
        ("accel", accel),
    ):
        if not math.isfinite(value):
            raise InvalidInputError(name, f"must be finite, got {value}")
    if iso.standard == "iso13855":
        return iso13855_requirement(robot_speed, human_speed, plant, iso, close=close, accel=accel)
    return iso15066_requirement(robot_speed, human_speed, plant, iso, close=close, accel=accel)


__all__ = [
    "STANDARDS",
    "Requirement",
    "iso13855_requirement",
    "iso15066_requirement",
    "requirement",
    "stop_distance",
    "stop_time",
]
