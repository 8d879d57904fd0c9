"""The QP's constraint parts, one concept a module; each writes a fixed block of rows of G x <= h.

- :mod:`.separation` (hard) half-planes per person and step;
- :mod:`.braking` (hard) the exact braking rows on the command sent now;
- :mod:`.speed_cap` (soft) the Gaussian speed-limit field as a polygon, with slacks;
- :mod:`.comfort` (soft) keep out of the near-social zone, with slacks;
- :mod:`.limits` velocity bounds, plan accelerations, u_0's bounds near people.
"""

from .base import FILLER, ConstraintPart, Layout, TickData
from .braking import Braking, braking_bound
from .comfort import Comfort
from .limits import Acceleration, SpeedBound, fill_bounds, static_bounds
from .separation import Separation
from .speed_cap import SpeedCap

__all__ = [
    "FILLER",
    "Acceleration",
    "Braking",
    "Comfort",
    "ConstraintPart",
    "Layout",
    "Separation",
    "SpeedBound",
    "SpeedCap",
    "TickData",
    "braking_bound",
    "fill_bounds",
    "static_bounds",
]
