"""The OCP refinement (5.29): its path respects (5.29c-e), checked by integrating its turn rates
with SciPy (an integrator the OCP does not use), and it improves on the trail it starts from."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from planners.ocp.dubins_model import PathBounds
from planners.sat.refine import (
    RefineProblem,
    attraction_along,
    attraction_weight,
    objective_value,
    refine,
    sagitta_m,
)
from planners.sat.trail import simulate_trail
from sat_replay.types import Area

SPEED = 22.0
U_MAX = SPEED / 105.8
AREA = Area(0.0, 0.0, 1200.0, 1600.0, wrap=True)
ETA = 150.0


def _integrate(z0: np.ndarray, u: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """(5.29b) under the piecewise-constant u, RK45 with tight tolerances, dense samples."""
    ts, zs = [0.0], [np.asarray(z0, dtype=float)]
    z = np.asarray(z0, dtype=float)
    for k, uk in enumerate(u):
        sol = solve_ivp(
            lambda _t, s, uk=uk: [SPEED * np.cos(s[2]), SPEED * np.sin(s[2]), uk],
            (k * h, (k + 1) * h),
            z,
            method="RK45",
            rtol=1e-10,
            atol=1e-8,
            dense_output=True,
        )
        grid = np.linspace(k * h, (k + 1) * h, 21)[1:]
        ts += grid.tolist()
        zs += list(sol.sol(grid).T)
        z = sol.y[:, -1]
    return np.array(ts), np.array(zs)


CASES = {
    "corner": (
        np.array([1100.0, 1500.0, 0.3]),
        [[1150.0, 1550.0], [1190.0, 200.0], [100.0, 100.0]],
    ),
    "edge_run": (np.array([600.0, 100.0, -1.2]), [[700.0, 10.0], [1000.0, 20.0], [300.0, 800.0]]),
    "outside_nodes": (
        np.array([200.0, 800.0, 3.0]),
        [[-100.0, 800.0], [-120.0, 1500.0], [600.0, 1700.0]],
    ),
}


@pytest.mark.parametrize("case", list(CASES))
def test_ocp_path_respects_turn_rate_and_area_bounds(case: str) -> None:
    z0, node_list = CASES[case]
    nodes = np.array(node_list)
    bounds = PathBounds.from_area(AREA, U_MAX, ETA)
    problem = RefineProblem(z0, nodes, bounds, SPEED, 5e-4, attraction_weight(48), 100.0, 2.0)
    trail = simulate_trail(z0, nodes, SPEED, U_MAX, 100.0, accept_m=105.8, pass_m=211.6)
    grid = np.arange(problem.n_intervals + 1) * problem.h_s
    guess_z = trail.z_at(grid)
    guess_u = np.clip(np.diff(guess_z[:, 2]) / problem.h_s, -U_MAX, U_MAX)
    result = refine(problem, guess_z, guess_u, 5.0)
    assert result.status in ("optimal", "feasible")
    assert np.all(np.abs(result.u_rps) <= U_MAX + 1e-12)  # (5.29c)
    _ts, zs = _integrate(z0, result.u_rps, problem.h_s)
    assert np.all(zs[1:, 0] >= -ETA - 1e-6) and np.all(zs[1:, 0] <= AREA.x_max_m + ETA + 1e-6)
    assert np.all(zs[1:, 1] >= -ETA - 1e-6) and np.all(zs[1:, 1] <= AREA.y_max_m + ETA + 1e-6)
    # the box is active in every case (the test would be empty otherwise)
    slack = np.min(
        np.r_[
            zs[:, 0] + ETA,
            AREA.x_max_m + ETA - zs[:, 0],
            zs[:, 1] + ETA,
            AREA.y_max_m + ETA - zs[:, 1],
        ]
    )
    assert slack < 5.0
    # the planner's re-simulated path is the same curve
    np.testing.assert_allclose(result.z[-1, :2], zs[-1, :2], atol=1e-3)
    np.testing.assert_allclose(result.path_xy(0.1)[-1], zs[-1, :2], atol=1e-3)
    # it does at least as well as the trail it started from (5.29a)
    p_guess = attraction_along(guess_z, guess_u, problem, nodes, grid)
    assert result.objective <= objective_value(problem, guess_u, p_guess, grid) + 1e-6


def test_sagitta_bounds_the_bulge_of_an_arc() -> None:
    h = 2.0
    margin = sagitta_m(SPEED, U_MAX, h)
    _ts, zs = _integrate(np.array([0.0, 0.0, 0.0]), np.array([U_MAX]), h)
    chord = zs[-1, :2]
    normal = np.array([-chord[1], chord[0]]) / np.hypot(*chord)
    assert np.max(np.abs(zs[:, :2] @ normal)) == pytest.approx(margin, rel=1e-6)


def test_attraction_weight_is_six_over_the_cell_count() -> None:
    assert attraction_weight(88) == pytest.approx(6.0 / 88)  # (5.34)


def test_a_uav_outside_the_box_gets_the_least_violating_path() -> None:
    """Starting beyond x = X + eta and heading out, no path can keep (5.29d): the softened box
    still gives one, back inside once the UAV has turned."""
    z0 = np.array([AREA.x_max_m + ETA + 20.0, 800.0, 0.0])
    nodes = np.array([[900.0, 800.0], [600.0, 1200.0]])
    bounds = PathBounds.from_area(AREA, U_MAX, ETA)
    problem = RefineProblem(z0, nodes, bounds, SPEED, 5e-4, attraction_weight(48), 100.0, 2.0)
    trail = simulate_trail(z0, nodes, SPEED, U_MAX, 100.0, accept_m=105.8, pass_m=211.6)
    grid = np.arange(problem.n_intervals + 1) * problem.h_s
    guess_z = trail.z_at(grid)
    guess_u = np.clip(np.diff(guess_z[:, 2]) / problem.h_s, -U_MAX, U_MAX)
    result = refine(problem, guess_z, guess_u, 5.0)
    assert result.status in ("optimal", "feasible")
    assert result.outside_m > 20.0  # it had to go further out while turning
    # a U-turn at the limit takes pi / u_max, about 15 s; well after that it is inside
    ts, zs = _integrate(z0, result.u_rps, problem.h_s)
    late = ts > 40.0
    assert np.all(zs[late, 0] <= AREA.x_max_m + ETA + 1e-6)
