"""The parameters of the ``sat`` planner (chapter 5, Fig. 5.4), light to import: the planner
listing reads them without loading the solvers."""

from __future__ import annotations

from dataclasses import dataclass

from planners.base import DIMENSIONLESS, PlannerParams, param

P_IDEAL_CAP = 0.85
"""The upper threshold of p_ideal in (5.32)."""


@dataclass(frozen=True)
class SatParams(PlannerParams):
    owner = "planner 'sat'"

    dt_sim_s: float = param(
        40.0, "replanning period (Table 5.1)", "s", min=0.0, min_open=True, max=3600.0
    )
    event_based: bool = param(
        False, "end the path after the first object visit, so the UAV replans there"
    )
    time_budget_s: float = param(
        3.0, "wall-clock budget of one replan, all stages", "s", min=0.0, min_open=True, max=600.0
    )
    pctsp_time_s: float = param(
        0.5, "the mPCTSP's share of the budget", "s", min=0.0, min_open=True, max=600.0
    )
    pctsp_rel_gap: float = param(
        0.0, "relative gap at which the mPCTSP stops; 0: exact", DIMENSIONLESS, min=0.0, max=1.0
    )
    ocp_time_s: float = param(
        1.0, "IPOPT's time limit for the OCP (5.29)", "s", min=0.0, min_open=True, max=600.0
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
    ocp_dt_s: float = param(2.0, "interval of the OCP's time grid", "s", min=0.5, max=60.0)
    ocp_max_nodes: int = param(
        12, "nodes the OCP's NLP has room for (built once)", DIMENSIONLESS, min=1, max=50
    )
    ocp_substeps: int = param(1, "RK4 steps per OCP interval", DIMENSIONLESS, min=1, max=20)
    p_ideal_cap: float = param(
        P_IDEAL_CAP,
        "cap of p_ideal (5.32)",
        DIMENSIONLESS,
        min=0.0,
        min_open=True,
        max=1.0,
        max_open=True,
    )
    lost_probability: float = param(
        0.2,
        "a track below this probability of being in the FOV is lost (no node)",
        DIMENSIONLESS,
        min=0.0,
        min_open=True,
        max=1.0,
        max_open=True,
    )
    t_ideal_max_s: float = param(
        600.0, "cap of an object node's t_ideal", "s", min=0.0, min_open=True, max=86400.0
    )
    search_horizon_s: float = param(
        200.0,
        "flight time of the search path when no object is tracked",
        "s",
        min=0.0,
        min_open=True,
        max=3600.0,
    )
    accept_radius_m: float = param(
        0.0,
        "the trail's waypoint acceptance radius; 0: the turn radius",
        "m",
        min=0.0,
        max=5000.0,
    )
    path_step_s: float = param(2.0, "sampling of the flown path", "s", min=0.1, max=60.0)
    warm_start: bool = param(True, "start the mPCTSP from the previous replan's cycle")

    def validate(self) -> None:
        if self.ocp_dt_s > self.t_end_s:
            self.fail(
                "ocp_dt_s", f"must be at most t_end_s ({self.t_end_s:g} s), got {self.ocp_dt_s:g}"
            )
