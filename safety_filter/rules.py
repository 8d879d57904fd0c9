"""What the stateful rules share: the range check of their settings (``EquilibriumRules``,
``FacingRules``) and their clock (:class:`TickClock`: the equilibrium and facing rules and the
group memory)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import fields

from .exceptions import ConfigError


def check_ranges(
    rules: object, bounds: Mapping[str, tuple[float, float]], positive: Sequence[str] = ()
) -> None:
    """Raise :class:`~.exceptions.ConfigError` naming the field unless every field of the
    dataclass ``rules`` is a number (not a bool) within its closed ``bounds`` and those named in
    ``positive`` are above 0."""
    kind = type(rules).__name__
    for item in fields(rules):  # type: ignore[arg-type]
        value = getattr(rules, item.name)
        low, high = bounds[item.name]
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{kind}.{item.name}: expected a number, got {value!r}")
        if not (math.isfinite(value) and low <= value <= high):
            raise ConfigError(
                f"{kind}.{item.name}: expected a value in [{low:g}, {high:g}], got {value}"
            )
    for name in positive:
        if getattr(rules, name) <= 0.0:
            raise ConfigError(f"{kind}.{name}: must be > 0")


class TickClock:
    """The time [s] of each tick a rule sees: the tick's own time ``t``, or for a tick without
    one a control period ``dt`` [s] after the last (the first at 0); never the wall clock."""

    def __init__(self, dt: float) -> None:
        self.dt = float(dt)
        self.last: float | None = None  # the last tick's time (None: no tick yet)

    def reset(self) -> None:
        """No tick yet."""
        self.last = None

    def advance(self, t: float | None) -> float:
        """The time of this tick: ``t``, or one period after the last."""
        if t is not None:
            now = float(t)
        else:
            now = 0.0 if self.last is None else self.last + self.dt
        self.last = now
        return now


__all__ = ["TickClock", "check_ranges"]
