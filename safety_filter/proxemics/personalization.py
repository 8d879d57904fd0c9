"""Personalized comfortable distance: the rubber-sheet model of Camara et al. (IROS 2025).

A rubber sheet is a degree-2 polynomial of the user's features, fitted by least squares:

    R = a + b x1 + c x2 + d x1^2 + e x1 x2 + f x2^2                     (two features)

with the terms in scikit-learn's ``PolynomialFeatures(degree=2)`` order over the features in the
order the row names them (1, x1, x2, x3, x1^2, x1 x2, x1 x3, x2^2, x2 x3, x3^2 for three).

Units at this module's boundary are the paper's: theta [deg], height [cm], age [years], R [cm].
The SI helpers (:meth:`RubberSheet.predict_for`, :func:`comfortable_stop_distance`) take and return
metres and radians.

Angle convention (docs/model.md section 6): the study robot approached a participant facing forward
from theta = 225 deg (A) to -45 deg (G); 90 deg is straight ahead. For a robot at bearing ``beta``
[rad] in the person's facing frame (0 straight ahead, counter-clockwise positive, so +pi/2 is the
person's left) ``theta = 90 deg + degrees(beta)``: 0 deg is the person's right, 180 deg their left.
Bearings are wrapped to [-pi, pi) first, so directly behind maps to -90 deg (then clamped to -45).

Validity domain (Table I was fitted on it): height 155-187 cm, age 19-53 years, theta -45..225 deg.
Outside it inputs are clamped with a :class:`~safety_filter.exceptions.DomainWarning` (or rejected
with ``strict=True``). The study measured distances between 15 cm and 260 cm (the robot started
2.6 m away and could not come closer than 15 cm).
"""

from __future__ import annotations

import itertools
import math
import sys
import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
import tomli_w
from numpy.typing import ArrayLike, NDArray

from ..exceptions import ConfigError, DomainWarning, InvalidInputError
from ..types import Person
from .params import GOLDEN_RATIO

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10 (tomli is a core dependency there)
    import tomli as tomllib

#: Feature names and their units at this module's boundary.
FEATURE_UNITS: dict[str, str] = {"theta": "deg", "height": "cm", "age": "years"}

#: Validity domain of the paper's Table I (the study's participants and approach angles).
PAPER_DOMAIN: dict[str, tuple[float, float]] = {
    "theta": (-45.0, 225.0),
    "height": (155.0, 187.0),
    "age": (19.0, 53.0),
}

#: Distances the study could measure [cm]: stop no closer than 15 cm, start 260 cm away.
MEASURABLE_RANGE_CM: tuple[float, float] = (15.0, 260.0)

#: A row whose predictions leave :data:`MEASURABLE_RANGE_CM` on more than this fraction of a grid
#: over its validity domain is not used by :func:`select_model` (see :attr:`RubberSheet.usable`).
IMPLAUSIBLE_FRACTION_LIMIT: float = 0.05

GROUPS: tuple[str, ...] = ("whole", "female", "male")

# Table I of the paper: (features, group) -> (coefficients a..k, RMSE [cm], R^2).
_TABLE_I: dict[tuple[tuple[str, ...], str], tuple[tuple[float, ...], float, float]] = {
    # Eq. 3 prints the intercept with more digits (53.87230) than the table (53.87).
    (("theta",), "whole"): ((53.8723, -0.1124, 4.46e-4), 27.79, -0.0373),
    (("theta", "age"), "whole"): (
        (10.13, -0.112, 2.867, 4.49e-4, 1.869e-6, -0.0429),
        27.29,
        -0.0002,
    ),
    (("theta", "height"), "whole"): (
        (-3212.73, -0.4901, 38.185, 3.6e-4, 2.3e-3, -0.111),
        24.73,
        0.1787,
    ),
    (("age", "height"), "whole"): (
        (-4249.33, 12.85, 48.30, -0.016, -0.0736, -0.134),
        25.07,
        0.1555,
    ),
    (("theta",), "female"): ((58.33, -0.076, 5.7e-5), 26.49, -0.0945),
    (("theta", "height"), "female"): (
        (-2783.62, -0.4496, 32.023, 1.4e-4, 2.23e-3, -0.08959),
        21.32,
        0.2911,
    ),
    (("theta", "height", "age"), "female"): (
        (-3616.31, -0.479, 38.12, 24.09, 1.62e-4, 2.73e-3, -1.8e-3, -0.096, -0.136, -0.029),
        18.98,
        0.4383,
    ),
    (("age", "height"), "female"): (
        (-3613.43, 23.82, 37.78, -0.022, -0.13, -0.094),
        18.51,
        0.4654,
    ),
    (("theta",), "male"): ((47.21, -8.47e-2, 4.26e-4), 26.87, -0.1025),
    (("theta", "height"), "male"): (
        (8451.94, -0.356, -93.43, 3.8e-4, 1.5e-3, 0.259),
        22.66,
        0.2156,
    ),
    (("theta", "height", "age"), "male"): (
        (34962.36, 0.165, -215.7, -1241.81, 2.3e-4, 1.5e-3, -0.0197, 0.2228, 5.42, 5.3),
        22.14,
        0.2513,
    ),
    (("age", "height"), "male"): (
        (33728.74, -1197.23, -207.87, 4.92, 5.27, 0.212),
        21.74,
        0.2786,
    ),
}


def table_rows() -> list[tuple[tuple[str, ...], str]]:
    """The (features, group) keys of Table I, in the paper's order."""
    return list(_TABLE_I)


def term_names(features: Sequence[str]) -> list[str]:
    """Names of the design-matrix columns, e.g. ``["1", "theta", "height", "theta^2", ...]``.

    The order is scikit-learn's ``PolynomialFeatures(degree=2)``: the constant, the features, then
    the products ``x_i x_j`` for i <= j in lexicographic order (combinations with replacement).
    """
    names = ["1", *features]
    for i, j in itertools.combinations_with_replacement(range(len(features)), 2):
        names.append(f"{features[i]}^2" if i == j else f"{features[i]}*{features[j]}")
    return names


def design_matrix(columns: Sequence[ArrayLike]) -> NDArray[np.float64]:
    """The degree-2 design matrix (..., n_terms) of ``columns`` (one array per feature)."""
    arrays = np.broadcast_arrays(*[np.asarray(c, dtype=float) for c in columns])
    terms = [np.ones_like(arrays[0]), *arrays]
    for i, j in itertools.combinations_with_replacement(range(len(arrays)), 2):
        terms.append(arrays[i] * arrays[j])
    return np.stack(terms, axis=-1)


def _config_number(name: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
        raise ConfigError(f"rubber-sheet {name}: expected a number, got {value!r}")
    if not math.isfinite(value):
        raise ConfigError(f"rubber-sheet {name}: must be finite, got {value}")
    return float(value)


def _check_features(features: Iterable[str]) -> tuple[str, ...]:
    if isinstance(features, str):
        raise ConfigError(f"features must be a sequence of names, got the string {features!r}")
    names = tuple(features)
    if not names:
        raise ConfigError("a rubber sheet needs at least one feature")
    unknown = [n for n in names if n not in FEATURE_UNITS]
    if unknown:
        raise ConfigError(f"unknown features {unknown}; expected some of {list(FEATURE_UNITS)}")
    if len(set(names)) != len(names):
        raise ConfigError(f"repeated feature in {names}")
    return names


@dataclass(frozen=True)
class FitReport:
    """Metrics of :meth:`RubberSheet.fit` (paper Eq. 5-6), distances in [cm].

    ``test_*`` are None when no test set was held out (``test_fraction=0``).
    """

    n_train: int
    n_test: int
    train_rmse: float
    train_r2: float
    test_rmse: float | None
    test_r2: float | None


def rmse(y: ArrayLike, y_hat: ArrayLike) -> float:
    """Root mean square error, paper Eq. 5 (units of y)."""
    diff = np.asarray(y, dtype=float) - np.asarray(y_hat, dtype=float)
    return float(np.sqrt(np.mean(diff**2)))


def r_squared(y: ArrayLike, y_hat: ArrayLike) -> float:
    """Coefficient of determination, paper Eq. 6 (1 - SS_res / SS_tot; NaN if y is constant)."""
    y = np.asarray(y, dtype=float)
    ss_res = float(np.sum((y - np.asarray(y_hat, dtype=float)) ** 2))
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    return 1.0 - ss_res / ss_tot if ss_tot > 0 else math.nan


@dataclass(frozen=True)
class RubberSheet:
    """One row of a rubber-sheet table: a degree-2 polynomial R(features) [cm].

    Attributes:
        features: feature names in term order, from "theta" [deg], "height" [cm], "age" [years].
        group: population the row was fitted on ("whole", "female", "male" or a custom name).
        coefficients: a, b, c, ... in :func:`term_names` order (R in [cm]).
        rmse: test RMSE [cm] (Table I, or :meth:`fit`'s test set), None if unknown.
        r2: test R^2, None if unknown.
        domain: validity interval per feature, in feature units.
    """

    features: tuple[str, ...]
    group: str
    coefficients: tuple[float, ...]
    rmse: float | None = None
    r2: float | None = None
    domain: Mapping[str, tuple[float, float]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "features", _check_features(self.features))
        coefficients = tuple(_config_number("coefficients", c) for c in self.coefficients)
        for name in ("rmse", "r2"):
            value = getattr(self, name)
            set_(self, name, None if value is None else _config_number(name, value))
        expected = len(term_names(self.features))
        if len(coefficients) != expected:
            raise ConfigError(
                f"rubber sheet over {self.features} needs {expected} coefficients "
                f"({', '.join(term_names(self.features))}), got {len(coefficients)}"
            )
        set_(self, "coefficients", coefficients)
        domain = {name: PAPER_DOMAIN[name] for name in self.features}
        for name, bounds in dict(self.domain).items():
            if name not in self.features:
                raise ConfigError(f"domain given for {name!r}, not a feature of {self.features}")
            if not isinstance(bounds, (list, tuple)) or len(bounds) != 2:
                raise ConfigError(f"domain of {name!r} must be [lo, hi], got {bounds!r}")
            lo, hi = (_config_number(f"domain of {name!r}", b) for b in bounds)
            if lo > hi:
                raise ConfigError(f"domain of {name!r} must have lo <= hi, got {bounds}")
            domain[name] = (lo, hi)
        set_(self, "domain", domain)

    @classmethod
    def from_table(cls, features: Sequence[str], group: str = "whole") -> RubberSheet:
        """The paper's Table I row for ``features`` (e.g. ``("theta", "height")``) and ``group``."""
        key = (tuple(features), group)
        if key not in _TABLE_I:
            available = ", ".join(f"{'+'.join(f)}/{g}" for f, g in _TABLE_I)
            raise ConfigError(
                f"Table I has no row for features {tuple(features)} and group {group!r}; "
                f"available rows: {available}"
            )
        coefficients, rmse_cm, r2 = _TABLE_I[key]
        return cls(key[0], group, coefficients, rmse_cm, r2)

    @property
    def term_names(self) -> list[str]:
        """Names of the polynomial terms, in coefficient order."""
        return term_names(self.features)

    def predict(self, *, strict: bool = False, warn: bool = True, **features: ArrayLike):
        """R [cm] for ``features`` given by name in the paper's units; vectorised (broadcast).

        Inputs outside :attr:`domain` are clamped (with a DomainWarning when ``warn``; the
        filter's control loop clamps silently), or raise InvalidInputError when ``strict``.
        Non-finite inputs always raise. Scalars give a float.
        """
        missing = [n for n in self.features if n not in features]
        extra = [n for n in features if n not in self.features]
        if missing or extra:
            raise InvalidInputError(
                ",".join(missing or extra),
                f"this row takes exactly {self.features}"
                + (f"; missing {missing}" if missing else f"; unexpected {extra}"),
            )
        columns = []
        for name in self.features:
            columns.append(self._in_domain(name, features[name], strict, warn))
        value = design_matrix(columns) @ np.asarray(self.coefficients)
        return float(value) if np.ndim(value) == 0 else value

    def _in_domain(
        self, name: str, value: ArrayLike, strict: bool, warn: bool
    ) -> NDArray[np.float64]:
        array = np.asarray(value, dtype=float)
        if not np.all(np.isfinite(array)):
            raise InvalidInputError(name, "must be finite")
        lo, hi = self.domain[name]
        if np.any((array < lo) | (array > hi)):
            message = f"outside the validity domain [{lo:g}, {hi:g}] {FEATURE_UNITS[name]}"
            if strict:
                raise InvalidInputError(name, message)
            if warn:
                warnings.warn(f"{name} {message}; clamped", DomainWarning, stacklevel=3)
            array = np.clip(array, lo, hi)
        return array

    def predict_for(
        self, person: Person, robot_bearing: float, *, strict: bool = False, warn: bool = True
    ) -> float:
        """Comfortable distance [m] for ``person`` with the robot at ``robot_bearing`` [rad].

        ``robot_bearing`` is the robot's bearing in the person's facing frame (0 straight ahead,
        counter-clockwise positive); theta = 90 deg + the bearing in degrees (module docstring).
        The person must carry the attributes the row needs (height_cm, age).
        """
        values: dict[str, float] = {}
        for name in self.features:
            if name == "theta":
                values[name] = bearing_to_theta(robot_bearing)
                continue
            attribute = "height_cm" if name == "height" else name
            value = getattr(person, attribute)
            if value is None:
                raise InvalidInputError(
                    f"Person.{attribute}", f"needed by the rubber-sheet row {self.features}"
                )
            values[name] = value
        return self.predict(strict=strict, warn=warn, **values) / 100.0

    @cached_property
    def implausible_fraction(self) -> float:
        """Fraction of a grid over :attr:`domain` where R leaves :data:`MEASURABLE_RANGE_CM`.

        The paper prints large coefficients to a few digits; for some rows (the male rows with age)
        the rounding alone moves R by tens of cm and the predictions swing from negative to tens of
        metres inside the domain.
        """
        axes = [np.linspace(*self.domain[name], 25) for name in self.features]
        grid = np.meshgrid(*axes, indexing="ij")
        values = design_matrix([g.ravel() for g in grid]) @ np.asarray(self.coefficients)
        lo, hi = MEASURABLE_RANGE_CM
        return float(np.mean((values < lo) | (values > hi)))

    @property
    def usable(self) -> bool:
        """True when the row explains more than a constant would (R^2 > 0, or unknown) and its
        predictions stay plausible (:attr:`implausible_fraction` <= the limit)."""
        explains = self.r2 is None or self.r2 > 0.0
        return explains and self.implausible_fraction <= IMPLAUSIBLE_FRACTION_LIMIT

    @classmethod
    def fit(
        cls,
        samples: Mapping[str, ArrayLike],
        features: Sequence[str],
        *,
        group: str = "custom",
        test_fraction: float = 0.3,
        seed: int = 0,
    ) -> tuple[RubberSheet, FitReport]:
        """Least-squares fit on the degree-2 design matrix, with a held-out test set.

        Args:
            samples: columns by name: each feature of ``features`` in its unit and "distance"
                (the measured comfortable distance R [cm]), equal lengths.
            features: the row's features in term order.
            group: a name for the population.
            test_fraction: share held out for the test metrics (paper: 0.3); the test set has
                ceil(test_fraction * n) samples, drawn with ``numpy.random.default_rng(seed)``.
        Returns:
            The fitted row (its rmse/r2 are the test metrics, or the training ones without a test
            set; its domain spans the training data) and a :class:`FitReport`.
        """
        names = _check_features(features)
        if not 0.0 <= test_fraction < 1.0:
            raise InvalidInputError("test_fraction", f"must lie in [0, 1), got {test_fraction}")
        columns = {}
        for name in (*names, "distance"):
            if name not in samples:
                raise InvalidInputError(name, "column missing from the samples")
            column = np.asarray(samples[name], dtype=float).ravel()
            if not np.all(np.isfinite(column)):
                raise InvalidInputError(name, "must be finite")
            columns[name] = column
        n = len(columns["distance"])
        if any(len(c) != n for c in columns.values()):
            raise InvalidInputError("samples", "columns have different lengths")
        n_test = math.ceil(test_fraction * n)
        n_terms = len(term_names(names))
        if n - n_test < n_terms:
            raise InvalidInputError(
                "samples", f"{n - n_test} training samples, need at least {n_terms}"
            )
        order = np.random.default_rng(seed).permutation(n)
        test, train = order[:n_test], order[n_test:]
        x = design_matrix([columns[name] for name in names])
        y = columns["distance"]
        # Scale each column to unit norm: heights^2 ~ 3e4 next to a constant column.
        scale = np.linalg.norm(x[train], axis=0)
        scale[scale == 0] = 1.0
        solution, _, rank, _ = np.linalg.lstsq(x[train] / scale, y[train], rcond=None)
        if rank < n_terms:
            raise InvalidInputError("samples", "features do not vary enough to fit every term")
        coefficients = solution / scale
        fitted = x @ coefficients
        train_rmse, train_r2 = rmse(y[train], fitted[train]), r_squared(y[train], fitted[train])
        test_rmse = rmse(y[test], fitted[test]) if n_test else None
        test_r2 = r_squared(y[test], fitted[test]) if n_test else None
        report = FitReport(len(train), n_test, train_rmse, train_r2, test_rmse, test_r2)
        domain = {name: (float(columns[name].min()), float(columns[name].max())) for name in names}
        sheet = cls(
            names,
            group,
            tuple(coefficients),
            test_rmse if n_test else train_rmse,
            test_r2 if n_test else train_r2,
            domain,
        )
        return sheet, report

    def to_mapping(self) -> dict[str, object]:
        """A plain dict (the TOML file's content)."""
        body: dict[str, object] = {
            "features": list(self.features),
            "group": self.group,
            "coefficients": list(self.coefficients),
        }
        if self.rmse is not None:
            body["rmse_cm"] = self.rmse
        if self.r2 is not None:
            body["r2"] = self.r2
        body["domain"] = {name: list(bounds) for name, bounds in self.domain.items()}
        return body

    @classmethod
    def from_mapping(cls, body: Mapping[str, object]) -> RubberSheet:
        """Inverse of :meth:`to_mapping` (e.g. a ``[personalization]`` table of a config)."""
        known = {"features", "group", "coefficients", "rmse_cm", "r2", "domain"}
        unknown = set(body) - known
        if unknown:
            raise ConfigError(f"unknown rubber-sheet keys {sorted(unknown)}")
        for key in ("features", "coefficients"):
            if key not in body:
                raise ConfigError(f"rubber-sheet row is missing {key!r}")
        features, coefficients = body["features"], body["coefficients"]
        domain, group = body.get("domain", {}), body.get("group", "custom")
        if not isinstance(features, list) or not isinstance(coefficients, list):
            raise ConfigError("rubber-sheet features and coefficients must be lists")
        if not isinstance(domain, Mapping) or not isinstance(group, str):
            raise ConfigError("rubber-sheet domain must be a table and group a string")
        return cls(
            tuple(features),
            group,
            tuple(coefficients),
            body.get("rmse_cm"),  # type: ignore[arg-type]
            body.get("r2"),  # type: ignore[arg-type]
            dict(domain),
        )

    def save(self, path: str | Path) -> None:
        """Write the row as a small TOML file (loaded by :meth:`load`)."""
        header = (
            "# Rubber-sheet row: R [cm] = coefficients . terms\n"
            "# units: theta [deg], height [cm], age [years]\n"
            f"# terms: {', '.join(self.term_names)}\n"
        )
        Path(path).write_text(header + tomli_w.dumps(self.to_mapping()), encoding="utf-8")

    @classmethod
    def load(cls, path: str | Path) -> RubberSheet:
        """Read a row written by :meth:`save` (ConfigError if malformed)."""
        try:
            body = tomllib.loads(Path(path).read_text(encoding="utf-8"))
        except (OSError, tomllib.TOMLDecodeError) as err:
            raise ConfigError(f"cannot read rubber-sheet file {path}: {err}") from err
        return cls.from_mapping(body)


def bearing_to_theta(robot_bearing: float) -> float:
    """The paper's approach angle theta [deg] for a robot bearing [rad] in the facing frame.

    theta = 90 + degrees(bearing wrapped to [-pi, pi)); straight ahead is 90 deg.
    """
    bearing = float(robot_bearing)
    if not math.isfinite(bearing):
        raise InvalidInputError("robot_bearing", f"must be finite, got {bearing}")
    wrapped = (bearing + math.pi) % (2.0 * math.pi) - math.pi
    return 90.0 + math.degrees(wrapped)


def select_model(person: Person) -> RubberSheet | None:
    """The Table I row to use for ``person``, or None when no row is worth using.

    Candidates are the rows of the person's gender (when known), then the "whole" rows, whose
    features other than theta the person carries (height_cm, age). Among the :attr:`usable
    <RubberSheet.usable>` ones the first group wins, then the most features, then the higher R^2.
    Rows with R^2 <= 0 (theta alone, theta+age) predict worse than a constant and are never
    chosen, nor are the male rows with age whose printed coefficients give implausible distances;
    so a person with no height returns None (the caller falls back to the zone rule).
    """
    known = {"theta"}
    if person.height_cm is not None:
        known.add("height")
    if person.age is not None:
        known.add("age")
    groups = [person.gender, "whole"] if person.gender is not None else ["whole"]
    for group in groups:
        candidates = [
            _table_row(features, group)
            for features, row_group in _TABLE_I
            if row_group == group and set(features) <= known
        ]
        usable = [row for row in candidates if row.usable]
        if usable:
            return max(usable, key=lambda row: (len(row.features), row.r2 or 0.0))
    return None


_ROW_CACHE: dict[tuple[tuple[str, ...], str], RubberSheet] = {}


def _table_row(features: tuple[str, ...], group: str) -> RubberSheet:
    key = (features, group)
    if key not in _ROW_CACHE:
        _ROW_CACHE[key] = RubberSheet.from_table(features, group)
    return _ROW_CACHE[key]


#: Clearance the comfortable stop distance keeps beyond the safety distance by default [m].
STOP_CLEARANCE = 0.05


def stop_distance_terms(
    person: Person,
    robot_bearing: float,
    *,
    model: RubberSheet | None = None,
    phi: float = GOLDEN_RATIO,
    warn: bool = True,
) -> tuple[float, float]:
    """The preferred stop distance for an engaged ``person`` as ``offset + factor * d_safety``:
    (rubber-sheet prediction [m], 0) when a row applies (``model``, else :func:`select_model`),
    else (0, (1 + phi) / 2), the middle of the physical-interaction zone.

    Split from :func:`comfortable_stop_distance` so the filter's per-tick casadi function can
    apply it to the safety distance it computes. ``robot_bearing`` as there [rad]; ``warn``:
    warn when an attribute is clamped to the row's domain (the control loop clamps silently).
    """
    if not (math.isfinite(phi) and phi > 1.0):
        raise InvalidInputError("phi", f"must be finite and > 1, got {phi}")
    row = model if model is not None else select_model(person)
    if row is None:
        bearing_to_theta(robot_bearing)  # validates the bearing on every path
        return 0.0, (1.0 + phi) / 2.0
    return row.predict_for(person, robot_bearing, warn=warn), 0.0


def comfortable_stop_distance(
    person: Person,
    robot_bearing: float,
    d_safety: float,
    *,
    model: RubberSheet | None = None,
    margin: float = STOP_CLEARANCE,
    phi: float = GOLDEN_RATIO,
) -> float:
    """Distance [m] at which the robot should stop in front of an engaged ``person``.

    The rubber-sheet prediction (``model``, else :func:`select_model`) when one applies to the
    person's attributes; otherwise the middle of the physical-interaction zone,
    ``d_safety * (1 + phi) / 2`` (:func:`stop_distance_terms`). Never below
    ``d_safety + margin``.

    Args:
        person: the person to approach (height_cm, age, gender used when known).
        robot_bearing: the robot's bearing in the person's facing frame [rad] (0 ahead, CCW).
        d_safety: the person's safety distance [m] (Eq. 1), same reference points as the result.
        model: a specific row to use instead of :func:`select_model`.
        margin: clearance kept beyond the safety distance [m].
        phi: zone ratio (Eq. 2).
    """
    for name, value in (("d_safety", d_safety), ("margin", margin)):
        if not (math.isfinite(value) and value >= 0.0):
            raise InvalidInputError(name, f"must be finite and >= 0, got {value}")
    offset, factor = stop_distance_terms(person, robot_bearing, model=model, phi=phi)
    return max(offset + factor * d_safety, d_safety + margin)


__all__ = [
    "FEATURE_UNITS",
    "GROUPS",
    "IMPLAUSIBLE_FRACTION_LIMIT",
    "MEASURABLE_RANGE_CM",
    "PAPER_DOMAIN",
    "STOP_CLEARANCE",
    "FitReport",
    "RubberSheet",
    "bearing_to_theta",
    "comfortable_stop_distance",
    "design_matrix",
    "r_squared",
    "rmse",
    "select_model",
    "stop_distance_terms",
    "table_rows",
    "term_names",
]
