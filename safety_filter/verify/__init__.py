"""Offline verification of stop distances against ISO 13855 and ISO/TS 15066.

Two checks, one campaign (``safety-filter verify``):

- analytic (:mod:`.analytic`): the distance the filter budgets for every robot speed, human
  speed and approach angle against the standard's required separation (:mod:`.requirement`);
- closed loop (:mod:`.closed_loop`): seeded simulated encounters through the real
  :class:`~safety_filter.SafetyFilter` and simulator, judged tick by tick.

Cases (:mod:`.cases`) have stable ids; results are appended to a CSV as they finish
(:mod:`.store`) so ``--resume`` continues an interrupted campaign; cases run serially, on a local
process pool or on Dask distributed (:mod:`.runner`); :mod:`.report` writes the summary and the
Markdown report with plots.
"""

from .campaign import (
    CampaignResult,
    Context,
    Target,
    build_cases,
    check_targets,
    default_plant,
    evaluate_cases,
    load_targets,
    run_campaign,
)
from .cases import Case, SweepSettings, analytic_cases, closed_loop_cases
from .requirement import STANDARDS, Requirement, requirement
from .runner import Progress
from .settings import IsoSettings, Plant
from .store import ResultsStore

__all__ = [
    "STANDARDS",
    "CampaignResult",
    "Case",
    "Context",
    "IsoSettings",
    "Plant",
    "Progress",
    "Requirement",
    "ResultsStore",
    "SweepSettings",
    "Target",
    "analytic_cases",
    "build_cases",
    "check_targets",
    "closed_loop_cases",
    "default_plant",
    "evaluate_cases",
    "load_targets",
    "requirement",
    "run_campaign",
]
