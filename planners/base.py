"""The planner contract, re-exported from the core (:mod:`sat_replay.planning.contract`,
:mod:`sat_replay.params`) so a planner package needs one import."""

from sat_replay.params import DIMENSIONLESS, param
from sat_replay.planning.contract import (
    LazyFactory,
    Planner,
    PlannerFactory,
    PlannerParameterError,
    PlannerParams,
)

__all__ = [
    "DIMENSIONLESS",
    "LazyFactory",
    "Planner",
    "PlannerFactory",
    "PlannerParameterError",
    "PlannerParams",
    "param",
]
