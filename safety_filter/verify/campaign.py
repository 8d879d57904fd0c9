"""A verification campaign: which robots, which settings, which cases; run, store, summarise.

:func:`load_targets` turns the command line's ``--config``/``--robot`` into the filter
configurations under test and the real robots (:class:`~.settings.Plant`) they are judged on;
:func:`run_campaign` builds the cases, skips the finished ones, evaluates the rest (serially, on a
process pool or on Dask), appends every result to ``results.csv`` as it arrives and writes
``summary.json`` and the report.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from ..config import PROFILES, FilterConfig, RobotProfile, load_toml
from ..exceptions import ConfigError, SafetyFilterError
from .cases import Case, SweepSettings, analytic_cases, closed_loop_cases
from .settings import IsoSettings, Plant
from .store import ResultsStore

SUMMARY_FILE = "summary.json"
#: Revision of how a case is evaluated, part of the settings a resumed campaign must share, so
#: rows judged by different methods are never mixed in one results file. 2 (25 December 2026):
#: a stepping-out person appears at the budget for the geometry of that instant.
METHOD = 2


@dataclass(frozen=True)
class Target:
    """One filter configuration under test and the real robot it is judged on."""

    robot: str
    config: FilterConfig
    plant: Plant


@dataclass(frozen=True)
class Context:
    """What every case evaluation needs (sent once to each worker)."""

    targets: dict[str, Target]
    iso: IsoSettings


def default_plant(profile: RobotProfile) -> Plant:
    """The real robot behind ``profile``: the preset of the same name when there is one (a
    configuration cannot make the robot itself react or brake faster), else the profile."""
    real = PROFILES.get(profile.name, profile)
    return Plant(
        reaction_time=real.t1,
        decel=real.brake_deceleration,
        jerk=real.brake_jerk,
        robot_size=real.robot_size,
    )


def _table(data: dict[str, Any], key: str, name: str) -> dict[str, Any]:
    """``data[key]`` removed from ``data``, a TOML table ({} when absent)."""
    value = data.pop(key, {})
    if not isinstance(value, dict):
        raise ConfigError(f"{name}: expected a table, got {value!r}")
    return dict(value)


def load_targets(
    config_path: str | Path | None, robot: str | None, standard: str | None
) -> tuple[dict[str, Target], IsoSettings]:
    """The configurations under test and the declared ISO settings.

    Args:
        config_path: a TOML file with the filter's settings (FilterConfig keys) and optionally
            a ``[verify]`` table (IsoSettings keys) with a ``[verify.plant]`` sub-table.
        robot: "go1" or "scout_mini"; it must agree with the file's ``robot`` if the file has
            one. Without either, both preset robots are verified (with the file's other
            settings, if any).
        standard: overrides ``[verify] standard``.
    """
    verify: dict[str, Any] = {}
    data: dict[str, Any] = {}
    if config_path is not None:
        data = load_toml(config_path)
        verify = _table(data, "verify", "verify")
    if "robot" in data:
        configs = [FilterConfig.from_dict(data)]
        if robot is not None and configs[0].profile.name != robot:
            raise ConfigError(
                f"--robot {robot} disagrees with the robot of {config_path} "
                f"({configs[0].profile.name})"
            )
    else:
        names = [robot] if robot is not None else sorted(PROFILES)
        configs = [FilterConfig.from_dict({**data, "robot": name}) for name in names]
    plant_overrides = _table(verify, "plant", "verify.plant")
    if standard is not None:
        verify["standard"] = standard
    iso = IsoSettings().with_(**verify)
    targets = {
        c.profile.name: Target(c.profile.name, c, default_plant(c.profile).with_(**plant_overrides))
        for c in configs
    }
    return targets, iso


def check_targets(targets: dict[str, Target]) -> None:
    """Build each target's filter once, before the first case: a configuration that cannot run
    (unknown solver, missing package, unreadable personalization file, native code required
    but impossible) raises :class:`ConfigError` naming the robot and the key, instead of
    making every case an error."""
    from ..filter import SafetyFilter
    from ..proxemics.personalization import RubberSheet
    from ..solvers import make_backend

    for name, target in targets.items():
        config = target.config
        try:
            make_backend(config.solver)
        except SafetyFilterError as err:
            raise ConfigError(f"{name}: solver = {config.solver!r}: {err}") from err
        if config.personalization is not None:
            try:
                RubberSheet.load(config.personalization)
            except SafetyFilterError as err:
                raise ConfigError(
                    f"{name}: personalization = {config.personalization!r}: {err}"
                ) from err
        try:
            SafetyFilter(config)
        except SafetyFilterError as err:
            raise ConfigError(f"{name}: {err}") from err


def build_cases(
    targets: dict[str, Target], iso: IsoSettings, sweep: SweepSettings, seed: int
) -> list[Case]:
    """Every case of the campaign, analytic first, in a fixed order."""
    cases: list[Case] = []
    for name, target in targets.items():
        cases += analytic_cases(name, target.config.profile.max_speed, iso, sweep)
    for name, target in targets.items():
        cruise_max = target.config.profile.max_velocity[0]
        cases += closed_loop_cases(name, seed, cruise_max, target.plant, iso, sweep)
    return cases


def outcome(row: dict[str, Any]) -> str:
    """What an evaluated row came to (one of :data:`~.store.OUTCOMES`)."""
    if row.get("error"):
        return "error"
    if not row.get("applicable"):
        return "not_applicable"
    return "pass" if row.get("passed") else "violation"


def evaluate_cases(cases: Sequence[Case], context: Context) -> list[dict[str, Any]]:
    """Evaluate ``cases`` into result rows (module level: runs in worker processes too).

    A case whose evaluation raises, or gives a non-finite margin, is an error: its row keeps the
    case's parameters and the error text, with no verdict (``passed`` and ``margin`` empty);
    the other cases go on.
    """
    from .analytic import evaluate_analytic
    from .closed_loop import evaluate_closed_loop

    rows = []
    for case in cases:
        target = context.targets[case.robot]
        evaluate = evaluate_analytic if case.kind == "analytic" else evaluate_closed_loop
        head = {
            "case_id": case.id,
            "kind": case.kind,
            "robot": case.robot,
            "standard": context.iso.standard,
        }
        try:
            row = evaluate(case, target.config, target.plant, context.iso)
        except Exception as err:  # any failure is this case's error, never a pass or violation
            row = {**case.params, "error": f"{type(err).__name__}: {err}"}
        else:
            margin = row.get("margin")
            if margin is not None and not math.isfinite(margin):
                row = {**row, "margin": None, "error": f"non-finite margin {margin!r}"}
        if row.get("error"):
            row = {**row, "passed": None, "applicable": None}
        rows.append({**head, "outcome": outcome(row), **row})
    return rows


def settings_record(
    targets: dict[str, Target], iso: IsoSettings, sweep: SweepSettings, seed: int
) -> dict[str, Any]:
    """The settings that decide the results (compared on ``--resume``)."""
    sweep_dict = asdict(sweep)
    sweep_dict.pop("closed_loop")
    return {
        "method": METHOD,
        "configs": {name: t.config.to_toml() for name, t in targets.items()},
        "plants": {name: t.plant.as_dict() for name, t in targets.items()},
        "iso": iso.as_dict(),
        "sweep": sweep_dict,
        "seed": seed,
    }


@dataclass
class CampaignResult:
    """A finished (or resumed and finished) campaign.

    Attributes:
        rows: every result row of the campaign's cases. computed: how many were computed in
            this run (the others were resumed). summary: the ``summary.json`` content.
    """

    rows: list[dict[str, Any]]
    computed: int
    summary: dict[str, Any] = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        """Every case passed."""
        return bool(self.summary.get("passed"))


def run_campaign(
    targets: dict[str, Target],
    iso: IsoSettings,
    out_dir: str | Path,
    *,
    sweep: SweepSettings | None = None,
    seed: int = 0,
    workers: int = 1,
    scheduler: Any = None,
    resume: bool = False,
    report: bool = True,
    progress: Callable[[int], Any] | None = None,
    extra_settings: dict[str, Any] | None = None,
) -> CampaignResult:
    """Run (or resume) a campaign into ``out_dir``.

    Args:
        targets, iso: from :func:`load_targets`. sweep: sizes (default :class:`SweepSettings`).
        seed: seed of the closed-loop sweep. workers: local processes (1: this process).
        scheduler: Dask scheduler address or ``distributed.Client`` (see :mod:`.runner`).
        resume: skip the cases already in ``out_dir/results.csv``.
        report: write the Markdown report and its plots.
        progress: ``progress(total) -> bar`` with ``update(rows)`` and ``close()``
            (:class:`~.runner.Progress`); None: silent.
        extra_settings: recorded in the summary and report only (command line, workers, ...).
    """
    from .report import require_plotting, summarize, write_report
    from .runner import chunks, require_distributed, run_tasks

    sweep = sweep or SweepSettings()
    check_targets(targets)  # everything a case needs, before the first case
    if report:
        require_plotting()
    if scheduler is not None:
        require_distributed()
    cases = build_cases(targets, iso, sweep, seed)
    record = settings_record(targets, iso, sweep, seed)
    context = Context(targets, iso)
    with ResultsStore(out_dir) as store:
        finished = store.open(record, resume=resume)
        todo = [case for case in cases if case.id not in finished]
        bar = progress(len(todo)) if progress else None

        def on_rows(rows: list[dict[str, Any]]) -> None:
            store.append(rows)
            if bar is not None:
                bar.update(rows)

        try:
            run_tasks(
                chunks(todo),
                evaluate_cases,
                context,
                workers=workers,
                scheduler=scheduler,
                on_rows=on_rows,
            )
        finally:
            if bar is not None:
                bar.close()
        wanted = {case.id for case in cases}
        rows = [row for row in store.read() if row["case_id"] in wanted]
    summary = summarize(rows, record, extra_settings or {})
    out = Path(out_dir)
    (out / SUMMARY_FILE).write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    if report:
        summary["files"]["report"] = str(write_report(rows, summary, out))
        (out / SUMMARY_FILE).write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    return CampaignResult(rows, len(todo), summary)


__all__ = [
    "SUMMARY_FILE",
    "CampaignResult",
    "Context",
    "Target",
    "build_cases",
    "check_targets",
    "default_plant",
    "evaluate_cases",
    "load_targets",
    "outcome",
    "run_campaign",
    "settings_record",
]
