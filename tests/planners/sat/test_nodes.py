"""Object nodes (5.6.1) with p_ideal (5.32) and Theorem 1, and the distance limit (5.33)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy.stats import chi2

from planners.sat.budget import distance_limit, moving_nodes
from planners.sat.nodes import ObjectNode, ideal_probability, object_nodes
from planners.sat.traversal import all_traversals
from sat_replay.scenarios.sat import Q_TABLE_5_1
from sat_replay.types import Area, ProbabilityGrid, TrackEstimate

DT = 0.1
FOV = 200.0
AREA = Area(0.0, 0.0, 2200.0, 1600.0, wrap=True)


def _track(target_id: int, xy, v, observed_s: float = 20.0) -> TrackEstimate:
    """A track that was observed for ``observed_s`` seconds (R, Q of Table 5.1)."""
    A = np.eye(4)
    A[0, 2] = A[1, 3] = DT
    R = np.array([[5.0, 2.5], [2.5, 5.0]])
    C = np.hstack([np.eye(2), np.zeros((2, 2))])
    P = np.block([[R, 1.5 * DT * R], [1.5 * DT * R, 1.5 * np.eye(2)]])
    for _ in range(round(observed_s / DT)):
        P = A @ P @ A.T + DT * Q_TABLE_5_1
        K = P @ C.T @ np.linalg.inv(C @ P @ C.T + R)
        P = P - K @ C @ P
    return TrackEstimate(target_id, (*xy, *v), tuple(P.ravel()))


def _nvp_by_recursion(P: np.ndarray, p: float) -> float:
    """Step P_{k+1} = A P A^T + dt Q until a position variance exceeds FOV^2 / chi2_2(p)."""
    A = np.eye(4)
    A[0, 2] = A[1, 3] = DT
    limit = FOV**2 / chi2.ppf(p, 2)
    k = 0
    while max(P[0, 0], P[1, 1]) <= limit:
        P = A @ P @ A.T + DT * Q_TABLE_5_1
        k += 1
    return k * DT


def test_p_ideal_is_capped_at_0_85() -> None:
    assert ideal_probability(np.full(10, 0.05)) == pytest.approx(0.85)  # (5.32) cap
    assert ideal_probability(np.full(10, 0.3)) == pytest.approx(0.7)
    grid = ProbabilityGrid(0.0, 0.0, 0.0, 200.0, 2, 2, (0.1, 0.3, 0.2, 0.4))
    assert ideal_probability(np.array(grid.values)) == pytest.approx(0.75)


@pytest.mark.parametrize("p_ideal", [0.6, 0.75, 0.85])
def test_object_node_sits_at_position_plus_t_ideal_velocity(p_ideal: float) -> None:
    track = _track(4, (400.0, 500.0), (1.0, 1.0))
    (node,) = object_nodes([track], Q_TABLE_5_1, DT, FOV, p_ideal, AREA)
    assert node.t_ideal_s == pytest.approx(
        _nvp_by_recursion(track.covariance_matrix, p_ideal), abs=DT
    )
    # 5.6.1's example read as (400, 500) + t_ideal [1, 1] (docs/thesis-notes.md)
    np.testing.assert_allclose(node.ideal_m, [400.0 + node.t_ideal_s, 500.0 + node.t_ideal_s])


def test_object_node_wraps_and_lost_tracks_are_dropped() -> None:
    near_edge = _track(1, (2150.0, 800.0), (2.0, 0.0))
    lost = TrackEstimate(2, (1000.0, 800.0, 0.0, 0.0), tuple((1e6 * np.eye(4)).ravel()))
    nodes = object_nodes([near_edge, lost], Q_TABLE_5_1, DT, FOV, 0.85, AREA)
    assert [n.target_id for n in nodes] == [1]
    expected_x = (2150.0 + 2.0 * nodes[0].t_ideal_s) % 2200.0
    assert nodes[0].ideal_m[0] == pytest.approx(expected_x)


def _node(i: int, xy, v, t_ideal: float) -> ObjectNode:
    xy, v = np.array(xy, dtype=float), np.array(v, dtype=float)
    return ObjectNode(i, xy, v, t_ideal, xy + t_ideal * v)


def test_distance_limit_for_one_object() -> None:
    o = _node(0, (1500.0, 800.0), (1.0, 0.0), 30.0)
    far = distance_limit((0.0, 0.0, 0.0), [o], 22.0, 200.0)
    assert far.d_max_m == pytest.approx(math.hypot(1530.0, 800.0))  # |UAV - xi_p(1)| wins
    o = _node(0, (300.0, 0.0), (1.0, 0.0), 200.0)
    near = distance_limit((0.0, 0.0, 0.0), [o], 22.0, 200.0)
    assert near.d_max_m == pytest.approx(22.0 * 200.0)  # U t_ideal(1) wins


def test_distance_limit_for_several_objects() -> None:
    rng = np.random.default_rng(2)
    objects = [
        _node(i, rng.uniform(0, 2000, 2), rng.uniform(-3, 3, 2), float(rng.uniform(100, 400)))
        for i in range(4)
    ]
    pose = (150.0, 200.0, 0.0)
    budget = distance_limit(pose, objects, 22.0, 200.0)
    xy = np.array([o.ideal_m for o in objects])
    brute = min(
        sum(math.hypot(*(xy[p[k]] - xy[p[(k + 1) % 4]])) for k in range(4))
        for p in itertools.permutations(range(4))
    )
    assert budget.d_tsp_m == pytest.approx(brute)
    # the slack: mean (t_ideal - t_visit) of the traversal (5.26) picks on the TSP cycle
    cycle = [moving_nodes(objects)[i] for i in budget.tsp_order]
    travs = all_traversals(pose, cycle, 22.0)
    best = min(travs, key=lambda t: t.costs)
    slack = np.mean([cycle[i].t_ideal_s - t for i, t in zip(best.order, best.times_s, strict=True)])
    assert budget.slack_s == pytest.approx(slack)
    assert budget.d_max_m == pytest.approx(brute + 1.5 * 22.0 * max(0.0, slack))
    assert budget.d_max_m >= budget.d_tsp_m


def test_pure_search_budget_is_the_search_horizon() -> None:
    assert distance_limit((0.0, 0.0, 0.0), [], 22.0, 200.0).d_max_m == pytest.approx(4400.0)
