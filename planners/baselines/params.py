"""The parameters of the base cases (5.7.2) and the perfect-information case (5.7.3)."""

from __future__ import annotations

from dataclasses import dataclass

from planners.base import DIMENSIONLESS, PlannerParams, param


@dataclass(frozen=True)
class LanesParams(PlannerParams):
    """The patrols along parallel lanes (lawnmower, loop)."""

    lane_spacing_m: float = param(
        0.0, "distance between lanes; 0: two FOV radii", "m", min=0.0, max=10000.0
    )
    inset_m: float = param(
        0.0,
        "distance of the lanes' ends from the area's edge; 0: one FOV radius",
        "m",
        min=0.0,
        max=10000.0,
    )


@dataclass(frozen=True)
class LawnmowerParams(LanesParams):
    owner = "planner 'lawnmower'"


@dataclass(frozen=True)
class LoopParams(LanesParams):
    owner = "planner 'loop'"


@dataclass(frozen=True)
class RandomParams(PlannerParams):
    owner = "planner 'random'"

    give_up_s: float = param(
        50.0,
        "a waypoint not reached after this long is renewed (5.7.2)",
        "s",
        min=0.0,
        min_open=True,
        max=3600.0,
    )


@dataclass(frozen=True)
class OracleParams(PlannerParams):
    owner = "planner 'oracle'"

    dt_sim_s: float = param(
        40.0, "replanning period (Table 5.1)", "s", min=0.0, min_open=True, max=3600.0
    )
    exact_max: int = param(
        8, "up to this many objects every visiting order is tried", DIMENSIONLESS, min=0, max=9
    )
    beam_width: int = param(
        5000,
        "partial orders kept per level beyond exact_max (beam search)",
        DIMENSIONLESS,
        min=1,
        max=100_000,
    )
    t_last_max_s: float = param(
        1800.0,
        "cap of t_last, the time an estimate stays within the FOV",
        "s",
        min=0.0,
        min_open=True,
        max=86400.0,
    )
    eta_m: float = param(
        150.0, "margin the meeting points may leave the area by", "m", min=0.0, max=2000.0
    )
