"""The intercept (5.27) and the cycle traversal (5.26) against first principles and brute force."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planners.sat.intercept import intercept, intercept_batch, intercept_time_s
from planners.sat.traversal import (
    MovingNode,
    all_traversals,
    best_traversal,
    time_sequence,
)
from sat_replay.angles import wrap_pi
from sat_replay.types import Area

SPEED = 22.0
coord = st.floats(-2000, 2000, allow_nan=False)
speed_obj = st.floats(-3, 3, allow_nan=False)
times = st.floats(0, 500, allow_nan=False)


@settings(max_examples=300, deadline=None)
@given(coord, coord, coord, coord, speed_obj, speed_obj, times)
def test_intercept_puts_the_uav_on_the_moving_node(px, py, sx, sy, vx, vy, t_k) -> None:
    """Flying straight at U for tau from p reaches exactly s0 + v (t_k + tau)."""
    p, s0, v = np.array([px, py]), np.array([sx, sy]), np.array([vx, vy])
    hit = intercept(p, t_k, s0, v, SPEED)
    assert hit.tau_s >= 0.0
    node_then = s0 + v * (t_k + hit.tau_s)
    np.testing.assert_allclose(hit.point_m, node_then, atol=1e-6)
    assert math.hypot(*(hit.point_m - p)) == pytest.approx(SPEED * hit.tau_s, abs=1e-6)


@settings(max_examples=200, deadline=None)
@given(coord, coord, speed_obj, speed_obj)
def test_intercept_time_is_the_earliest_meeting(wx, wy, vx, vy) -> None:
    """No earlier time works: the distance still to go exceeds what the UAV can fly."""
    w, v = np.array([wx, wy]), np.array([vx, vy])
    tau = intercept_time_s(w, v, SPEED)
    for frac in (0.5, 0.9, 0.99):
        earlier = frac * tau
        assert math.hypot(*(w + v * earlier)) >= SPEED * earlier - 1e-6


@settings(max_examples=150, deadline=None)
@given(
    st.floats(0, 2000),
    st.floats(0, 1600),
    st.floats(0, 2000),
    st.floats(0, 1600),
    speed_obj,
    speed_obj,
    times,
)
def test_intercept_on_a_periodic_area_meets_an_image_of_the_node(px, py, sx, sy, vx, vy, t_k):
    """On the torus of 5.7.1 the meeting point is the node's true position modulo the area
    (unless clipped onto the edge), within the flyable box, and reached at speed U."""
    area = Area(0.0, 0.0, 2000.0, 1600.0, wrap=True)
    p, s0, v = np.array([px, py]), np.array([sx, sy]), np.array([vx, vy])
    hit = intercept(p, t_k, s0, v, SPEED, area, 150.0)
    assert -150.0 - 1e-9 <= hit.point_m[0] <= 2150.0 + 1e-9
    assert -150.0 - 1e-9 <= hit.point_m[1] <= 1750.0 + 1e-9
    true_then = s0 + v * (t_k + hit.tau_s)
    offset = (hit.point_m - true_then) / np.array([2000.0, 1600.0])
    clipped = np.any(
        np.isclose(hit.point_m, [0.0, 0.0]) | np.isclose(hit.point_m, [2000.0, 1600.0])
    )
    if not clipped:
        np.testing.assert_allclose(offset, np.round(offset), atol=1e-9)
    assert math.hypot(*(hit.point_m - p)) == pytest.approx(SPEED * hit.tau_s, abs=1e-6)
    tau_b, point_b = intercept_batch(
        p[None], np.array([t_k]), s0[None], v[None], SPEED, area, 150.0
    )
    assert tau_b[0] == pytest.approx(hit.tau_s) and np.allclose(point_b[0], hit.point_m)


def _random_cycle(rng: np.random.Generator, n_obj: int, n_cell: int) -> list[MovingNode]:
    nodes = [
        MovingNode(
            ("object", i),
            rng.uniform(0, 2000, 2),
            rng.uniform(-3, 3, 2),
            float(rng.uniform(20, 300)),
        )
        for i in range(n_obj)
    ] + [MovingNode(("cell", i), rng.uniform(0, 2000, 2), np.zeros(2)) for i in range(n_cell)]
    order = rng.permutation(len(nodes))
    return [nodes[i] for i in order]


def _brute_force(pose, cycle, area=None):
    """Every rotation and direction, timed node by node with the scalar intercept, costs from
    the definitions (5.26a-c)."""
    n = len(cycle)
    found = []
    for start in range(n):
        for step in (1, -1):
            order = [(start + step * k) % n for k in range(n)]
            p, t = np.array(pose[:2]), 0.0
            visits = []
            for i in order:
                node = cycle[i]
                if node.is_object:
                    hit = intercept(p, t, node.s0_m, node.v_mps, SPEED, area, 150.0)
                    t, p = t + hit.tau_s, hit.point_m
                else:  # a cell does not move (and is flown to, not seen across an edge)
                    t, p = t + math.hypot(*(node.s0_m - p)) / SPEED, node.s0_m
                visits.append((i, t, p))
            c = []
            for k in (0, 1):
                q = visits[k][2]
                d = abs(wrap_pi(pose[2] - math.atan2(q[1] - pose[1], q[0] - pose[0])))
                c.append(max(0.0, d - math.pi / 2) ** 2)
            c3 = sum((cycle[i].t_ideal_s - tv) ** 2 for i, tv, _ in visits if cycle[i].is_object)
            found.append(((c[0], c[1], c3), order))
    return found


@pytest.mark.parametrize("seed", range(10))
def test_traversal_is_the_lexicographic_best_of_all(seed: int) -> None:
    rng = np.random.default_rng(seed)
    cycle = _random_cycle(rng, int(rng.integers(2, 5)), int(rng.integers(0, 6)))
    pose = (float(rng.uniform(0, 2000)), float(rng.uniform(0, 1600)), float(rng.uniform(-3, 3)))
    area = Area(0.0, 0.0, 2200.0, 1600.0, wrap=True) if seed % 2 else None
    brute = _brute_force(pose, cycle, area)
    assert len(all_traversals(pose, cycle, SPEED, area, 150.0)) == 2 * len(cycle) == len(brute)
    chosen = best_traversal(pose, cycle, SPEED, area, 150.0)
    pool = brute
    for layer in range(3):
        best = min(c[layer] for c, _ in pool)
        pool = [(c, o) for c, o in pool if c[layer] <= best + 1e-9 * max(1.0, abs(best))]
    assert list(chosen.order) in [o for _, o in pool]
    assert chosen.costs == pytest.approx(pool[0][0], rel=1e-9, abs=1e-12)


def test_a_node_behind_the_uav_costs_c1() -> None:
    ahead = MovingNode(("cell", 0), np.array([500.0, 0.0]), np.zeros(2))
    behind = MovingNode(("cell", 1), np.array([-500.0, 0.0]), np.zeros(2))
    times_, _points = time_sequence(np.zeros(2), [behind, ahead], SPEED)
    chosen = best_traversal((0.0, 0.0, 0.0), [behind, ahead], SPEED)
    assert chosen.order[0] == 1  # heading east: start with the node ahead
    assert chosen.costs[0] == 0.0
    assert times_[0] == pytest.approx(500.0 / SPEED)
