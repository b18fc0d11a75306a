"""The parameters of the ``visitation`` planner (chapter 3), light to import: the planner
listing reads them without loading the MILP solvers."""

from __future__ import annotations

from dataclasses import dataclass

from planners.base import DIMENSIONLESS, PlannerParams, param

FORMULATIONS = ("position", "mtz")
SOLVERS = ("highs", "cbc")


@dataclass(frozen=True)
class VisitationParams(PlannerParams):
    owner = "planner 'visitation'"

    tau: float = param(
        0.5,
        "weight tau of the distance term F2 against F1 (3.19a)",
        DIMENSIONLESS,
        min=0.0,
        max=1.0,
    )
    replan_period_s: float = param(
        5.0, "replanning period (Table 3.2)", "s", min=0.0, min_open=True, max=3600.0
    )
    event_based: bool = param(False, "replan at every loiter start instead (3.7.2)")
    loiter_s: float = param(
        0.0, "time the UAV circles each visited iceberg", "s", min=0.0, max=3600.0
    )
    exclude_fraction: float = param(
        0.1,
        "icebergs below this fraction of the mean sigma are left out (3.5.6)",
        DIMENSIONLESS,
        min=0.0,
        max=1.0,
    )
    time_limit_s: float = param(
        5.0, "the MILP solver's time limit", "s", min=0.0, min_open=True, max=600.0
    )
    solver: str = param("highs", "MILP solver", choices=SOLVERS)
    lost_trace_m2: float = param(
        0.0,
        "a track whose position uncertainty tr(P_pos) passes this is lost, left out; 0: never",
        "m^2",
        min=0.0,
        max=1e12,
    )
    lost_age_s: float = param(
        0.0,
        "a track not updated for longer than this is lost, left out; 0: never",
        "s",
        min=0.0,
        max=86400.0,
    )
    formulation: str = param(
        "position", "MILP formulation: arcs by position, or MTZ (3.14)-(3.19)", choices=FORMULATIONS
    )
