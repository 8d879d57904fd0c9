"""The campaign's verdict: ``summary.json`` content and a Markdown report with plots.

Plots (matplotlib, Agg backend, the ``plot`` extra): the analytic margin against robot speed (one
line per human speed, worst over approach angles) with the closed-loop worst margins beside it,
and heat maps of the worst margin over approach angle and human speed.
"""

from __future__ import annotations

import math
import platform
import sys
from collections.abc import Sequence
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from ..exceptions import MissingDependencyError

REPORT_FILE = "report.md"
SPEED_PLOT = "margin_vs_speed.png"
HEATMAP_PLOT = "heatmap.png"

#: Packages whose versions the report records.
VERSIONED: tuple[str, ...] = (
    "safety-filter",
    "numpy",
    "scipy",
    "ruckig",
    "qpsolvers",
    "osqp",
    "daqp",
    "casadi",
    "matplotlib",
    "dask",
    "distributed",
)

#: Parameters shown for the worst cases, per kind.
CASE_FIELDS = {
    "analytic": ("robot_speed", "human_speed", "human_closing_speed", "approach_angle_deg"),
    "closed_loop": (
        "cruise_speed",
        "human_speed",
        "approach_angle_deg",
        "side",
        "lateral_offset",
        "reaction_time",
        "position_noise",
        "velocity_noise",
        "dropout",
        "index",
        "seed",
        "robot_speed",
        "human_closing_speed",
        "worst_time",
        "min_separation",
        "rest_separation",
        "violation_ticks",
    ),
}
WORST_LISTED = 12
#: Worst cases listed per robot and kind.
WORST_PER_GROUP = 3
#: Colour scale of the heat maps: +- this margin [m] (beyond it the colour saturates).
HEAT_LIMIT = 0.5


def versions() -> dict[str, str | None]:
    """Installed versions of the packages that shape the results (None: not installed)."""
    out: dict[str, str | None] = {"python": sys.version.split()[0], "platform": platform.platform()}
    for name in VERSIONED:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


#: summary.json's count for each outcome (:data:`~.store.OUTCOMES`).
COUNTED = {
    "pass": "passed",
    "violation": "violations",
    "not_applicable": "not_applicable",
    "error": "errors",
}
#: Distinct error texts listed in the report and on the command line.
ERRORS_LISTED = 10


def _judged(row: dict[str, Any]) -> bool:
    """The case passed or violated and has a margin."""
    return row["outcome"] in ("pass", "violation") and row.get("margin") is not None


def _brief(row: dict[str, Any]) -> dict[str, Any]:
    keys = ("case_id", "kind", "robot", "standard", "outcome", "margin", "required", "budget")
    out = {k: row.get(k) for k in keys if row.get(k) is not None}
    out["parameters"] = {k: row.get(k) for k in CASE_FIELDS[row["kind"]] if row.get(k) is not None}
    if row.get("terms"):
        out["terms"] = row["terms"]
    return out


def verdict(counts: dict[str, int]) -> str:
    """FAIL if any case violates; else ERROR if any case could not be evaluated (or there are
    none); else PASS."""
    if counts["violations"]:
        return "FAIL"
    if counts["errors"] or not counts["cases"]:
        return "ERROR"
    return "PASS"


def summarize(
    rows: Sequence[dict[str, Any]], settings: dict[str, Any], extra: dict[str, Any]
) -> dict[str, Any]:
    """The ``summary.json`` content: verdict, counts per outcome, worst margins, the worst and
    the violating cases, the cases in error and their error texts."""
    groups: dict[str, dict[str, Any]] = {}
    for row in rows:
        key = f"{row['robot']}/{row['kind']}"
        g = groups.setdefault(
            key,
            {
                "cases": 0,
                **{name: 0 for name in COUNTED.values()},
                "worst_margin": None,
                "worst_case": None,
            },
        )
        g["cases"] += 1
        g[COUNTED[row["outcome"]]] += 1
        margin = row.get("margin")
        if _judged(row) and (g["worst_margin"] is None or margin < g["worst_margin"]):
            g["worst_margin"] = margin
            g["worst_case"] = row["case_id"]
    ranked = []
    for key in groups:
        robot, kind = key.split("/")
        mine = [r for r in rows if r["robot"] == robot and r["kind"] == kind and _judged(r)]
        ranked += sorted(mine, key=lambda r: r["margin"])[:WORST_PER_GROUP]
    ranked.sort(key=lambda r: r["margin"])
    violating = sorted(
        (r for r in rows if r["outcome"] == "violation"),
        key=lambda r: math.inf if r.get("margin") is None else r["margin"],
    )
    errors: dict[str, int] = {}
    for row in rows:
        if row["outcome"] == "error":
            errors[row["error"]] = errors.get(row["error"], 0) + 1
    counts = {k: sum(g[k] for g in groups.values()) for k in ("cases", *COUNTED.values())}
    return {
        "verdict": verdict(counts),
        "passed": verdict(counts) == "PASS",
        "counts": counts,
        "groups": groups,
        "worst_cases": [_brief(r) for r in ranked[:WORST_LISTED]],
        "violating_cases": [r["case_id"] for r in violating],
        "error_cases": [r["case_id"] for r in rows if r["outcome"] == "error"],
        "errors": dict(sorted(errors.items(), key=lambda item: -item[1])),
        "settings": {**settings, **extra},
        "versions": versions(),
        "files": {"results": "results.csv", "settings": "settings.json"},
        "margin_note": "margin [m] = filter budget (analytic) or true separation (closed loop, "
        "worst tick) minus the ISO requirement, sensor origin to centroid; negative = violation; "
        "a case in error has no margin",
    }


def require_plotting() -> None:
    """Raise MissingDependencyError (extra ``plot``) unless matplotlib can be imported."""
    _pyplot()


def _pyplot():
    try:
        import matplotlib
    except ImportError as err:
        raise MissingDependencyError("matplotlib", "plot", "the verification report") from err
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _plot_speed(rows: Sequence[dict[str, Any]], path: Path) -> None:
    plt = _pyplot()
    robots = sorted({r["robot"] for r in rows})
    fig, axes = plt.subplots(1, len(robots), figsize=(6 * len(robots), 4.2), squeeze=False)
    for ax, robot in zip(axes[0], robots, strict=True):
        mine = [
            r
            for r in rows
            if r["robot"] == robot and r.get("applicable") and r.get("margin") is not None
        ]
        analytic = [r for r in mine if r["kind"] == "analytic"]
        head_on = [r for r in analytic if r["approach_angle_deg"] == 0.0]
        for v in sorted({r["human_speed"] for r in head_on}):
            points = sorted(
                (r["robot_speed"], r["margin"]) for r in head_on if r["human_speed"] == v
            )
            ax.plot(*zip(*points, strict=True), marker=".", label=f"head-on, person {v:.2f} m/s")
        speeds = sorted({r["robot_speed"] for r in analytic})
        if speeds:
            worst = [min(r["margin"] for r in analytic if r["robot_speed"] == c) for c in speeds]
            ax.plot(speeds, worst, "k--", label="worst over all angles and human speeds")
        loop = [r for r in mine if r["kind"] == "closed_loop"]
        if loop:
            ax.scatter(
                [r["cruise_speed"] for r in loop],
                [r["margin"] for r in loop],
                s=14,
                c=["tab:red" if not r["passed"] else "k" for r in loop],
                label="closed loop (worst tick)",
                zorder=3,
            )
        ax.axhline(0.0, color="r", lw=1)
        ax.set_xlabel("robot speed towards the person (closed loop: cruise) [m/s]")
        ax.set_ylabel("margin to the ISO requirement [m]")
        ax.set_title(f"{robot}: margin against robot speed")
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:  # nothing to show when every case erred
            ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _heat(rows: Sequence[dict[str, Any]], bins_a: np.ndarray, bins_v: np.ndarray) -> np.ndarray:
    grid = np.full((len(bins_v) - 1, len(bins_a) - 1), np.nan)
    for r in rows:
        i = int(
            np.clip(np.searchsorted(bins_v, r["human_speed"], side="right") - 1, 0, len(bins_v) - 2)
        )
        j = int(
            np.clip(
                np.searchsorted(bins_a, r["approach_angle_deg"], side="right") - 1,
                0,
                len(bins_a) - 2,
            )
        )
        grid[i, j] = r["margin"] if np.isnan(grid[i, j]) else min(grid[i, j], r["margin"])
    return grid


def _edges(values: Sequence[float], low: float, high: float, count: int, grid: bool) -> np.ndarray:
    """Cell edges: around the grid points (analytic) or ``count`` equal bins (closed loop)."""
    points = np.unique(np.round(values, 6))
    if grid and 1 < len(points):
        mids = (points[1:] + points[:-1]) / 2
        return np.concatenate(
            [[points[0] - (mids[0] - points[0])], mids, [points[-1] + (points[-1] - mids[-1])]]
        )
    return np.linspace(low, high, count + 1)


def _plot_heatmap(rows: Sequence[dict[str, Any]], path: Path) -> None:
    """Worst margin per (approach angle, human speed) cell, one panel per robot and kind. Grid
    (analytic) panels label the sampled values; closed-loop panels (random cases) the bin edges.
    A cell with only not-applicable cases reads "n/a"; a white cell has no case."""
    plt = _pyplot()
    panels = []
    for robot in sorted({r["robot"] for r in rows}):
        for kind in ("analytic", "closed_loop"):
            everything = [r for r in rows if r["robot"] == robot and r["kind"] == kind]
            mine = [r for r in everything if r.get("applicable") and r.get("margin") is not None]
            if mine:
                left_out = [r for r in everything if not r.get("applicable")]
                panels.append((robot, kind, mine, left_out))
    if not panels:
        return
    columns = min(len(panels), 2)
    lines = math.ceil(len(panels) / columns)
    fig, axes = plt.subplots(
        lines, columns, figsize=(5.2 * columns, 4 * lines + 0.4), squeeze=False
    )
    for ax in axes.flat[len(panels) :]:
        ax.set_visible(False)
    for ax, (robot, kind, mine, left_out) in zip(axes.flat, panels, strict=False):
        on_grid = kind == "analytic"
        cases = mine + left_out
        angles = [r["approach_angle_deg"] for r in cases]
        speeds = [r["human_speed"] for r in cases]
        bins_a = _edges(angles, 0, 180, 6, on_grid)
        top = max(max(speeds), 1e-3)
        bins_v = _edges(speeds, 0, top, 4, on_grid)
        cells = _heat(mine, bins_a, bins_v)
        mesh = ax.pcolormesh(
            bins_a, bins_v, cells, cmap="RdYlGn", vmin=-HEAT_LIMIT, vmax=HEAT_LIMIT
        )
        if left_out:
            scope = _heat([{**r, "margin": 0.0} for r in left_out], bins_a, bins_v)
            for i, j in zip(*np.nonzero(np.isnan(cells) & ~np.isnan(scope)), strict=True):
                centre = ((bins_a[j] + bins_a[j + 1]) / 2, (bins_v[i] + bins_v[i + 1]) / 2)
                ax.text(*centre, "n/a", ha="center", va="center", fontsize=8, color="dimgrey")
        if on_grid:  # ticks at the sampled values
            ax.set_xticks(np.unique(np.round(angles, 6)))
            ax.set_yticks(np.unique(np.round(speeds, 6)))
            ax.set_ylabel("human speed [m/s] (the sampled values)")
        else:  # random cases: ticks at the bin edges
            ax.set_xticks(bins_a)
            ax.set_yticks(bins_v)
            ax.set_yticklabels([f"{v:.2f}" for v in bins_v])
            ax.set_ylabel("human speed [m/s] (bins of random cases)")
        ax.set_xlabel("approach angle [deg] (0 head-on, 180 same way)")
        ax.set_title(f"{robot}, {kind.replace('_', ' ')}: worst margin [m]", fontsize=9)
        fig.colorbar(mesh, ax=ax, extend="both")
    fig.text(
        0.5,
        0.005,
        "White: no case in the cell. n/a: its cases are outside the standard's scope "
        "(not applicable). Red: a margin below 0 (a violation).",
        ha="center",
        va="bottom",
        fontsize=8,
    )
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.3f}"
    return "" if value is None else str(value)


def write_report(rows: Sequence[dict[str, Any]], summary: dict[str, Any], out_dir: Path) -> Path:
    """Write ``report.md`` and its plots into ``out_dir``; returns the report's path."""
    _plot_speed(rows, out_dir / SPEED_PLOT)
    _plot_heatmap(rows, out_dir / HEATMAP_PLOT)
    settings = summary["settings"]
    counts = summary["counts"]
    lines = [
        "# Stop-distance verification",
        "",
        f"**Verdict: {summary['verdict']}** - {counts['passed']} of {counts['cases']} cases pass, "
        f"{counts['violations']} violate, {counts['not_applicable']} not applicable, "
        f"{counts['errors']} errors (cases that could not be evaluated). "
        f"Standard: {settings['iso']['standard']}.",
        "",
        "FAIL: some case violates the requirement. ERROR: no case violates, but some could not "
        "be evaluated (see Errors), so the campaign proves nothing about them. PASS: every "
        "case was evaluated and none violates.",
        "",
        "Margin = distance the filter keeps (analytic: its budget; closed loop: the true "
        "separation, worst tick) minus the distance the standard requires, in metres, "
        "sensor origin to the person's centroid. Negative is a violation.",
        "",
        "How the checks work: the analytic check compares, for every robot speed, human speed and "
        "approach angle of the grid, the distance the filter budgets (its own required distance "
        "plus its braking bound) with the standard's required separation for the real robot. "
        "The closed loop runs seeded encounters through the real SafetyFilter and simulator "
        "(people are not reactive: some walk into or through the robot) and judges every tick "
        "on the true states: while the robot moves towards a person faster than the standstill "
        "tolerance, the separation must be at least the standard's requirement for its speed, "
        "its acceleration and the person's closing speed. Stepping-out cases hide the person "
        "until the robot is within the filter's own budgeted distance for the geometry of "
        "that instant (+ appear_extra).",
        "",
        "## Results by robot and kind",
        "",
        "| robot / kind | cases | pass | violate | n/a | errors | worst margin [m] | worst case |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for key, g in summary["groups"].items():
        lines.append(
            f"| {key} | {g['cases']} | {g['passed']} | {g['violations']} | {g['not_applicable']} | "
            f"{g['errors']} | {_fmt(g['worst_margin'])} | {g['worst_case'] or ''} |"
        )
    lines += ["", "## Worst cases", ""]
    if not summary["worst_cases"]:
        lines.append("None: no case was evaluated.")
    for case in summary["worst_cases"]:
        params = ", ".join(f"{k}={_fmt(v)}" for k, v in case["parameters"].items())
        lines.append(f"- `{case['case_id']}` margin {_fmt(case['margin'])} m: {params}")
        if case.get("terms"):
            terms = ", ".join(f"{k} {_fmt(v)}" for k, v in case["terms"].items())
            lines.append(f"  - terms [m, s]: {terms}")
    for title, ids in (
        ("Violating cases", summary["violating_cases"]),
        ("Cases in error", summary["error_cases"]),
    ):
        if ids:
            shown = ids[:50]
            lines += [
                "",
                f"## {title} ({len(ids)})",
                "",
                ", ".join(f"`{c}`" for c in shown) + (" ..." if len(ids) > len(shown) else ""),
            ]
    if summary["errors"]:
        lines += ["", "## Errors", "", "| cases | error |", "|---|---|"]
        lines += [
            f"| {count} | {' '.join(text.split()).replace('|', '/')} |"
            for text, count in list(summary["errors"].items())[:ERRORS_LISTED]
        ]
    lines += [
        "",
        "## Plots",
        "",
        f"![margin against robot speed]({SPEED_PLOT})",
        "",
        f"![worst margin over approach angle and human speed]({HEATMAP_PLOT})",
        "",
        "## Settings",
        "",
        "ISO terms declared:",
        "",
        *[f"- {k}: {_fmt(v)}" for k, v in settings["iso"].items()],
        "",
        "Real robots judged (plant):",
        "",
        *[
            f"- {robot}: " + ", ".join(f"{k} {_fmt(v)}" for k, v in plant.items())
            for robot, plant in settings["plants"].items()
        ],
        "",
        "Sweep: "
        + ", ".join(f"{k} {_fmt(v)}" for k, v in settings["sweep"].items())
        + f"; seed {settings['seed']}.",
        "",
    ]
    for key in sorted(set(settings) - {"configs", "plants", "iso", "sweep", "seed"}):
        lines.append(f"- {key}: {_fmt(settings[key])}")
    for robot, text in settings["configs"].items():
        lines += [
            "",
            f"Filter configuration `{robot}` (TOML):",
            "",
            "```toml",
            text.rstrip(),
            "```",
        ]
    lines += ["", "## Package versions", "", "| package | version |", "|---|---|"]
    lines += [f"| {k} | {v or 'not installed'} |" for k, v in summary["versions"].items()]
    path = out_dir / REPORT_FILE
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


__all__ = ["REPORT_FILE", "require_plotting", "summarize", "verdict", "versions", "write_report"]
