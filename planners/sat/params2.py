"""The parameters of the ``sat`` 2 planner (:mod:`planners.sat.planner2`), light to import: the
planner listing reads them without loading the solvers.

A replan's work is bounded by counts, not by the clock: the mPCTSP's branch-and-bound nodes
(``route_max_nodes``) and its fixed cut rounds and heuristic exchanges, IPOPT's iterations
(``ocp_max_iter``). The wall-clock limits (``time_budget_s``, ``route_time_s``, ``ocp_time_s``)
are guards far above a replan's CPU time on a free core (about 0.2 s for one UAV, up to 2 s
for several), so the same world gives the same plans on a free core and on a loaded one, and
a campaign's scores do not depend on what else the machine runs; a stage a guard cuts short
says so (status ``time_limit``)."""

from __future__ import annotations

from dataclasses import dataclass

from planners.base import DIMENSIONLESS, PlannerParams, param
from planners.sat.params import P_IDEAL_CAP

OCP_MODES = ("separation", "on", "off")
"""When the OCP runs: for a UAV whose trail comes closer to an earlier UAV's path than
``min_separation_m`` (several UAVs), for every UAV, or never."""


@dataclass(frozen=True)
class Sat2Params(PlannerParams):
    owner = "planner 'sat'"

    dt_sim_s: float = param(
        40.0, "replanning period (Table 5.1)", "s", min=0.0, min_open=True, max=3600.0
    )
    time_budget_s: float = param(
        30.0,
        "wall-clock guard of one replan, all UAVs (the work limits end it first)",
        "s",
        min=0.0,
        min_open=True,
        max=600.0,
    )
    route_time_s: float = param(
        20.0,
        "the mPCTSP's wall-clock guard, all UAVs together (its node limit stops it first)",
        "s",
        min=0.0,
        min_open=True,
        max=600.0,
    )
    route_max_nodes: int = param(
        40, "branch-and-bound nodes the mPCTSP may explore", DIMENSIONLESS, min=1, max=1_000_000
    )
    route_rel_gap: float = param(
        0.0, "relative gap at which the mPCTSP stops; 0: exact", DIMENSIONLESS, min=0.0, max=1.0
    )
    horizon_s: float = param(
        200.0, "routing horizon: how long each route flies", "s", min=10.0, max=3600.0
    )
    due_lead_s: float = param(
        100.0,
        "an object is due when its t_ideal is within this of the time to fly to it",
        "s",
        min=0.0,
        max=3600.0,
    )
    cells_per_block: int = param(
        4, "search-belief cells along a block's side", DIMENSIONLESS, min=1, max=10
    )
    velocity_classes: int = param(
        5, "velocity bins per axis of the search belief", DIMENSIONLESS, min=1, max=15
    )
    object_speed_mps: float = param(
        3.0, "largest speed per axis of an object (Table 5.1: 3)", "m/s", min=0.0, max=50.0
    )
    belief_step_s: float = param(
        10.0, "step of the search belief's advection", "s", min=0.5, max=600.0
    )
    lost_probability: float = param(
        0.5,
        "a track below this probability of being in the FOV is searched for, not visited",
        DIMENSIONLESS,
        min=0.0,
        min_open=True,
        max=1.0,
        max_open=True,
    )
    p_ideal_cap: float = param(
        P_IDEAL_CAP,
        "cap of p_ideal (5.32)",
        DIMENSIONLESS,
        min=0.0,
        min_open=True,
        max=1.0,
        max_open=True,
    )
    t_ideal_max_s: float = param(
        600.0, "cap of an object node's t_ideal", "s", min=0.0, min_open=True, max=86400.0
    )
    t_end_s: float = param(
        100.0,
        "horizon t_end of the trail and the OCP (5.29)",
        "s",
        min=0.0,
        min_open=True,
        max=600.0,
    )
    eta_m: float = param(
        150.0, "margin eta the path may leave the area by (5.29d-e)", "m", min=0.0, max=2000.0
    )
    ocp: str = param(
        "separation",
        "refine the trails by the OCP (5.29): always, never, or to keep UAVs apart",
        choices=OCP_MODES,
    )
    ocp_time_s: float = param(
        10.0,
        "IPOPT's wall-clock guard for one UAV's OCP (its iteration limit stops it first)",
        "s",
        min=0.0,
        min_open=True,
        max=600.0,
    )
    ocp_dt_s: float = param(4.0, "interval of the OCP's time grid", "s", min=0.5, max=60.0)
    ocp_max_nodes: int = param(
        6, "nodes the OCP's NLP has room for (built once)", DIMENSIONLESS, min=1, max=50
    )
    ocp_max_iter: int = param(
        40, "IPOPT's iteration limit for the OCP", DIMENSIONLESS, min=1, max=3000
    )
    accept_radius_m: float = param(
        0.0,
        "the trail's waypoint acceptance radius; 0: the turn radius",
        "m",
        min=0.0,
        max=5000.0,
    )
    min_separation_m: float = param(
        100.0, "least distance kept between two UAVs' planned paths", "m", min=0.0, max=5000.0
    )
    path_step_s: float = param(2.0, "sampling of the flown path", "s", min=0.1, max=60.0)
    warm_start: bool = param(True, "start the mPCTSP from the previous replan's routes")

    def validate(self) -> None:
        if self.ocp_dt_s > self.t_end_s:
            self.fail(
                "ocp_dt_s", f"must be at most t_end_s ({self.t_end_s:g} s), got {self.ocp_dt_s:g}"
            )
        if self.route_time_s > self.time_budget_s:
            self.fail(
                "route_time_s",
                f"must be at most time_budget_s ({self.time_budget_s:g} s), "
                f"got {self.route_time_s:g}",
            )
