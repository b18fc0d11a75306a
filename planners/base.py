"""The planner contract, re-exported from the core (:mod:`sat_replay.planning.contract`) so a
planner package needs one import."""

from sat_replay.planning.contract import (
    Planner,
    PlannerFactory,
    PlannerParameterError,
    take_params,
)

__all__ = ["Planner", "PlannerFactory", "PlannerParameterError", "take_params"]
