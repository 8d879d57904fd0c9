"""Safety distance (paper Eq. 1, Algorithm 1) and golden-ratio comfort zones (Eq. 2).

Distances are measured from the robot's sensor origin to the person's centroid, in [m].
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..arithmetic import NUMPY, Arithmetic
from ..exceptions import InvalidInputError
from .params import GOLDEN_RATIO, ProxemicParams

#: Zone names from the inside out; index i is the zone ending at boundary i, "public" is beyond.
ZONE_NAMES: tuple[str, ...] = (
    "safety",
    "physical_interaction",
    "near_social",
    "middle_social",
    "distant_social",
    "public",
)


def _finite_array(name: str, value: ArrayLike) -> NDArray[np.float64]:
    array = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(array)):
        raise InvalidInputError(name, "must be finite")
    return array


def _abs_bearing(alpha: ArrayLike) -> NDArray[np.float64]:
    """|alpha| wrapped to [0, pi] [rad]."""
    return np.abs(np.angle(np.exp(1j * _finite_array("alpha", alpha))))


def _scalar_or_array(array: NDArray[np.float64]):
    return float(array) if array.ndim == 0 else array


def safety_distance(
    v_rel: ArrayLike,
    *,
    t1: float = 0.15,
    t2: float = 1.0,
    r_p: float = 0.45,
    robot_size: float = 0.0,
    f_v: float = 1.0,
    r_bbox: float | None = None,
):
    """Eq. 1: ``d_safety = v_rel * f_v * (t1 + t2) + max(r_p, r_bbox) + robot_size`` [m].

    Args:
        v_rel: the person's closing speed towards the robot [m/s]; negative values count as 0.
            Scalars give a float, arrays an array of the same shape.
        t1: reaction time [s]. t2: stopping time [s].
        r_p: default body radius [m]. r_bbox: bounding-box radius [m], used only when larger.
        robot_size: sensor origin to the robot's leading edge [m].
        f_v: velocity factor in [0, 1].
    """
    speed = np.maximum(_finite_array("v_rel", v_rel), 0.0)
    for name, value in (("t1", t1), ("t2", t2), ("r_p", r_p), ("robot_size", robot_size)):
        if not math.isfinite(value) or value < 0:
            raise InvalidInputError(name, f"must be finite and >= 0, got {value}")
    if not 0.0 <= f_v <= 1.0:
        raise InvalidInputError("f_v", f"must lie in [0, 1], got {f_v}")
    r_min = r_p if r_bbox is None or r_bbox <= r_p else r_bbox
    return _scalar_or_array(_eq1(speed, r_min, f_v=f_v, t1=t1, t2=t2, robot_size=robot_size))


def _eq1(closing, r_min, *, f_v: float, t1: float, t2: float, robot_size: float):
    """Eq. 1 itself, unchecked, over any arithmetic: closing speed [m/s] and body radius [m]."""
    return closing * f_v * (t1 + t2) + r_min + robot_size


def comfort_zones(d_safety: float, *, count: int = 5, phi: float = GOLDEN_RATIO) -> NDArray:
    """Eq. 2: the zone boundaries ``d_safety * phi**i`` for i = 0..count-1 [m]."""
    if not math.isfinite(d_safety) or d_safety < 0:
        raise InvalidInputError("d_safety", f"must be finite and >= 0, got {d_safety}")
    if count < 1:
        raise InvalidInputError("count", f"must be >= 1, got {count}")
    if not (math.isfinite(phi) and phi > 1.0):
        raise InvalidInputError("phi", f"must be finite and > 1, got {phi}")
    return d_safety * phi ** np.arange(count, dtype=float)


def comfort_boundary(
    d_safety, scale=1.0, phi: float = GOLDEN_RATIO, arithmetic: Arithmetic = NUMPY
):
    """The near-social (comfort) boundary of Eq. 2, ``phi^2 d_safety`` [m], with its extent
    scaled by a habituation ``scale`` in (1/phi^2, 1] (:mod:`~safety_filter.habituation`;
    1 = the paper's), never inside ``d_safety`` itself. Over any arithmetic."""
    return arithmetic.maximum(scale * phi**2 * d_safety, d_safety)


def direction_factor(alpha: ArrayLike, *, f_lateral: float = 0.2, f_rear: float = 0.0):
    """Direction factor k(alpha) of a moving person's zones (docs/model.md section 3).

    ``alpha`` is the robot's bearing in the person's motion frame [rad] (0 straight ahead).
    k is 1 ahead, ``f_lateral`` abeam and ``f_rear`` behind, linear in |alpha| in between, and
    never below ``max(cos(alpha), 0)``: the stretched zone always covers the person's actual
    closing speed towards a robot at that bearing (the linear rule alone would undercut it
    between 0 and 90 degrees).
    """
    k = direction_factor_abs(_abs_bearing(alpha), f_lateral, f_rear)
    return _scalar_or_array(np.asarray(k))


def direction_factor_abs(
    abs_alpha, f_lateral: float, f_rear: float, arithmetic: Arithmetic = NUMPY
):
    """k of :func:`direction_factor` from |alpha| in [0, pi] [rad], unchecked, over any
    arithmetic (the per-tick function uses it with casadi). k <= k(0) = 1 when f_lateral and
    f_rear are at most 1."""
    half = math.pi / 2
    front = 1.0 + (f_lateral - 1.0) * abs_alpha / half
    rear = f_lateral + (f_rear - f_lateral) * (abs_alpha - half) / half
    linear = arithmetic.where(abs_alpha <= half, front, rear)
    return arithmetic.maximum(linear, arithmetic.maximum(arithmetic.cos(abs_alpha), 0.0))


def safety_distance_towards(
    speed, abs_alpha, r_min, params: ProxemicParams, arithmetic: Arithmetic = NUMPY
):
    """Eq. 1 towards |bearing| ``abs_alpha`` [rad, in [0, pi]] of a person moving at ``speed``
    [m/s] with body radius ``r_min`` = max(r_p, r_bbox) [m]: the human term uses
    ``speed * k(alpha)``. Unchecked, over any arithmetic: the one formula the filter, the
    plots and the metrics evaluate."""
    k = direction_factor_abs(abs_alpha, params.f_lateral, params.f_rear, arithmetic)
    return safety_distance_closing(speed * k, r_min, params)


def safety_distance_closing(closing, r_min, params: ProxemicParams):
    """Eq. 1 of a person closing at ``closing`` [m/s] (speed times the direction factor) with
    body radius ``r_min`` [m], unchecked, over any arithmetic."""
    return _eq1(
        closing, r_min, f_v=params.f_v, t1=params.t1, t2=params.t2, robot_size=params.robot_size
    )


def directional_safety_distance(
    person_speed: ArrayLike,
    alpha: ArrayLike,
    params: ProxemicParams,
    r_bbox: ArrayLike | None = None,
):
    """Safety distance towards bearing ``alpha`` [rad] of a person moving at ``person_speed`` [m/s].

    The human term of Eq. 1 uses ``person_speed * k(alpha)`` (see :func:`direction_factor`).
    ``r_bbox`` [m] (scalar or array broadcastable with the others, NaN = unknown) replaces r_p
    when larger. Vectorised; returns [m].
    """
    speed = np.maximum(_finite_array("person_speed", person_speed), 0.0)
    r_min = np.full(np.shape(speed), params.r_p) if r_bbox is None else np.fmax(r_bbox, params.r_p)
    d = safety_distance_towards(speed, _abs_bearing(alpha), r_min, params)
    return _scalar_or_array(np.asarray(d, dtype=float))


def classify_zone(distance: ArrayLike, d_safety: ArrayLike, *, phi: float = GOLDEN_RATIO):
    """Name of the zone a point at ``distance`` [m] lies in, given the safety distance [m].

    ``d_safety`` may be direction dependent (from :func:`directional_safety_distance`), which
    makes the classification depend on the bearing. A point exactly on a boundary belongs to
    the inner zone. Scalars give a str, arrays an array of str.
    """
    dist = _finite_array("distance", distance)
    safety = _finite_array("d_safety", d_safety)
    index = zone_index(dist, safety, phi=phi)
    names = np.asarray(ZONE_NAMES, dtype=object)[index]
    return str(names) if np.ndim(names) == 0 else names


def zone_index(distance: ArrayLike, d_safety: ArrayLike, *, phi: float = GOLDEN_RATIO):
    """Index into :data:`ZONE_NAMES` of the zone at ``distance`` [m] (vectorised)."""
    dist = np.asarray(distance, dtype=float)
    safety = np.asarray(d_safety, dtype=float)
    boundaries = safety[..., None] * phi ** np.arange(len(ZONE_NAMES) - 1, dtype=float)
    return np.sum(dist[..., None] > boundaries, axis=-1)
