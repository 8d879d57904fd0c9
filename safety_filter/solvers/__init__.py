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

``solve`` sets itself up on first use or when the shape changes. daqp, osqp, qpsolvers and casadi
are dependencies of safety-filter; a qpsolvers solver of the ``solvers`` extra that is missing
raises :class:`~safety_filter.exceptions.MissingDependencyError` naming the extra, a backend
whose package cannot be imported (a broken installation) one that says to reinstall it, and an
unknown name :class:`~safety_filter.exceptions.ConfigError` listing the available ones.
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

#: qpsolvers solvers that the ``solvers`` extra installs.
EXTRA_SOLVERS: tuple[str, ...] = ("clarabel", "quadprog", "piqp", "proxqp")

_FACTORIES: dict[str, Callable[..., Backend]] = {}
#: Backend families whose package could not be imported, with the import error.
_BROKEN: dict[str, str] = {}

try:
    from .daqp_ import DaqpBackend
except ImportError as _err:  # pragma: no cover - a broken installation
    _BROKEN["daqp"] = str(_err)
else:
    _FACTORIES["daqp"] = DaqpBackend

try:
    from .osqp_ import OsqpBackend
except ImportError as _err:  # pragma: no cover
    _BROKEN["osqp"] = str(_err)
else:
    _FACTORIES["osqp"] = OsqpBackend

try:
    from .qpsolvers_ import QpsolversBackend, qpsolvers
except ImportError as _err:  # pragma: no cover
    _BROKEN["qpsolvers"] = str(_err)
else:
    for _name in qpsolvers.available_solvers:
        _FACTORIES[f"qpsolvers:{_name}"] = lambda _s=_name, **kw: QpsolversBackend(_s, **kw)

try:
    from .casadi_ import PLUGINS, CasadiBackend, casadi
except ImportError as _err:  # pragma: no cover
    _BROKEN["casadi"] = str(_err)
else:
    for _plugin in PLUGINS:
        if casadi.has_conic(_plugin):
            _FACTORIES[f"casadi:{_plugin}"] = lambda _p=_plugin, **kw: CasadiBackend(_p, **kw)


def available_solvers() -> list[str]:
    """Names of the backends usable on this installation."""
    return sorted(_FACTORIES)


def make_backend(name: str, **settings) -> Backend:
    """A new backend by name (``settings``: time_limit [s], max_iterations)."""
    if name in _FACTORIES:
        backend = _FACTORIES[name](**settings)
        backend.tolerance = TOLERANCES.get(name, DEFAULT_TOLERANCE)
        return backend
    family, _, solver = name.partition(":")
    if family in _BROKEN:
        raise MissingDependencyError(family, None, f"the {name} backend ({_BROKEN[family]})")
    if family == "qpsolvers" and solver in EXTRA_SOLVERS:
        raise MissingDependencyError(solver, "solvers", f"the {name} backend")
    raise ConfigError(f"unknown solver {name!r}; available: {', '.join(available_solvers())}")


__all__ = [
    "DEFAULT_TOLERANCE",
    "EXTRA_SOLVERS",
    "TOLERANCES",
    "Backend",
    "SolveResult",
    "SolveStatus",
    "available_solvers",
    "make_backend",
]
