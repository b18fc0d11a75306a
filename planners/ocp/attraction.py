"""The Chapter 5 OCP (5.29): fly a Dubins UAV through attraction nodes.

Each node i (a cell centre or an object position adjusted to the trail simulation, 5.6.5) has
an attraction state p_i following (5.7) with q = 0 and p_i(0) = 1, which decays while the UAV
is near the node; the objective (5.29a) integrates mu sum_i p_i^2 + u^2 over [0, t_end], the
UAV obeys (5.29b), its turn rate (5.29c) and the area widened by eta (5.29d-e).

The pieces are the same as Chapter 4's (:mod:`dubins_model`, :mod:`uncertainty`,
:mod:`problem`) and so are the transcriptions; the search-and-track planner builds on
:func:`solve_attraction_ocp`.
"""

from __future__ import annotations

import functools
import math
from typing import Any

import casadi as ca
import numpy as np

from planners.ocp.dubins_model import PathBounds, dubins_rhs
from planners.ocp.guess import order_guess
from planners.ocp.problem import (
    N_Z,
    OcpInstance,
    OcpModel,
    TargetFunctions,
    Targets,
    intervals_for,
    stack_model,
)
from planners.ocp.result import OcpSolution, Trajectory
from planners.ocp.solve import STRATEGIES, solve
from planners.ocp.uncertainty import attraction_rhs
from sat_replay.types import Area

ATTRACTION_SHARED = ("speed_mps", "k0_per_m2", "mu")
ATTRACTION_PER_NODE = ("x_m", "y_m")


@functools.cache
def _attraction_functions() -> TargetFunctions:
    """Per-node functions of (5.29a), (5.29b), (5.7) with q = 0."""
    z = ca.SX.sym("z", N_Z)
    p = ca.SX.sym("p")
    u = ca.SX.sym("u")
    t = ca.SX.sym("t")
    ths = ca.SX.sym("ths", len(ATTRACTION_SHARED))
    thi = ca.SX.sym("thi", len(ATTRACTION_PER_NODE))
    speed, k0, mu = ths[0], ths[1], ths[2]
    node = ca.reshape(thi, 1, 2)
    args = [p, z, u, t, ths, thi]
    return (
        ca.Function("uav_rhs", [z, u, ths], [dubins_rhs(z, u, speed)]),  # (5.29b)
        ca.Function("target_rhs", args, [attraction_rhs(p, z[:2], node, k0)]),  # (5.7), q = 0
        ca.Function("uav_lagrange", [z, u, ths], [ca.vertcat(0, u**2)]),  # (5.29a)
        ca.Function("target_lagrange", args, [ca.vertcat(mu * p**2, 0)]),  # (5.29a)
        ca.Function("target_mayer", [p, z, ths, thi], [ca.SX(0, 1)]),  # no end term
    )


@functools.cache
def attraction_model(n_nodes: int) -> OcpModel:
    """The symbolic OCP (5.29) for ``n_nodes`` nodes; terms ``attraction`` (mu int sum p_i^2)
    and ``control`` (int u^2)."""
    if n_nodes < 1:
        raise ValueError(f"the attraction OCP needs at least one node, got {n_nodes}")
    return stack_model(
        "attraction", int(n_nodes), *_attraction_functions(), ("attraction", "control"), ()
    )


def attraction_instance(
    z0: np.ndarray,
    nodes_m: np.ndarray,
    bounds: PathBounds,
    *,
    t_end_s: float,
    mu: float,
    k0_per_m2: float,
    speed_mps: float,
    dt_s: float,
) -> OcpInstance:
    """The OCP (5.29) for the UAV at ``z0`` = (x, y, psi) and nodes (k, 2), p_i(0) = 1."""
    nodes = np.asarray(nodes_m, dtype=float).reshape(-1, 2)
    k = nodes.shape[0]
    theta = np.concatenate([[speed_mps, k0_per_m2, mu], nodes.ravel()])
    return OcpInstance(
        model=attraction_model(k),
        theta=theta,
        z0=np.asarray(z0, dtype=float).reshape(N_Z),
        p0=np.ones(k),  # (5.29): p0 = 1
        bounds=bounds,
        speed_mps=speed_mps,
        horizon_s=float(t_end_s),
        n_intervals=intervals_for(t_end_s, dt_s),
        targets=Targets(xy0_m=nodes, v_mps=np.zeros_like(nodes), weight_power=1.0),
        capture_radius_m=1.0 / math.sqrt(k0_per_m2),
    )


def solve_attraction_ocp(
    z0: np.ndarray,
    nodes: np.ndarray,
    area: Area,
    eta_m: float,
    t_end_s: float,
    mu: float,
    k0: float,
    u_max: float,
    speed: float,
    dt_s: float,
    initial_guess: Trajectory | OcpSolution | None = None,
    *,
    strategy: str = "fast",
    options: dict[str, Any] | None = None,
) -> OcpSolution:
    """Solve (5.29): the UAV at ``z0`` = (x m, y m, psi rad), nodes (k, 2) in m to be visited
    (in the given order, the warm start flies them so), inside ``area`` widened by ``eta_m``,
    over ``t_end_s`` seconds on a ``dt_s`` grid; ``mu`` weighs attraction against turn rate
    (5.34 suggests 6 / n_cell), ``k0`` in m^-2 (5.30), ``u_max`` in rad/s, ``speed`` in m/s.

    ``initial_guess``: a trajectory (e.g. the previous solution shifted) to start from, or a
    previous solution (of the same number of nodes and intervals: a primal-dual warm start);
    by default a pure pursuit of the nodes in order. The attraction kernel of (5.7) is narrow
    (1/sqrt(2 k0) = 32 m, 1.4 s of flight, for Table 5.1's k0), so each interval is integrated
    with :func:`attraction_substeps` RK4 steps (4 for dt_s = 2 s).
    """
    bounds = PathBounds.from_area(area, u_max, eta_m)  # (5.29c-e)
    substeps = attraction_substeps(dt_s, speed, k0)
    inst = attraction_instance(
        z0, nodes, bounds, t_end_s=t_end_s, mu=mu, k0_per_m2=k0, speed_mps=speed, dt_s=dt_s
    )
    guess = (
        initial_guess if initial_guess is not None else order_guess(inst, list(range(len(inst.p0))))
    )
    return solve(inst, STRATEGIES[strategy].with_substeps(substeps), guess=guess, options=options)


KERNEL_STEP = 0.35
"""Largest RK4 step, as a fraction of the kernel width 1/sqrt(2 k0) flown, that keeps the
attraction states within about 1e-4 of an exact integration."""


def attraction_substeps(dt_s: float, speed_mps: float, k0_per_m2: float) -> int:
    """RK4 steps per interval so that one step flies at most KERNEL_STEP kernel widths."""
    return max(1, math.ceil(dt_s * speed_mps * math.sqrt(2.0 * k0_per_m2) / KERNEL_STEP))
