"""casadi's conic interface (``casadi.conic``) with a QP plugin: daqp, osqp or qpoases.

Registered as ``"casadi:<plugin>"``. The conic object is created once for the problem's sparsity
(from ``problem.pattern``) and called through fixed numpy buffers (``Function.buffer``): each
tick writes the structural non-zeros of P and G (gathered in casadi's column-major order), the
vectors and the warm start, without conversions.
"""

from __future__ import annotations

import time

import casadi
import numpy as np
from numpy.typing import NDArray

from ..exceptions import ConfigError
from ..qp_problem import QPProblem
from .base import Backend, SolveResult, SolveStatus

PLUGINS = ("daqp", "osqp", "qpoases")
#: Iteration limit of each plugin when none is given (ADMM needs more iterations).
DEFAULT_ITERATIONS = {"daqp": 1000, "osqp": 4000, "qpoases": 1000}
_INF = 1e30


def _plugin_options(plugin: str, time_limit: float | None, max_iterations: int) -> dict:
    """The plugin's options. casadi's OSQP takes no time limit: like every backend's, a later
    answer is reported as TIME_LIMIT (:meth:`Backend._finish`)."""
    common = {"error_on_fail": False}
    if plugin == "osqp":
        return {
            **common,
            "osqp": {
                "verbose": False,
                "eps_abs": 1e-6,
                "eps_rel": 1e-6,
                "polish": True,
                "max_iter": max_iterations,
            },
        }
    if plugin == "qpoases":
        return {
            **common,
            "printLevel": "none",
            **({} if time_limit is None else {"CPUtime": time_limit}),
            "nWSR": max_iterations,
            "sparse": False,
            "schur": False,
        }
    return {**common, "daqp": {"iter_limit": max_iterations}}


class CasadiBackend(Backend):
    """casadi conic with ``plugin``."""

    def __init__(
        self, plugin: str, *, time_limit: float | None = 0.02, max_iterations: int | None = None
    ) -> None:
        """``max_iterations`` None: the plugin's :data:`DEFAULT_ITERATIONS`."""
        if plugin not in PLUGINS or not casadi.has_conic(plugin):
            raise ConfigError(f"casadi:{plugin}: casadi has no conic plugin {plugin!r} here")
        if max_iterations is None:
            max_iterations = DEFAULT_ITERATIONS[plugin]
        super().__init__(time_limit=time_limit, max_iterations=max_iterations)
        self.plugin = plugin
        self.name = f"casadi:{plugin}"
        self._conic: casadi.Function | None = None
        self._P: NDArray[np.float64] | None  # the P gathered into the inputs (from setup)

    def setup(self, problem: QPProblem) -> None:
        start = time.perf_counter()
        pattern = (
            problem.pattern
            if problem.pattern is not None
            else np.ones((problem.m, problem.n), bool)
        )
        # ignores: casadi takes the numpy integers (its stub: int)
        h_sp = casadi.Sparsity.triplet(
            problem.n,
            problem.n,
            *map(list, np.nonzero(problem.P != 0.0)),  # type: ignore[arg-type]
        )
        a_sp = casadi.Sparsity.triplet(problem.m, problem.n, *map(list, np.nonzero(pattern)))  # type: ignore[arg-type]
        opts = _plugin_options(self.plugin, self.time_limit, self.max_iterations)
        conic = casadi.conic("filter_qp", self.plugin, {"h": h_sp, "a": a_sp}, opts)
        # entries gathered in casadi's (column-major) non-zero order
        self._h_index = tuple(np.asarray(v) for v in h_sp.get_triplet())
        self._a_index = tuple(np.asarray(v) for v in a_sp.get_triplet())
        self._inputs = {name: np.zeros(conic.nnz_in(name)) for name in conic.name_in()}
        self._inputs["lba"][:] = -_INF
        self._outputs = {name: np.zeros(conic.nnz_out(name)) for name in conic.name_out()}
        buffer, self._evaluate = conic.buffer()
        # ignores: casadi's stub requires set_arg/set_res's size, numpy declares no Buffer for 3.10
        for index, name in enumerate(conic.name_in()):
            buffer.set_arg(index, memoryview(self._inputs[name]))  # type: ignore[call-arg,arg-type]
        for index, name in enumerate(conic.name_out()):
            buffer.set_res(index, memoryview(self._outputs[name]))  # type: ignore[call-arg,arg-type]
        self._buffer, self._conic, self._P = buffer, conic, None
        self._shape = (problem.n, problem.m)
        self.setup_time = time.perf_counter() - start
        self.is_setup = True

    def solve(self, problem: QPProblem, warm_start=None) -> SolveResult:
        setup_time = 0.0
        if self._conic is None or self._shape != (problem.n, problem.m):
            self.setup(problem)
            setup_time = self.setup_time
        start = time.perf_counter()
        inputs = self._inputs
        if problem.P is not self._P:  # constant in the filter: gathered once
            inputs["h"][:] = problem.P[self._h_index]
            self._P = problem.P
        inputs["a"][:] = problem.G[self._a_index]  # entries outside the pattern are zero
        inputs["g"][:] = problem.q
        inputs["uba"][:] = problem.h
        inputs["lbx"][:] = problem.lb
        inputs["ubx"][:] = problem.ub
        inputs["x0"][:] = 0.0 if warm_start is None else warm_start
        try:
            self._evaluate()
        except RuntimeError as err:  # casadi raises for plugin failures it does not map
            elapsed = time.perf_counter() - start
            return self._finish(None, SolveStatus.FAILED, -1, elapsed, raw_status=str(err))
        elapsed = time.perf_counter() - start
        stats = self._buffer.stats()
        ok = bool(stats.get("success", False))
        status = SolveStatus.SOLVED if ok else SolveStatus.FAILED
        x = self._outputs["x"].copy() if ok else None
        iterations = (
            int(stats.get("iter_count", -1))
            if isinstance(stats.get("iter_count"), (int, float))
            else -1
        )
        return self._finish(
            x,
            status,
            iterations,
            elapsed,
            setup_time=setup_time,
            raw_status=stats.get("return_status"),
        )
