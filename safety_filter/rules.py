"""The range check of a rules dataclass's settings (``EquilibriumRules``, ``FacingRules``)."""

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


__all__ = ["check_ranges"]
