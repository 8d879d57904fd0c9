"""safety_filter: a convex-optimisation proxemic safety filter for mobile robots around people.

Light names (types, exceptions, proxemics) import eagerly; the filter and its solver stack
(casadi, OSQP, ruckig) load on first use of :class:`SafetyFilter` or :class:`FilterConfig`.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

from .exceptions import (
    ConfigError,
    InvalidInputError,
    MissingDependencyError,
    SafetyFilterError,
    SolverError,
)
from .types import Command, Person, RobotState

__version__ = "0.1.0"

# name -> module that defines it, imported on first access (PEP 562).
_LAZY = {
    "SafetyFilter": ".filter",
    "FilterResult": ".filter",
    "FilterConfig": ".config",
    "RobotProfile": ".config",
    "GroupRules": ".groups",
    "AttentionRules": ".proxemics.attention",
    "EquilibriumRules": ".arrival",
    "FacingRules": ".facing",
    "HabituationRules": ".habituation",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(import_module(_LAZY[name], __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "AttentionRules",
    "Command",
    "ConfigError",
    "EquilibriumRules",
    "FacingRules",
    "FilterConfig",
    "FilterResult",
    "GroupRules",
    "HabituationRules",
    "InvalidInputError",
    "MissingDependencyError",
    "Person",
    "RobotProfile",
    "RobotState",
    "SafetyFilter",
    "SafetyFilterError",
    "SolverError",
    "__version__",
]
