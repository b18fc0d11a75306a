"""Planners as the core sees them: the plug-in contract and the registry that finds them."""

from sat_replay.planning.contract import (
    Planner,
    PlannerFactory,
    PlannerParameterError,
    PlannerParams,
)

__all__ = ["Planner", "PlannerFactory", "PlannerParameterError", "PlannerParams"]
