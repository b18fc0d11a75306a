"""Optimal control for UAV tracking (Chapter 4) and the Chapter 5 OCP pieces.

The problem is stated once (:mod:`problem`, from :mod:`dubins_model` and :mod:`uncertainty`),
apart from its transcriptions (:mod:`collocation`, :mod:`shooting`, :mod:`structured`) and from
the solver; :func:`solve` runs a named strategy and returns an :class:`OcpSolution` to sample.

    from planners.ocp import seeded_case, solve
    sol = solve(seeded_case(5, 0).instance, "fast")
    sol.path_xy(2.0), sol.terms["J1"], sol.stats.iterations
"""

from planners.ocp.attraction import attraction_instance, attraction_model, solve_attraction_ocp
from planners.ocp.cases import TrackingCase, random_case, seeded_case
from planners.ocp.dubins_model import PathBounds, dubins_arc, turn_rate_limit_rps
from planners.ocp.horizon import estimated_horizon_s
from planners.ocp.problem import (
    OcpInstance,
    OcpModel,
    TrackingParams,
    tracking_instance,
    tracking_model,
)
from planners.ocp.result import OcpSolution, SolveStats, Trajectory
from planners.ocp.simulate import Evaluation, simulate
from planners.ocp.solve import STRATEGIES, THESIS_STRATEGIES, Strategy, solve

__all__ = [
    "STRATEGIES",
    "THESIS_STRATEGIES",
    "Evaluation",
    "OcpInstance",
    "OcpModel",
    "OcpSolution",
    "PathBounds",
    "SolveStats",
    "Strategy",
    "TrackingCase",
    "TrackingParams",
    "Trajectory",
    "attraction_instance",
    "attraction_model",
    "dubins_arc",
    "estimated_horizon_s",
    "random_case",
    "seeded_case",
    "simulate",
    "solve",
    "solve_attraction_ocp",
    "tracking_instance",
    "tracking_model",
    "turn_rate_limit_rps",
]
