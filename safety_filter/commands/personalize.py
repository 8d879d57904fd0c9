"""``safety-filter personalize``: fit, inspect and evaluate rubber-sheet comfortable-distance rows.

Sub-actions:

- ``fit FILE.csv --features theta,height [--group NAME] [--test-fraction F] [--seed N]
  [--out ROW.toml] [--json]``: least-squares fit with a held-out test set; prints the coefficient
  row and the train/test RMSE and R^2, and saves the row with ``--out``.
- ``predict --features theta,height [--group whole | --row ROW.toml] --theta 90 --height 170
  [--age 30] [--json]``: R [cm] from a Table I row or a saved row.
- ``table [--json]``: Table I of Camara et al.

CSV columns (header row required; a column only needs values where a selected feature uses it):
``theta_deg`` (approach angle [deg], 90 = straight ahead), ``height_cm`` [cm], ``age`` [years],
``gender`` ("female"/"male", used when ``--group`` is female or male to keep only those rows),
``distance_cm`` (measured comfortable distance R [cm]).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from ..exceptions import ConfigError, DomainWarning, InvalidInputError, TrajectoryFormatError
from ..proxemics.personalization import MEASURABLE_RANGE_CM, RubberSheet, table_rows
from ..types import GENDERS
from . import _args

#: CSV column of each feature.
COLUMNS: dict[str, str] = {"theta": "theta_deg", "height": "height_cm", "age": "age"}
DISTANCE_COLUMN = "distance_cm"


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "personalize", help="fit or evaluate rubber-sheet comfortable distances [cm]"
    )
    actions = parser.add_subparsers(dest="action", metavar="ACTION", required=True)

    fit = actions.add_parser("fit", help="fit a row to measured distances in a CSV file")
    fit.add_argument(
        "file", type=_args.input_file, help="CSV with theta_deg,height_cm,age,gender,distance_cm"
    )
    fit.add_argument("--features", required=True, help="comma-separated, e.g. theta,height")
    fit.add_argument(
        "--group", default="custom", help="row name; female/male also keep only those rows"
    )
    fit.add_argument(
        "--test-fraction",
        type=_args.in_range(0.0, 0.9),
        default=0.3,
        help="share held out, in [0, 0.9] (default 0.3)",
    )
    fit.add_argument("--seed", type=_args.seed, default=0, help="split seed >= 0 (default 0)")
    fit.add_argument(
        "--out",
        type=_args.output_file(".toml"),
        help="save the fitted row to this TOML file (its folder must exist)",
    )
    fit.add_argument("--json", action="store_true", help="print JSON")
    fit.set_defaults(func=run_fit)

    predict = actions.add_parser("predict", help="comfortable distance R [cm] from a row")
    predict.add_argument("--features", help="comma-separated Table I features, e.g. theta,height")
    predict.add_argument("--group", default="whole", help="Table I group (whole/female/male)")
    predict.add_argument(
        "--row", type=_args.input_file, help="a row saved by 'fit --out' instead of Table I"
    )
    predict.add_argument(
        "--theta", type=_args.finite, help="approach angle [deg] (90 = straight ahead)"
    )
    predict.add_argument("--height", type=_args.positive, help="body height [cm], > 0")
    predict.add_argument("--age", type=_args.positive, help="age [years], > 0")
    predict.add_argument("--strict", action="store_true", help="reject inputs outside the domain")
    predict.add_argument("--json", action="store_true", help="print JSON")
    predict.set_defaults(func=run_predict)

    table = actions.add_parser("table", help="print Table I (Camara et al., IROS 2025)")
    table.add_argument("--json", action="store_true", help="print JSON")
    table.set_defaults(func=run_table)


def _features(text: str) -> tuple[str, ...]:
    names = tuple(name.strip() for name in text.split(",") if name.strip())
    unknown = [name for name in names if name not in COLUMNS]
    if not names or unknown:
        raise ConfigError(f"--features: expected names from {list(COLUMNS)}, got {text!r}")
    return names


def read_samples(path: Path, features: tuple[str, ...], group: str) -> dict[str, list[float]]:
    """The feature and distance columns of a CSV file (see the module docstring)."""
    needed = [COLUMNS[name] for name in features] + [DISTANCE_COLUMN]
    try:
        with path.open(newline="", encoding="utf-8") as handle:
            reader = csv.DictReader(handle)
            header = reader.fieldnames or []
            missing = [column for column in needed if column not in header]
            if missing:
                raise TrajectoryFormatError(f"{path}: missing column(s) {missing}")
            if group in GENDERS and "gender" not in header:
                raise TrajectoryFormatError(f"{path}: --group {group} needs a gender column")
            samples: dict[str, list[float]] = {name: [] for name in (*features, "distance")}
            for line, row in enumerate(reader, start=2):
                if group in GENDERS:
                    gender = (row.get("gender") or "").strip()
                    if gender not in GENDERS:
                        raise TrajectoryFormatError(
                            f"{path}:{line}: gender must be one of {GENDERS}, got {gender!r}"
                        )
                    if gender != group:
                        continue
                for name, column in (
                    *((f, COLUMNS[f]) for f in features),
                    ("distance", DISTANCE_COLUMN),
                ):
                    samples[name].append(_number(path, line, column, row.get(column)))
    except OSError as err:
        raise TrajectoryFormatError(f"{path}: cannot read: {err.strerror or err}") from err
    except (UnicodeDecodeError, csv.Error) as err:
        raise TrajectoryFormatError(f"{path}: not a CSV text file: {err}") from err
    if not samples["distance"]:
        raise TrajectoryFormatError(
            f"{path}: no data rows" + (f" for {group}" if group in GENDERS else "")
        )
    return samples


def _number(path: Path, line: int, column: str, text: str | None) -> float:
    try:
        value = float(text)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise TrajectoryFormatError(f"{path}:{line}: {column} is not a number: {text!r}") from None
    if not math.isfinite(value):
        raise TrajectoryFormatError(f"{path}:{line}: {column} must be finite, got {text!r}")
    return value


def _row_text(sheet: RubberSheet) -> list[str]:
    names = sheet.term_names
    lines = [f"rubber sheet {'+'.join(sheet.features)} / {sheet.group} (R in cm)"]
    for letter, name, value in zip("abcdefghjk", names, sheet.coefficients, strict=False):
        lines.append(f"  {letter}  {name:<14} {value: .10g}")
    return lines


def run_fit(args: argparse.Namespace) -> int:
    features = _features(args.features)
    samples = read_samples(args.file, features, args.group)
    sheet, report = RubberSheet.fit(
        samples, features, group=args.group, test_fraction=args.test_fraction, seed=args.seed
    )
    if args.out:
        try:
            sheet.save(args.out)
        except OSError as err:
            raise ConfigError(f"--out {args.out}: cannot write: {err.strerror or err}") from None
    if args.json:
        # An R^2 is undefined (NaN) for constant distances: null in JSON.
        metrics = {
            k: None if isinstance(v, float) and math.isnan(v) else v
            for k, v in vars(report).items()
        }
        body = {"row": sheet.to_mapping(), "terms": sheet.term_names, "report": metrics}
        print(json.dumps(body, allow_nan=False))
        return 0
    print("\n".join(_row_text(sheet)))
    print(
        f"  train: n={report.n_train}  RMSE {report.train_rmse:.2f} cm  R^2 {report.train_r2:.4f}"
    )
    if report.n_test:
        print(
            f"  test:  n={report.n_test}  RMSE {report.test_rmse:.2f} cm  R^2 {report.test_r2:.4f}"
        )
    if args.out:
        print(f"saved to {args.out}")
    return 0


def run_predict(args: argparse.Namespace) -> int:
    if args.row:
        sheet = RubberSheet.load(args.row)
    elif args.features:
        sheet = RubberSheet.from_table(_features(args.features), args.group)
    else:
        raise ConfigError("predict needs --features (a Table I row) or --row FILE")
    given = {name: getattr(args, name) for name in COLUMNS if getattr(args, name) is not None}
    missing = [name for name in sheet.features if name not in given]
    if missing:
        raise ConfigError(f"the row {sheet.features} needs --{' --'.join(missing)}")
    values = {name: given[name] for name in sheet.features}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", DomainWarning)
        try:
            distance = sheet.predict(strict=args.strict, **values)
        except InvalidInputError as err:  # err.field is a feature: name its option
            raise ConfigError(f"--{err}") from None
    for warning in caught:
        print(f"safety-filter personalize: warning: {warning.message}", file=sys.stderr)
    low, high = MEASURABLE_RANGE_CM
    plausible = low <= distance <= high
    if plausible and not sheet.usable:
        print(
            f"safety-filter personalize: warning: this row is never auto-selected (R^2 "
            f"{sheet.r2:g}; R outside {low:g}-{high:g} cm on {sheet.implausible_fraction:.0%} "
            "of its domain)",
            file=sys.stderr,
        )
    if not plausible:
        print(
            f"safety-filter personalize: warning: R = {distance:.1f} cm lies outside the "
            f"{low:g}-{high:g} cm the study could measure: not a usable distance (this row's "
            f"predictions leave that range on {sheet.implausible_fraction:.0%} of its domain)",
            file=sys.stderr,
        )
    if args.json:
        body = {"features": values, "group": sheet.group, "distance_cm": distance}
        print(json.dumps({**body, "plausible": plausible}, allow_nan=False))
    else:
        shown = ", ".join(f"{name}={value:g}" for name, value in values.items())
        flag = "" if plausible else "  IMPLAUSIBLE"
        print(f"R({shown}) = {distance:.1f} cm  [{'+'.join(sheet.features)} / {sheet.group}]{flag}")
    return 0


def predicted_range(sheet: RubberSheet) -> tuple[float, float]:
    """Lowest and highest R [cm] the row predicts on a grid over its validity domain."""
    axes = [np.linspace(*sheet.domain[name], 25) for name in sheet.features]
    grid = np.meshgrid(*axes, indexing="ij")
    features: dict[str, Any] = {
        name: g.ravel() for name, g in zip(sheet.features, grid, strict=True)
    }
    values = sheet.predict(**features)
    return float(np.min(values)), float(np.max(values))


def _table_note(row: RubberSheet) -> str:
    """What a reader of a Table I row should know: implausible predictions, not auto-selected."""
    low, high = MEASURABLE_RANGE_CM
    notes = []
    if row.implausible_fraction > 0:
        notes.append(
            f"R outside {low:g}-{high:g} cm on {row.implausible_fraction:.0%} of its domain"
        )
    if row.r2 is not None and row.r2 <= 0:
        notes.append("R^2 <= 0")
    if not notes:
        return ""
    return f"  ({'; '.join(notes)}{'' if row.usable else '; not auto-selected'})"


def run_table(args: argparse.Namespace) -> int:
    rows = [RubberSheet.from_table(features, group) for features, group in table_rows()]
    if args.json:
        body = []
        for row in rows:
            low, high = predicted_range(row)
            body.append(
                {
                    **row.to_mapping(),
                    "usable": row.usable,
                    "predicted_cm": [low, high],
                    "implausible_fraction": row.implausible_fraction,
                }
            )
        print(json.dumps(body, allow_nan=False))
        return 0
    print(
        f"{'features':<20} {'group':<7} {'RMSE':>6} {'R^2':>8} {'R over domain':>17}"
        "  coefficients a, b, c, ..."
    )
    for row in rows:
        coefficients = ", ".join(f"{c:.10g}" for c in row.coefficients)
        low, high = predicted_range(row)
        label = f"{'+'.join(row.features):<20} {row.group:<7}"
        span = f"{low:.0f}..{high:.0f} cm"
        print(f"{label} {row.rmse:6.2f} {row.r2:8.4f} {span:>17}  {coefficients}{_table_note(row)}")
    print(
        f"R in cm over each row's validity domain; the study measured "
        f"{MEASURABLE_RANGE_CM[0]:g}-{MEASURABLE_RANGE_CM[1]:g} cm. Rows marked 'not "
        "auto-selected' are never used by the filter (select_model)."
    )
    return 0
