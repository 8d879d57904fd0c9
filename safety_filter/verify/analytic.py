"""The analytic check: the distance the filter budgets against the distance the standard requires.

For a robot closing head-on at speed c [m/s] on a person walking at v [m/s] whose motion makes
the angle ``approach_angle_deg`` with the line to the robot (0: straight at it), the filter keeps
the robot, at every tick, at least

    budget = required(v, alpha) + braking bound(c)

from the person (sensor origin to centroid): the braking row (docs/filter.md section 3) lets the
robot close at c only while its reaction travel and jerk-limited stop, bounded by
``stopping_distance_bound(c, t1, a_b, j_b)``, fit in the margin beyond the filter's required
distance (d_safety of Eq. 1 with the direction factor, plus the footprint beyond
``robot_size``), which is read from the real filter's diagnostics. All of these are the filter's
own numbers, from its configuration. The requirement is the standard's
(:mod:`.requirement`) for the real robot (:class:`~.settings.Plant`) with the person's closing
speed ``v cos(alpha)``, plus the real ``robot_size``. Margin = budget - requirement; negative is
a violation.
"""

from __future__ import annotations

import math
from dataclasses import replace
from functools import lru_cache
from typing import Any

from ..config import FilterConfig
from ..exceptions import SolverError
from ..stopping import stopping_distance_bound
from ..types import Command, Person, RobotState
from .cases import Case, human_closing_speed
from .requirement import requirement
from .settings import IsoSettings, Plant

#: Where the probe person stands [m]: inside every public zone, so the filter considers them.
_PROBE_DISTANCE = 2.0


@lru_cache(maxsize=8)
def _probe_filter(config: FilterConfig):
    from ..filter import SafetyFilter

    return SafetyFilter(replace(config, time_limit=None))  # deterministic: no wall clock


@lru_cache(maxsize=4096)
def required_distance(config: FilterConfig, human_speed: float, approach_angle_deg: float) -> float:
    """The distance [m] the filter itself requires from a person (its d_safety with the
    direction factor plus the footprint beyond ``robot_size``), read from one real
    ``SafetyFilter.step``: the person stands straight ahead of the robot, walking at
    ``human_speed`` [m/s] with the robot at ``approach_angle_deg`` in their motion frame."""
    psi = math.pi - math.radians(approach_angle_deg)
    person = Person(
        "probe", (_PROBE_DISTANCE, 0.0), (human_speed * math.cos(psi), human_speed * math.sin(psi))
    )
    safety_filter = _probe_filter(config)
    safety_filter.reset()
    result = safety_filter.step(nominal=Command(0.0), robot=RobotState(), people=[person], t=0.0)
    entries = result.diagnostics.get("people") or []
    if not entries:
        raise SolverError(
            f"the filter did not consider the probe person: {result.reason or result.status}"
        )
    return float(entries[0]["required"])


def filter_budget(
    config: FilterConfig, robot_speed: float, human_speed: float, approach_angle_deg: float
) -> dict[str, float]:
    """The filter's budgeted distance [m] (sensor origin to centroid) and its parts: the
    filter's own required distance (:func:`required_distance`) plus the head-on braking bound
    its braking row enforces (``stopping_distance_bound`` with t1 and the emergency limits)."""
    profile = config.profile
    required = required_distance(config, float(human_speed), float(approach_angle_deg))
    braking = float(
        stopping_distance_bound(
            max(robot_speed, 0.0),
            decel=profile.brake_deceleration,
            jerk=profile.brake_jerk,
            reaction_time=profile.t1,
        )
    )
    return {"required": required, "braking": braking, "total": required + braking}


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


__all__ = ["evaluate_analytic", "filter_budget", "required_distance"]
