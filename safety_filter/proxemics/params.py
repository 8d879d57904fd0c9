"""Settings of the golden-ratio dynamic proxemic model (zones and speed field)."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

from ..exceptions import ConfigError

GOLDEN_RATIO: float = (1.0 + math.sqrt(5.0)) / 2.0
"""phi = (1 + sqrt 5) / 2 (the reference implementation rounds it to 1.618)."""

#: robot_size of the paper's experiments: sensor origin to leading edge [m].
PAPER_ROBOT_SIZE: dict[str, float] = {"go1": 0.15, "scout_mini": 0.20}


@dataclass(frozen=True)
class ProxemicParams:
    """Every tunable of the proxemic model, SI units. Defaults are the paper's values.

    Attributes:
        t1: system reaction time [s] (paper 0.15).
        t2: time for the robot to stop [s] (paper 1.0).
        r_p: default radius of the space a body occupies [m] (Hall's intimate zone, 0.45).
        robot_size: sensor origin to the robot's leading edge [m] (Go1 0.15, Scout Mini 0.20).
        f_v: velocity factor in [0, 1] (Eq. 1 and Eq. 5).
        phi: ratio between successive zone boundaries (Eq. 2).
        f_lateral: direction factor abeam of a moving person (zones, docs/model.md section 3).
        f_rear: direction factor behind a moving person.
        sigma_0: initial spread of the speed field [m] (Eq. 5; 1.4 in the experiments).
        amplitude: A of Eq. 3, the robot's maximum speed [m/s] (1.0 in the experiments).
        f_vel_x: across-motion expansion factor (Algorithm 2, 0.2).
        f_vel_y: along-motion expansion factor (Algorithm 2, 1.0).
        heading_speed_threshold: above this speed [m/s] a person's heading is their velocity
            direction; below it their tracked body orientation, else the field is isotropic.
    """

    t1: float = 0.15
    t2: float = 1.0
    r_p: float = 0.45
    robot_size: float = 0.0
    f_v: float = 1.0
    phi: float = GOLDEN_RATIO
    f_lateral: float = 0.2
    f_rear: float = 0.0
    sigma_0: float = 1.4
    amplitude: float = 1.0
    f_vel_x: float = 0.2
    f_vel_y: float = 1.0
    heading_speed_threshold: float = 0.1

    def __post_init__(self) -> None:
        for item in fields(self):
            value = getattr(self, item.name)
            if not isinstance(value, (int, float)) or isinstance(value, bool):
                raise ConfigError(f"ProxemicParams.{item.name}: expected a number, got {value!r}")
            if not math.isfinite(value) or value < 0:
                raise ConfigError(f"ProxemicParams.{item.name}: must be finite and >= 0")
        for name in ("f_v", "f_lateral", "f_rear", "f_vel_x", "f_vel_y"):
            if getattr(self, name) > 1.0:
                raise ConfigError(f"ProxemicParams.{name}: must lie in [0, 1]")
        if self.phi <= 1.0:
            raise ConfigError("ProxemicParams.phi: must be > 1")
        if self.sigma_0 <= 0.0:
            raise ConfigError("ProxemicParams.sigma_0: must be > 0")

    @classmethod
    def paper(cls, robot: str = "scout_mini") -> ProxemicParams:
        """The experiment settings of the paper for ``robot`` ("go1" or "scout_mini")."""
        if robot not in PAPER_ROBOT_SIZE:
            raise ConfigError(
                f"unknown robot {robot!r}; expected one of {sorted(PAPER_ROBOT_SIZE)}"
            )
        return cls(robot_size=PAPER_ROBOT_SIZE[robot])

    def with_(self, **changes: float) -> ProxemicParams:
        """A copy with ``changes`` applied (unknown names raise ConfigError)."""
        known = {item.name for item in fields(self)}
        unknown = set(changes) - known
        if unknown:
            raise ConfigError(f"unknown ProxemicParams settings: {sorted(unknown)}")
        return replace(self, **changes)
