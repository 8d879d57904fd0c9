"""Robot platforms: the :class:`~platforms.base.Platform` interface and its robots.

- :mod:`platforms.go1`: Unitree Go1, high-level UDP (HighCmd/HighState), and a simulated Go1.
- :mod:`platforms.scout_mini`: AgileX Scout Mini, CAN protocol V2, and a simulated Scout Mini.

Nothing heavy is imported here: python-can and the Unitree binding load when a robot connects.
"""

from __future__ import annotations

from .base import Fault, Platform, PlatformState, VelocityLimits

__all__ = ["Fault", "Platform", "PlatformState", "VelocityLimits"]
