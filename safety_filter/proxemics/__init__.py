"""The golden-ratio dynamic proxemic model (Spurny et al. 2025) and rubber-sheet personalization.

Public names: :func:`safety_distance`, :func:`comfort_zones`, :data:`ZONE_NAMES`,
:func:`classify_zone`, :func:`direction_factor`, :func:`directional_safety_distance`,
:func:`speed_limit`, :class:`ProxemicParams`, :data:`GOLDEN_RATIO`; personalization:
:class:`RubberSheet`, :func:`select_model`, :func:`comfortable_stop_distance`.
"""

from .params import GOLDEN_RATIO, PAPER_ROBOT_SIZE, ProxemicParams
from .personalization import (
    FitReport,
    RubberSheet,
    bearing_to_theta,
    comfortable_stop_distance,
    select_model,
)
from .speed_field import PeopleArrays, motion_heading, person_fields, speed_limit
from .zones import (
    ZONE_NAMES,
    classify_zone,
    comfort_zones,
    direction_factor,
    directional_safety_distance,
    safety_distance,
    zone_index,
)

__all__ = [
    "GOLDEN_RATIO",
    "PAPER_ROBOT_SIZE",
    "ZONE_NAMES",
    "FitReport",
    "PeopleArrays",
    "ProxemicParams",
    "RubberSheet",
    "bearing_to_theta",
    "classify_zone",
    "comfort_zones",
    "comfortable_stop_distance",
    "direction_factor",
    "directional_safety_distance",
    "motion_heading",
    "person_fields",
    "safety_distance",
    "select_model",
    "speed_limit",
    "zone_index",
]
