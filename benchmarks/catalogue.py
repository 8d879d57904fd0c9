"""Which backends a run can time, by name, built from what is installed.

Names: ``qpsolvers:<solver>`` (cold, every solver in ``qpsolvers.available_solvers``),
``casadi:<plugin>`` (persistent ``casadi.conic``), ``native:<backend>`` (the filter's own
persistent backends from ``safety_filter.solvers``). A preset other than "mid" (the accuracy the
checks demand) is appended in brackets, e.g. ``qpsolvers:osqp[default]``.
"""

from __future__ import annotations

from collections.abc import Callable

from backends import (
    PRESETS,
    Backend,
    CasadiConic,
    QpsolversCold,
    casadi_options,
    qpsolvers_settings,
)

#: casadi conic plugins benchmarked when present. qrqp (casadi's own active set) is left out:
#: about 0.35 s per solve on these problems, too slow to time 1000 times per set.
CASADI_PLUGINS = ("daqp", "osqp", "qpoases", "proxqp", "piqp", "highs")


def _label(base: str, preset: str) -> str:
    return base if preset == "mid" else f"{base}[{preset}]"


def qpsolvers_backends(presets: list[str]) -> dict[str, Callable[[], Backend]]:
    """Every installed qpsolvers solver, cold, at each preset."""
    import qpsolvers

    found: dict[str, Callable[[], Backend]] = {}
    for preset in presets:
        for solver in sorted(qpsolvers.available_solvers):
            name = _label(f"qpsolvers:{solver}", preset)
            settings = qpsolvers_settings(solver, PRESETS[preset])

            def make(name=name, solver=solver, settings=settings, preset=preset) -> Backend:
                return QpsolversCold(name, "cold", preset, settings, solver=solver)

            found[name] = make
    return found


def casadi_backends(presets: list[str]) -> dict[str, Callable[[], Backend]]:
    """The casadi conic plugins of :data:`CASADI_PLUGINS` that load, at each preset."""
    import casadi

    found: dict[str, Callable[[], Backend]] = {}
    for preset in presets:
        for plugin in CASADI_PLUGINS:
            if not casadi.has_conic(plugin):
                continue
            name = _label(f"casadi:{plugin}", preset)
            options = casadi_options(plugin, PRESETS[preset])

            def make(name=name, plugin=plugin, options=options, preset=preset) -> Backend:
                return CasadiConic(name, "warm", preset, options, plugin=plugin)

            found[name] = make
    return found


def backends(presets: list[str]) -> dict[str, Callable[[], Backend]]:
    """All benchmarkable backends, name -> factory."""
    return {**qpsolvers_backends(presets), **casadi_backends(presets)}
