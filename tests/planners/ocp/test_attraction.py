"""The Chapter 5 OCP pieces (5.29): a small case solved by solve_attraction_ocp, checked against
an independent re-integration, the bounds with the eta margin, and a second transcription."""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from planners.ocp.attraction import solve_attraction_ocp
from planners.ocp.dubins_model import turn_rate_limit_rps
from planners.ocp.result import OcpSolution
from sat_replay.types import Area

AREA = Area(0.0, 0.0, 1000.0, 1600.0)  # Table 5.1's smallest area
NODES = np.array([[300.0, 500.0], [700.0, 900.0], [400.0, 1300.0]])
Z0 = np.array([150.0, 200.0, 0.0])
K0 = 5e-4  # (5.30)
MU = 6.0 / 40.0  # (5.34) with 40 cells
ETA_M = 150.0
U_MAX = turn_rate_limit_rps(22.0)


@cache
def solved(strategy: str) -> OcpSolution:
    return solve_attraction_ocp(
        Z0, NODES, AREA, ETA_M, 100.0, MU, K0, U_MAX, 22.0, 2.0, strategy=strategy
    )


def test_attraction_ocp_visits_every_node_within_bounds() -> None:
    sol = solved("fast")
    assert sol.stats.status == "optimal", sol.stats.message
    assert np.all(np.abs(sol.u_rps) <= U_MAX + 1e-7)  # (5.29c)
    xy = sol.z[1:, :2]
    assert np.all(xy[:, 0] >= -ETA_M - 1e-4) and np.all(xy[:, 0] <= 1000.0 + ETA_M + 1e-4)
    assert np.all(xy[:, 1] >= -ETA_M - 1e-4) and np.all(xy[:, 1] <= 1600.0 + ETA_M + 1e-4)
    dense = sol.trajectory.z_at(np.arange(0.0, 100.0, 0.5))[:, :2]
    closest = np.min(np.hypot(*(dense[:, None, :] - NODES[None, :, :]).transpose(2, 0, 1)), axis=0)
    assert np.all(closest < 60.0)  # drawn to each node (k0 = 5e-4: 1/sqrt(k0) = 45 m)
    assert np.all(np.diff(sol.p, axis=0) <= 1e-9)  # (5.7) with q = 0 only decays
    assert np.all((sol.p > 0.0) & (sol.p <= 1.0 + 1e-12))
    assert np.all(sol.p[-1] < 0.2)


def test_attraction_states_and_objective_match_an_ode_solver() -> None:
    sol = solved("fast")
    h = 2.0

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        k = min(int(t / h), len(sol.u_rps) - 1)
        u = sol.u_rps[k]
        x, yy, psi = y[:3]
        d2 = (x - NODES[:, 0]) ** 2 + (yy - NODES[:, 1]) ** 2  # d_i^2 (5.7), docs/thesis-notes.md
        p = y[3:6]
        p_dot = -np.exp(-K0 * d2) * p  # (5.7), q = 0
        cost = MU * np.sum(p**2) + u**2  # (5.29a)
        return np.concatenate([[22.0 * math.cos(psi), 22.0 * math.sin(psi), u], p_dot, [cost]])

    y = np.concatenate([Z0, np.ones(3), [0.0]])
    for k in range(len(sol.u_rps)):
        y = solve_ivp(rhs, (k * h, (k + 1) * h), y, rtol=1e-10, atol=1e-10).y[:, -1]
        np.testing.assert_allclose(sol.z[k + 1], y[:3], atol=0.05)
        np.testing.assert_allclose(sol.p[k + 1], y[3:6], atol=2e-4)
    assert sol.objective == pytest.approx(y[6], rel=1e-3)
    assert sol.terms["attraction"] + sol.terms["control"] == pytest.approx(sol.objective)


def test_attraction_ocp_agrees_across_transcriptions() -> None:
    a, b = solved("fast"), solved("collocation")
    assert b.stats.status == "optimal"
    assert a.objective == pytest.approx(b.objective, rel=2e-3)


def test_warm_start_from_a_previous_solution() -> None:
    first = solved("fast")
    again = solve_attraction_ocp(
        Z0, NODES, AREA, ETA_M, 100.0, MU, K0, U_MAX, 22.0, 2.0, initial_guess=first
    )
    assert again.stats.status == "optimal"
    assert again.stats.iterations <= 2  # primal-dual warm start at the solution
    assert again.objective == pytest.approx(first.objective, rel=1e-6)
