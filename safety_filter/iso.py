"""Separation distances from the safety standards (docs/model.md section 8). Inputs, outputs in SI.

ISO 13855 (positioning of safeguards):  S = K T + C, evaluated in [mm] as the standard writes it.

- Orthogonal approach, detection capability d <= 40 mm: C = 8 (d - 14) mm (not below 0); first
  K = 2000 mm/s with S not below 100 mm; if that S exceeds 500 mm, recompute with K = 1600 mm/s and
  S not below 500 mm. For 40 mm < d <= 70 mm (body, not hand, detection) K = 1600 mm/s and
  C = 850 mm.
- Parallel approach (area scanners on mobile robots): K = 1600 mm/s, C = 1200 - 0.4 H mm, not below
  850 mm, with H the height of the detection plane, 0 <= H <= 1000 mm. (The 2024 edition writes the
  same sum as K T + D_DS + Z.)

ISO/TS 15066 speed and separation monitoring:  S_p = S_h + S_r + S_s + C + Z_d + Z_r, with S_h the
human's travel during the robot's reaction and stopping times, S_r the robot's travel during its
reaction time, S_s its stopping distance (jerk- and deceleration-limited, exact from ruckig), C the
intrusion distance and Z_d, Z_r the position uncertainties of the human (sensor) and the robot.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from .exceptions import InvalidInputError
from .stopping import stop_trajectory, stopping_distance

#: Human walking speed of ISO 13855 / ISO/TS 15066 when not measured [m/s].
HUMAN_SPEED_DEFAULT = 1.6


def _nonnegative(name: str, value: float) -> float:
    number = float(value)
    if not (math.isfinite(number) and number >= 0.0):
        raise InvalidInputError(name, f"must be finite and >= 0, got {value}")
    return number


def _one_approach(detection_capability: float | None, height: float | None) -> None:
    if (detection_capability is None) == (height is None):
        raise InvalidInputError(
            "detection_capability,height",
            "give exactly one: detection_capability [m] (orthogonal approach) or height [m] of "
            "the detection plane (parallel approach)",
        )


def intrusion_distance(
    *, detection_capability: float | None = None, height: float | None = None
) -> float:
    """ISO 13855 intrusion distance C [m] for an orthogonal or a parallel approach.

    Args:
        detection_capability: d of an orthogonal protective field [m], 0 < d <= 0.070.
        height: H of a parallel detection plane above the floor [m], 0 <= H <= 1.0.
    Exactly one of the two.
    """
    _one_approach(detection_capability, height)
    if detection_capability is not None:
        d_mm = _nonnegative("detection_capability", detection_capability) * 1000.0
        if d_mm <= 0.0 or d_mm > 70.0:
            raise InvalidInputError(
                "detection_capability", f"ISO 13855 covers 0 < d <= 0.070 m, got {d_mm / 1000} m"
            )
        return (850.0 if d_mm > 40.0 else max(8.0 * (d_mm - 14.0), 0.0)) / 1000.0
    h_mm = _nonnegative("height", height) * 1000.0  # type: ignore[arg-type]
    if h_mm > 1000.0:
        raise InvalidInputError("height", f"ISO 13855 allows H <= 1.0 m, got {h_mm / 1000} m")
    return max(1200.0 - 0.4 * h_mm, 850.0) / 1000.0


def iso13855_distance(
    T: float, *, detection_capability: float | None = None, height: float | None = None
) -> float:
    """ISO 13855 minimum distance S [m] = K T + C, with the standard's K rule and minimums.

    Args:
        T: overall stopping performance [s] (detection/response plus stopping time, t1 + t2).
        detection_capability: d [m] for an orthogonal approach (e.g. 0.03 for a 30 mm curtain).
        height: height H [m] of the detection plane for a parallel approach (area scanner).
    Exactly one of ``detection_capability`` and ``height``.
    """
    t = _nonnegative("T", T)
    c_mm = intrusion_distance(detection_capability=detection_capability, height=height) * 1000.0
    body_detection = detection_capability is not None and detection_capability > 0.040
    if height is not None or body_detection:
        return (1600.0 * t + c_mm) / 1000.0
    s_mm = max(2000.0 * t + c_mm, 100.0)
    if s_mm > 500.0:
        s_mm = max(1600.0 * t + c_mm, 500.0)
    return s_mm / 1000.0


@dataclass(frozen=True)
class SeparationDistance:
    """ISO/TS 15066 protective separation distance and its terms, all in [m] (times in [s]).

    Attributes:
        human_travel: S_h = human_speed * (reaction_time + stopping_time).
        robot_reaction_travel: S_r = robot_speed * reaction_time.
        robot_stopping_distance: S_s, the jerk-limited braking distance.
        intrusion: C. human_uncertainty: Z_d. robot_uncertainty: Z_r.
        human_speed [m/s], robot_speed [m/s], reaction_time T_r [s], stopping_time T_s [s]: the
            inputs the terms were computed from.
    """

    human_travel: float
    robot_reaction_travel: float
    robot_stopping_distance: float
    intrusion: float
    human_uncertainty: float
    robot_uncertainty: float
    human_speed: float
    robot_speed: float
    reaction_time: float
    stopping_time: float

    @property
    def total(self) -> float:
        """S_p = S_h + S_r + S_s + C + Z_d + Z_r [m]."""
        return (
            self.human_travel
            + self.robot_reaction_travel
            + self.robot_stopping_distance
            + self.intrusion
            + self.human_uncertainty
            + self.robot_uncertainty
        )

    def as_dict(self) -> dict[str, float]:
        """Every term and input, plus ``total`` (for printing or JSON)."""
        return {**asdict(self), "total": self.total}


def iso15066_separation(
    *,
    robot_speed: float,
    reaction_time: float,
    decel: float,
    jerk: float,
    human_speed: float = HUMAN_SPEED_DEFAULT,
    stopping_time: float | None = None,
    intrusion: float = 0.0,
    human_uncertainty: float = 0.0,
    robot_uncertainty: float = 0.0,
) -> SeparationDistance:
    """ISO/TS 15066 speed-and-separation distance S_p [m], term by term.

    Args:
        robot_speed: robot speed towards the person [m/s]; moving away counts as 0 (conservative).
        reaction_time: T_r, from detection to the start of braking [s].
        decel: braking deceleration limit [m/s^2]. jerk: jerk limit [m/s^3].
        human_speed: [m/s], 1.6 when not measured.
        stopping_time: T_s [s]; by default the duration of ruckig's time-optimal stop.
        intrusion: C [m] (see :func:`intrusion_distance`).
        human_uncertainty: Z_d [m]. robot_uncertainty: Z_r [m].
    """
    speed = float(robot_speed)
    if not math.isfinite(speed):
        raise InvalidInputError("robot_speed", f"must be finite, got {robot_speed}")
    speed = max(speed, 0.0)
    t_r = _nonnegative("reaction_time", reaction_time)
    v_h = _nonnegative("human_speed", human_speed)
    braking = stop_trajectory(speed, decel=decel, jerk=jerk)
    t_s = (
        braking.duration if stopping_time is None else _nonnegative("stopping_time", stopping_time)
    )
    return SeparationDistance(
        human_travel=v_h * (t_r + t_s),
        robot_reaction_travel=speed * t_r,
        robot_stopping_distance=stopping_distance(speed, decel=decel, jerk=jerk),
        intrusion=_nonnegative("intrusion", intrusion),
        human_uncertainty=_nonnegative("human_uncertainty", human_uncertainty),
        robot_uncertainty=_nonnegative("robot_uncertainty", robot_uncertainty),
        human_speed=v_h,
        robot_speed=speed,
        reaction_time=t_r,
        stopping_time=t_s,
    )


__all__ = [
    "HUMAN_SPEED_DEFAULT",
    "SeparationDistance",
    "intrusion_distance",
    "iso13855_distance",
    "iso15066_separation",
]
