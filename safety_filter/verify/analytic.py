"""The analytic check: the distance the filter budgets against the distance the standard requires.

For a robot closing head-on at speed c [m/s] on a person walking at v [m/s] whose motion makes
the angle ``approach_angle_deg`` with the line to the robot (0: straight at it), the filter keeps
the robot, at every tick, at least

    budget = d_safety(v, alpha) + footprint allowance + braking bound(c)

from the person (sensor origin to centroid): the braking row (FILTER.md) lets the robot close at
c only while its reaction travel and jerk-limited stop, bounded by
``stopping_distance_bound(c, t1, a_b, j_b)``, fit in the margin beyond the required distance
(d_safety of Eq. 1 with the direction factor, plus the footprint beyond ``robot_size``). All of
these are the filter's own numbers, from its configuration. The requirement is the standard's
(:mod:`.requirement`) for the real robot (:class:`~.settings.Plant`) with the person's closing
speed ``v cos(alpha)``, plus the real ``robot_size``. Margin = budget - requirement; negative is
a violation.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..config import FilterConfig
from ..proxemics import directional_safety_distance
from ..qp import MAX_BRAKING_ROTATION, footprint_extent
from ..stopping import rotation_during_stop, stopping_distance_bound
from .cases import Case, human_closing_speed
from .requirement import requirement
from .settings import IsoSettings, Plant


def footprint_allowance(config: FilterConfig) -> float:
    """How far the footprint reaches beyond ``robot_size`` towards a person straight ahead [m].

    The filter adds this to every person's required distance (``qp.prepare_tick``), with the
    heading change its braking rows allow for while stopping (the robot driving straight, so its
    yaw-rate bound is the profile's ``near_yaw_rate``).
    """
    profile = config.profile
    yaw = profile.nu - 1
    rotation = rotation_during_stop(
        profile.near_yaw_rate,
        decel=profile.emergency_deceleration[yaw],
        jerk=profile.emergency_jerk[yaw],
        reaction_time=profile.t1,
    )
    rotation = min(rotation, MAX_BRAKING_ROTATION)
    extent = float(footprint_extent(profile, np.zeros(1), rotation)[0])
    return max(extent - config.proxemics.robot_size, 0.0)


def filter_budget(
    config: FilterConfig, robot_speed: float, human_speed: float, approach_angle_deg: float
) -> dict[str, float]:
    """The filter's budgeted distance [m] (sensor origin to centroid) and its parts."""
    profile = config.profile
    alpha = math.radians(approach_angle_deg)
    d_safety = float(directional_safety_distance(human_speed, alpha, config.proxemics))
    footprint = footprint_allowance(config)
    braking = float(
        stopping_distance_bound(
            max(robot_speed, 0.0),
            decel=profile.brake_deceleration,
            jerk=profile.brake_jerk,
            reaction_time=profile.t1,
        )
    )
    return {
        "d_safety": d_safety,
        "footprint": footprint,
        "braking": braking,
        "total": d_safety + footprint + braking,
    }


def evaluate_analytic(
    case: Case, config: FilterConfig, plant: Plant, iso: IsoSettings
) -> dict[str, Any]:
    """One analytic case as a results row (see :data:`~.store.COLUMNS`)."""
    p = case.params
    closing = human_closing_speed(p["human_speed"], p["approach_angle_deg"])
    close = p["human_speed"] > iso.human_speed_max + 1e-12
    budget = filter_budget(config, p["robot_speed"], p["human_speed"], p["approach_angle_deg"])
    need = requirement(p["robot_speed"], closing, plant, iso, close=close)
    required = need.total + plant.robot_size
    margin = budget["total"] - required
    terms = {f"budget.{k}": round(v, 6) for k, v in budget.items()}
    terms |= {f"iso.{k}": round(v, 6) for k, v in need.terms.items()}
    terms["iso.robot_size"] = plant.robot_size
    return {
        **p,
        "human_closing_speed": closing,
        "budget": budget["total"],
        "required": required,
        "margin": margin,
        "applicable": need.applicable,
        "passed": (margin >= 0.0) if need.applicable else True,
        "terms": terms,
    }


__all__ = ["evaluate_analytic", "filter_budget", "footprint_allowance"]
