"""The parameters of the ``tracking-ocp`` planner (chapter 4, Table 4.1), light to import: the
planner listing reads them without loading CasADi."""

from __future__ import annotations

from dataclasses import dataclass

from planners.base import DIMENSIONLESS, PlannerParams, param

STRATEGY_NAMES = (
    "collocation",
    "combined",
    "bfgs",
    "bfgs-loose",
    "collocation-mumps77",
    "ms-rk4",
    "ms-rk4-warm",
    "ms-rk4-fatrop",
    "fast-cold",
    "fast",
)
"""The names of :data:`planners.ocp.solve.STRATEGIES`."""


@dataclass(frozen=True)
class TrackingOcpParams(PlannerParams):
    owner = "planner 'tracking-ocp'"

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
    mu1: float = param(1e-4, "weight mu1 of (4.7) (Table 4.1)", DIMENSIONLESS, min=0.0, max=1e6)
    mu2: float = param(1e-6, "weight mu2 of (4.7) (Table 4.1)", DIMENSIONLESS, min=0.0, max=1e6)
    mu3: float = param(1e-3, "weight mu3 of (4.7) (Table 4.1)", DIMENSIONLESS, min=0.0, max=1e6)
    q0_m2: float = param(
        1.0, "process noise q0 of the uncertainty model (4.5a)", "m^2", min=0.0, max=1e6
    )
    r_m2: float = param(
        5e3,
        "measurement noise r of the uncertainty model (4.5a)",
        "m^2",
        min=0.0,
        min_open=True,
        max=1e9,
    )
    k0_per_m2: float = param(
        3.3e-5,
        "sensor kernel constant k0 of exp(-k0 d^2) (4.5b)",
        "1/m^2",
        min=0.0,
        min_open=True,
        max=1.0,
    )
    dt_s: float = param(2.0, "interval of the OCP's time grid", "s", min=0.5, max=60.0)
    max_bank_deg: float = param(
        25.0,
        "bank angle of u_max = g/U tan(phi) (Table 4.1)",
        "deg",
        min=0.0,
        min_open=True,
        max=80.0,
    )
    eta_m: float = param(
        0.0,
        "margin around the area (5.29d-e); 0: the area itself (4.4c-d)",
        "m",
        min=0.0,
        max=2000.0,
    )
    horizon_s: float = param(
        0.0, "OCP horizon; 0: T_est (4.5) at every replan", "s", min=0.0, max=1800.0
    )
    min_horizon_s: float = param(60.0, "shortest OCP horizon", "s", min=0.0, max=1800.0)
    interval_multiple: int = param(
        8,
        "round the interval count up to a multiple of this (fewer NLPs to build)",
        DIMENSIONLESS,
        min=1,
        max=100,
    )
    replan_period_s: float = param(
        20.0, "replanning period", "s", min=0.0, min_open=True, max=3600.0
    )
    strategy: str = param(
        "fast", "transcription and solver (planners.ocp.solve)", choices=STRATEGY_NAMES
    )
    max_solve_s: float = param(
        10.0, "a solve longer than this falls back", "s", min=0.0, min_open=True, max=3600.0
    )
    path_dt_s: float = param(2.0, "sampling of the flown path", "s", min=0.1, max=60.0)
