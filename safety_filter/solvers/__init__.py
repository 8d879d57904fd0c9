"""QP backends, one a module, each optional; selected by name.

Names: ``"daqp"`` (native, persistent workspace), ``"osqp"`` (native, set up once, update + warm
start), ``"qpsolvers:<solver>"`` (any solver qpsolvers has installed, cold) and
``"casadi:<plugin>"`` (casadi's conic interface with daqp, osqp or qpoases).

The interface every backend implements (:class:`~.base.Backend`)::

    backend = make_backend("daqp", time_limit=0.02)   # [s] per solve; TIME_LIMIT beyond it
    backend.setup(problem)                            # once, for problems of this shape
    result = backend.solve(problem, warm_start=None)  # each tick -> SolveResult
    result.x, result.status (SolveStatus), result.iterations, result.solve_time [s],
    result.setup_time [s], result.solver, result.raw_status, result.extras

``solve`` sets itself up on first use or when the shape changes. A backend whose package is
missing raises :class:`~safety_filter.exceptions.MissingDependencyError` naming the extra.
"""

from __future__ import annotations

from collections.abc import Callable

from ..exceptions import ConfigError, MissingDependencyError
from .base import Backend, SolveResult, SolveStatus

#: Accuracy of each backend on the filter's QPs: largest |u_0 - reference| (a dense
#: active-set answer) the tests accept [m/s, rad/s]. One place for every backend; a name not
#: listed gets DEFAULT_TOLERANCE. First-order (ADMM) and interior-point solvers are looser.
TOLERANCES: dict[str, float] = {
    "daqp": 1e-6,
    "osqp": 1e-4,
    "qpsolvers:daqp": 1e-6,
    "qpsolvers:quadprog": 1e-6,
    "qpsolvers:clarabel": 1e-5,
    "qpsolvers:piqp": 1e-5,
    "qpsolvers:proxqp": 1e-4,
    "qpsolvers:osqp": 1e-3,
    "casadi:daqp": 1e-6,
    "casadi:qpoases": 1e-6,
    "casadi:osqp": 1e-3,
}
DEFAULT_TOLERANCE = 1e-4

_FACTORIES: dict[str, Callable[..., Backend]] = {}
_MISSING: dict[str, str] = {}

try:
    from .daqp_ import DaqpBackend, daqp

    if daqp is None:
        raise ImportError("daqp")
    _FACTORIES["daqp"] = DaqpBackend
except ImportError:  # pragma: no cover - depends on the installation
    _MISSING["daqp"] = "daqp"

try:
    from .osqp_ import OsqpBackend, osqp

    if osqp is None:
        raise ImportError("osqp")
    _FACTORIES["osqp"] = OsqpBackend
except ImportError:  # pragma: no cover
    _MISSING["osqp"] = "osqp"

try:
    from .qpsolvers_ import QpsolversBackend, qpsolvers

    if qpsolvers is None:
        raise ImportError("qpsolvers")
    for _name in qpsolvers.available_solvers:
        _FACTORIES[f"qpsolvers:{_name}"] = lambda _s=_name, **kw: QpsolversBackend(_s, **kw)
except ImportError:  # pragma: no cover
    _MISSING["qpsolvers:*"] = "qpsolvers"

try:
    from .casadi_ import PLUGINS, CasadiBackend, casadi

    if casadi is None:
        raise ImportError("casadi")
    for _plugin in PLUGINS:
        if casadi.has_conic(_plugin):
            _FACTORIES[f"casadi:{_plugin}"] = lambda _p=_plugin, **kw: CasadiBackend(_p, **kw)
except ImportError:  # pragma: no cover
    _MISSING["casadi:*"] = "casadi"


def available_solvers() -> list[str]:
    """Names of the backends usable on this installation."""
    return sorted(_FACTORIES)


def make_backend(name: str, **settings) -> Backend:
    """A new backend by name (``settings``: time_limit [s], max_iterations)."""
    if name in _FACTORIES:
        backend = _FACTORIES[name](**settings)
        backend.tolerance = TOLERANCES.get(name, DEFAULT_TOLERANCE)
        return backend
    family = name.split(":")[0]
    for key, package in _MISSING.items():
        if key == name or key == f"{family}:*":
            raise MissingDependencyError(package, "solvers", f"the {name} backend")
    if family == "qpsolvers":
        raise MissingDependencyError(name.split(":", 1)[-1], "solvers", f"the {name} backend")
    raise ConfigError(f"unknown solver {name!r}; available: {', '.join(available_solvers())}")


__all__ = [
    "DEFAULT_TOLERANCE",
    "TOLERANCES",
    "Backend",
    "SolveResult",
    "SolveStatus",
    "available_solvers",
    "make_backend",
]
