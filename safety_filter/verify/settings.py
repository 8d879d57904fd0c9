"""Settings of a verification campaign: the declared ISO terms and the real robot (SI units).

The filter's own assumptions come from its :class:`~safety_filter.config.FilterConfig`; what the
standards require and how the real robot behaves are declared separately here, so that a filter
configured with wrong numbers (a stopping time shorter than the brakes allow, no reaction time)
is judged against the robot as it is. In a TOML configuration file these live in a ``[verify]``
table (keys of :class:`IsoSettings`) with a ``[verify.plant]`` sub-table (keys of
:class:`Plant`), beside the filter's own settings.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

from ..exceptions import ConfigError
from ..iso import intrusion_distance

APPROACHES: tuple[str, ...] = ("tracker", "parallel", "orthogonal")

#: Intrusion distance C [m] of a 3-D person tracker that measures the body centroid: the
#: paper's Eq. 1 maps ISO 13855's C to the body radius r_p = 0.45 m (docs/model.md section 8).
TRACKER_INTRUSION: float = 0.45


def _check_nonnegative(owner: str, obj: Any, names: tuple[str, ...]) -> None:
    for name in names:
        value = getattr(obj, name)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{owner}.{name}: expected a number, got {value!r}")
        if not (math.isfinite(value) and value >= 0):
            raise ConfigError(f"{owner}.{name}: must be finite and >= 0, got {value}")


def _from_mapping(cls: type, owner: str, values: dict[str, Any], base: Any) -> Any:
    known = {item.name for item in fields(cls)}
    unknown = sorted(set(values) - known)
    if unknown:
        raise ConfigError(f"unknown {owner} settings: {unknown}; known: {sorted(known)}")
    return replace(base, **values)


@dataclass(frozen=True)
class IsoSettings:
    """What the standard requires, as declared for the deployment.

    Attributes:
        standard: "iso13855" or "iso15066".
        approach: how people are detected. "tracker" (default): a 3-D person tracker measuring
            the body centroid, C = :data:`TRACKER_INTRUSION` (the paper's reading); ISO 13855's
            "parallel" (a detection plane parallel to the floor, e.g. a leg-height area
            scanner: C = 1200 - 0.4 H mm, at least 850 mm, which the paper's r_p = 0.45 m does
            not cover - raise r_p to C to deploy with one) or "orthogonal" (a protective field
            with detection capability d).
        detection_height: H of a parallel detection plane above the floor [m] (0..1). 1.0
            gives the least intrusion distance ISO 13855 allows for a parallel approach,
            C = 850 mm.
        detection_capability: d of an orthogonal protective field [m] (0..0.070): C = 8 (d - 14)
            mm up to 40 mm (hand detection), 850 mm above (body detection).
        intrusion: ISO/TS 15066 intrusion distance C [m], measured from the person's tracked
            position (how far a body part may reach beyond it); None takes the C of the
            declared approach (ISO/TS 15066 refers to ISO 13855 for it).
        human_uncertainty: Z_d, position uncertainty of the person (sensor) [m].
        robot_uncertainty: Z_r, position uncertainty of the robot [m].
        human_speed_max: declared largest human speed [m/s] (ISO walking speed 1.6).
        close_speed: human speed [m/s] that applies while the required distance is within
            ``close_range`` (ISO 13855: 2.0).
        close_range: [m] (ISO 13855: 0.5).
    """

    standard: str = "iso15066"
    approach: str = "tracker"
    detection_height: float = 1.0
    detection_capability: float = 0.07
    intrusion: float | None = None
    human_uncertainty: float = 0.0
    robot_uncertainty: float = 0.0
    human_speed_max: float = 1.6
    close_speed: float = 2.0
    close_range: float = 0.5

    def __post_init__(self) -> None:
        if self.standard not in ("iso13855", "iso15066"):
            raise ConfigError(
                f"verify.standard: expected iso13855 or iso15066, got {self.standard!r}"
            )
        if self.approach not in APPROACHES:
            raise ConfigError(
                f"verify.approach: expected one of {APPROACHES}, got {self.approach!r}"
            )
        names = (
            "detection_height",
            "detection_capability",
            "human_uncertainty",
            "robot_uncertainty",
            "human_speed_max",
            "close_speed",
            "close_range",
        )
        _check_nonnegative("verify", self, names)
        if self.intrusion is not None:
            _check_nonnegative("verify", self, ("intrusion",))
        if self.close_speed < self.human_speed_max:
            raise ConfigError("verify.close_speed: must be >= human_speed_max")
        try:  # both sensor descriptions are checked, whichever approach is declared
            intrusion_distance(height=self.detection_height)
            intrusion_distance(detection_capability=self.detection_capability)
        except ValueError as err:
            raise ConfigError(f"verify: {err}") from err

    def intrusion_distance(self) -> float:
        """C [m]: the declared value, else the declared approach's (see the class docstring)."""
        if self.intrusion is not None:
            return float(self.intrusion)
        if self.approach == "tracker":
            return TRACKER_INTRUSION
        if self.approach == "parallel":
            return intrusion_distance(height=self.detection_height)
        return intrusion_distance(detection_capability=self.detection_capability)

    def with_(self, **changes: Any) -> IsoSettings:
        """A copy with ``changes`` applied (unknown names raise ConfigError)."""
        return _from_mapping(IsoSettings, "verify", changes, self)

    def as_dict(self) -> dict[str, Any]:
        """Plain values, plus the intrusion distance C in use [m]."""
        return {**asdict(self), "intrusion_in_use": self.intrusion_distance()}


@dataclass(frozen=True)
class Plant:
    """The real robot the verification judges, whatever the filter assumes.

    Attributes:
        reaction_time: T_r, from a person's movement to the start of braking [s] (detection,
            tracking, the control period and actuation).
        decel: braking deceleration the robot achieves [m/s^2].
        jerk: jerk limit of its braking [m/s^3].
        robot_size: sensor origin to leading edge [m].
    """

    reaction_time: float
    decel: float
    jerk: float
    robot_size: float

    def __post_init__(self) -> None:
        _check_nonnegative("verify.plant", self, tuple(f.name for f in fields(self)))
        for name in ("decel", "jerk"):
            if getattr(self, name) <= 0:
                raise ConfigError(f"verify.plant.{name}: must be > 0")

    def with_(self, **changes: Any) -> Plant:
        """A copy with ``changes`` applied (unknown names raise ConfigError)."""
        return _from_mapping(Plant, "verify.plant", changes, self)

    def as_dict(self) -> dict[str, float]:
        """Plain values."""
        return asdict(self)


__all__ = ["APPROACHES", "IsoSettings", "Plant"]
