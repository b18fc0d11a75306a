"""The Ch. 3 visitation MILP against exhaustive search, and the planner's heuristics."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planners.visitation.milp import (
    VisitationProblem,
    brute_force_visitation,
    distance_matrix,
    objective_terms,
    scaling_mu,
    solve_visitation,
)
from planners.visitation.params import VisitationParams
from planners.visitation.planner import VisitationPlanner, kept_icebergs
from sat_replay.types import Area, TrackEstimate, UavState, WorldSnapshot
from tests.support.snapshots import snapshot_models


def random_problem(seed: int, n_uav: int, n_ice: int) -> VisitationProblem:
    rng = np.random.default_rng(seed)
    return VisitationProblem(
        uav_poses=np.column_stack(
            [rng.uniform(0, 1500, n_uav), rng.uniform(0, 1500, n_uav), rng.uniform(-3, 3, n_uav)]
        ),
        iceberg_xy=rng.uniform(0, 1500, (n_ice, 2)),
        sigma=rng.uniform(1, 200, n_ice),
        turn_radius_m=105.0,
    )


@pytest.mark.parametrize(
    ("seed", "n_uav", "n_ice"),
    [
        (s, u, i)
        for s, (u, i) in enumerate([(1, 3), (1, 5), (2, 2), (2, 4), (2, 5), (2, 6), (3, 4)])
    ],
)
def test_milp_matches_exhaustive_search(seed: int, n_uav: int, n_ice: int) -> None:
    problem = random_problem(seed, n_uav, n_ice)
    best, _ = brute_force_visitation(problem)
    for formulation in ("mtz", "position"):
        solution = solve_visitation(problem, formulation=formulation)
        assert solution.status == "optimal"
        assert solution.objective == pytest.approx(best, rel=1e-7, abs=1e-6), formulation
        # every iceberg visited once (3.15)
        visited = sorted(i for seq in solution.sequences for i in seq)
        assert visited == list(range(n_ice))


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(3))
def test_position_and_mtz_formulations_agree_at_full_size(seed: int) -> None:
    problem = random_problem(100 + seed, 3, 8)
    a = solve_visitation(problem, time_limit_s=60, formulation="mtz")
    b = solve_visitation(problem, time_limit_s=60, formulation="position")
    assert a.status == b.status == "optimal"
    assert a.objective == pytest.approx(b.objective, rel=1e-7)


def test_cbc_and_highs_agree() -> None:
    problem = random_problem(11, 2, 5)
    assert solve_visitation(problem, solver="cbc").objective == pytest.approx(
        solve_visitation(problem, solver="highs").objective, rel=1e-7
    )


def test_mu_is_f1_max_over_f2_avg() -> None:
    problem = VisitationProblem(
        np.array([[0.0, 0.0, 0.0]]),
        np.array([[1000.0, 0.0], [1000.0, 1000.0]]),
        np.array([2.0, 4.0]),
        1e-6,
    )
    d = distance_matrix(problem)
    # N = 3, F1_max = (2 + 4) * 2; usable arcs: uav->1, uav->2, 1->2, 2->1
    d_avg = (1000.0 + math.hypot(1000, 1000) + 1000.0 + 1000.0) / 4
    assert scaling_mu(problem, d) == pytest.approx(12.0 / (d_avg * 2), rel=1e-6)
    _, f1, f2 = objective_terms(problem, d, 1.0, ((0, 1),))
    assert f1 == pytest.approx(2.0 * (3 - 2) + 4.0 * (3 - 3))
    assert f2 == pytest.approx(2000.0, rel=1e-6)


def track(tid: int, x: float, y: float, sigma: float) -> TrackEstimate:
    cov = np.diag([sigma / 2, sigma / 2, 0.0, 0.0])
    return TrackEstimate(tid, (x, y, 0.0, 0.0), tuple(cov.ravel().tolist()))


def test_exclusion_below_ten_percent_of_mean() -> None:
    tracks = (track(0, 0, 0, 100.0), track(1, 0, 0, 5.0), track(2, 0, 0, 95.0))
    assert [t.target_id for t in kept_icebergs(tracks, 0.1)] == [0, 2]


def snapshot(tracks: tuple[TrackEstimate, ...], uavs: tuple[UavState, ...]) -> WorldSnapshot:
    return WorldSnapshot(
        0.0,
        uavs,
        tracks,
        (),
        None,
        Area(0, 0, 1500, 1500),
        **snapshot_models(turn_radius_m=105.0),
    )


def test_planner_gives_each_uav_a_sequence_and_the_idle_one_the_nearest() -> None:
    uavs = (UavState(0, 0.0, 0.0, 0.0, 0.0, 22.0), UavState(1, 0.0, 1400.0, 1400.0, 0.0, 22.0))
    tracks = (track(7, 100.0, 0.0, 50.0),)  # one iceberg, two UAVs: UAV 1 is left without one
    plan = VisitationPlanner(VisitationParams(), np.random.default_rng(0)).plan(
        snapshot(tracks, uavs)
    )
    assert plan.stats.status == "optimal"
    assert [u.order for u in plan.uavs] == [(7,), (7,)]
    assert plan.uavs[0].waypoints[0].target_id == 7
    assert plan.term("F1") is not None and plan.term("F2") is not None


def test_event_based_mode_replans_on_loiter() -> None:
    p = VisitationPlanner(
        VisitationParams(event_based=True, loiter_s=30.0), np.random.default_rng(0)
    )
    assert p.replan_on == {"loiter_started"} and math.isinf(p.replan_period_s)
    tracks = (track(1, 500.0, 0.0, 10.0), track(2, 900.0, 0.0, 10.0))
    plan = p.plan(snapshot(tracks, (UavState(0, 0.0, 0.0, 0.0, 0.0, 22.0),)))
    assert all(w.loiter_s == 30.0 for w in plan.uavs[0].waypoints)


def test_bad_planner_parameters_are_refused() -> None:
    from planners.base import PlannerParameterError

    with pytest.raises(PlannerParameterError, match="'formulation' must be one of position, mtz"):
        VisitationParams.parse({"formulation": "magic"})
    with pytest.raises(PlannerParameterError, match="no parameter 'speed'"):
        VisitationParams.parse({"speed": 3})
