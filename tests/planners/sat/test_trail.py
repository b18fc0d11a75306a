"""The trail simulation (5.28): the UAV under the heading P-controller and the cells (5.7), both
integrated by Dormand-Prince, checked against independent integrations."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planners.sat.trail import CellModel, heading_command, simulate_trail
from sat_replay.observers.probability_map import (
    GridGeometry,
    default_probability,
    exponential_euler_step,
)
from sat_replay.types import Area

SPEED = 22.0
U_MAX = SPEED / 105.8
AREA = Area(0.0, 0.0, 2200.0, 1600.0, wrap=True)


def _rk4_reference(z0, nodes, accept_m, horizon_s, dt=0.01):
    """The same controller and switching rule (within accept_m), fixed-step RK4."""
    z = np.array(z0, dtype=float)
    target, t = 0, 0.0
    visits = []

    def f(s):
        goal = nodes[min(target, len(nodes) - 1)]
        return np.array(
            [SPEED * math.cos(s[2]), SPEED * math.sin(s[2]), heading_command(s, goal, U_MAX)]
        )

    while t < horizon_s - 1e-9:
        k1 = f(z)
        k2 = f(z + dt / 2 * k1)
        k3 = f(z + dt / 2 * k2)
        k4 = f(z + dt * k3)
        z = z + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        t += dt
        if target < len(nodes) and math.hypot(*(z[:2] - nodes[target])) <= accept_m:
            visits.append((target, t))
            target += 1
    return z, visits


def test_trail_follows_the_controller_of_5_28() -> None:
    nodes = np.array([[900.0, 300.0], [1500.0, 1200.0], [400.0, 1300.0]])
    z0 = np.array([150.0, 200.0, 0.0])
    trail = simulate_trail(z0, nodes, SPEED, U_MAX, 100.0, accept_m=105.8, pass_m=211.6)
    z_ref, visits_ref = _rk4_reference(z0, nodes, 105.8, 100.0)
    assert [i for i, _ in trail.visits] == [i for i, _ in visits_ref]
    for (_, t), (_, t_ref) in zip(trail.visits, visits_ref, strict=True):
        assert t == pytest.approx(t_ref, abs=0.02)
    np.testing.assert_allclose(trail.z[-1, :2], z_ref[:2], atol=1.0)
    # constant speed (5.29b) and the turn-rate limit (5.29c) between samples
    dt = np.diff(trail.t_s)
    step = np.hypot(*np.diff(trail.z[:, :2], axis=0).T)
    assert np.all(step <= SPEED * dt + 1e-6)
    assert np.all(np.abs(np.diff(np.unwrap(trail.z[:, 2]))) <= U_MAX * dt + 1e-6)
    assert np.all(np.abs(trail.u_rps) <= U_MAX + 1e-12)


def test_trail_moves_on_past_a_node_inside_its_turning_circle() -> None:
    """A node abeam, inside the turning circle: never within reach, passed, then the next."""
    nodes = np.array([[150.0, 150.0], [1500.0, 200.0]])
    trail = simulate_trail(
        np.array([150.0, 0.0, 0.0]), nodes, SPEED, U_MAX, 100.0, accept_m=30.0, pass_m=211.6
    )
    assert [i for i, _ in trail.visits][:1] == [0]
    assert trail.used[0] == 0 and 1 in trail.used


def test_trail_cells_match_the_map_integrated_separately() -> None:
    """The cells (5.7) integrated with the UAV equal the project's own map observer
    (exponential Euler, small steps) flown along the same path."""
    geometry = GridGeometry.for_area(AREA, 200.0)
    p0 = default_probability(geometry.n_cell, 3)
    rng = np.random.default_rng(0)
    p_start = rng.uniform(0.001, p0, geometry.n_cell)
    nodes = np.array([[700.0, 300.0], [700.0, 900.0], [1300.0, 900.0]])
    trail = simulate_trail(
        np.array([150.0, 200.0, 0.0]),
        nodes,
        SPEED,
        U_MAX,
        80.0,
        accept_m=105.8,
        pass_m=211.6,
        cells=CellModel(geometry, p0, 5e-4, 0.01),
        p_cells0=p_start,
    )
    assert trail.p_end is not None
    p = p_start.copy()
    dt = 0.01
    for t in np.arange(0.0, 80.0 - 1e-9, dt):
        xy = trail.z_at(np.array([t + dt / 2]))[0, :2]
        p = exponential_euler_step(p, dt, xy[None, :], geometry, p0, 5e-4, 0.01)
    np.testing.assert_allclose(trail.p_end, p, atol=2e-4)
    under_node = int(np.argmin(np.hypot(*(geometry.centres_m - nodes[1]).T)))
    assert trail.p_end[under_node] < p_start[under_node]  # the UAV flew by: it decayed
