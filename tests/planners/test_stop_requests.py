"""A stop request (sat_replay.stop: Ctrl-C, SIGTERM) ends every long solve early: HiGHS through
its interrupt callbacks, IPOPT through its iteration callback, the branch-and-cut searches at
their next round; each still returns a result whose status says it was stopped."""

from __future__ import annotations

import signal
from collections.abc import Iterator

import highspy
import numpy as np
import pulp
import pytest

from planners.lp.highs import HighsModel, new_quiet_highs
from planners.ocp.cases import seeded_case
from planners.ocp.dubins_model import PathBounds
from planners.ocp.solve import solve
from planners.routing.pctsp.branch_cut import solve_prize_cycle
from planners.routing.pctsp.problem import cycle_problem
from planners.routing.tsp.solve import solve_tsp
from planners.sat.refine import RefineProblem, attraction_weight, refine
from planners.sat.trail import simulate_trail
from sat_replay import stop
from sat_replay.types import Area


@pytest.fixture
def stop_requested() -> Iterator[None]:
    stop.reset()
    stop.request(signal.SIGINT)
    yield
    stop.reset()


def _lp(n: int = 40) -> tuple[pulp.LpProblem, list[pulp.LpVariable]]:
    """max sum x subject to random knapsack rows: needs simplex iterations, presolve or not."""
    rng = np.random.default_rng(5)
    prob = pulp.LpProblem("knap", pulp.LpMaximize)
    x = [prob.add_variable(f"x{i}", 0, 1) for i in range(n)]
    prob += pulp.lpSum(x)
    for r in range(n // 2):
        prob += (
            pulp.lpSum(float(c) * v for c, v in zip(rng.uniform(1, 9, n), x, strict=True))
            <= 20.0 + r
        )
    return prob, x


def test_a_stop_request_interrupts_a_highs_solve(stop_requested: None) -> None:
    prob, x = _lp()
    model = HighsModel(prob, x)
    assert model.solve_lp(60.0).status == "interrupted"


def test_without_a_stop_request_the_interrupt_callback_changes_nothing() -> None:
    stop.reset()
    prob, x = _lp()
    assert HighsModel(prob, x).solve_lp(60.0).status == "optimal"
    h = new_quiet_highs()
    assert h.getModelStatus() == highspy.HighsModelStatus.kNotset


def test_a_stop_request_ends_an_ipopt_solve_at_its_first_iteration(stop_requested: None) -> None:
    solution = solve(seeded_case(2, 0).instance, "fast")
    assert solution.stats.status == "interrupted"
    assert solution.stats.message == "User_Requested_Stop"
    assert solution.stats.iterations <= 1


def test_a_stop_request_ends_the_sat_ocp_refinement(stop_requested: None) -> None:
    speed, u_max = 22.0, 22.0 / 105.8
    z0, nodes = np.array([600.0, 100.0, -1.2]), np.array([[700.0, 10.0], [1000.0, 20.0]])
    bounds = PathBounds.from_area(Area(0.0, 0.0, 1200.0, 1600.0, wrap=True), u_max, 150.0)
    problem = RefineProblem(z0, nodes, bounds, speed, 5e-4, attraction_weight(48), 100.0, 2.0)
    trail = simulate_trail(z0, nodes, speed, u_max, 100.0, accept_m=105.8, pass_m=211.6)
    guess_z = trail.z_at(np.arange(problem.n_intervals + 1) * problem.h_s)
    guess_u = np.clip(np.diff(guess_z[:, 2]) / problem.h_s, -u_max, u_max)
    result = refine(problem, guess_z, guess_u, 5.0)
    assert result.status == "interrupted" and result.iterations <= 1
    assert np.all(np.abs(result.u_rps) <= u_max)  # still a flyable path (the guess's)


def test_a_stop_request_ends_the_tsp_branch_and_cut_with_its_incumbent(
    stop_requested: None,
) -> None:
    points = np.random.default_rng(2).uniform(0, 1000, (80, 2))
    result = solve_tsp(points)
    assert result.status == "time_limit"
    assert sorted(result.tour) == list(range(80))


def test_a_stop_request_ends_the_pctsp_branch_and_cut_with_a_feasible_cycle(
    stop_requested: None,
) -> None:
    rng = np.random.default_rng(7)
    ix, iy = np.meshgrid(np.arange(10), np.arange(8))
    cells = np.column_stack([(ix.ravel() + 0.5) * 200, (iy.ravel() + 0.5) * 200])
    obj = rng.uniform(0, 1600, (4, 2))
    problem = cycle_problem(obj, range(4), cells, 0.06 * rng.uniform(0.2, 1, 80), 8000.0)
    solution = solve_prize_cycle(problem, time_limit_s=60.0)
    assert solution.status == "time_limit" and solution.lp_solves == 0
    assert solution.cycle and problem.is_feasible(solution.cycle)
