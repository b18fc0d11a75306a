"""Targets, the Dubins UAV and the FOV sensor against hand computations and Monte Carlo."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sat_replay.models.sensor import FovSensor
from sat_replay.models.target import NcvTargets, transition_matrix
from sat_replay.models.uav import DubinsUav
from sat_replay.types import Area


def test_dubins_uav_full_circle_returns_to_start_with_the_turn_radius() -> None:
    uav = DubinsUav(0, 0.0, 0.0, 0.0, speed_mps=22.0, max_turn_rate_rps=22.0 / 105.8)
    period_s = 2 * math.pi / uav.max_turn_rate_rps
    n = 1000
    xs = []
    for _ in range(n):
        uav.step(period_s / n, 10.0)  # clipped to u_lim
        xs.append((uav.x_m, uav.y_m))
    assert uav.turn_rate_rps == pytest.approx(uav.max_turn_rate_rps)
    assert math.hypot(uav.x_m, uav.y_m) < 1e-6
    # a left turn from heading 0 circles the centre (0, r)
    r = np.hypot(np.array(xs)[:, 0], np.array(xs)[:, 1] - 105.8)
    assert np.allclose(r, 105.8, atol=1e-6)


def test_dubins_uav_straight_line() -> None:
    uav = DubinsUav(0, 1.0, 2.0, math.pi / 2, 10.0, 0.2)
    uav.step(3.0, 0.0)
    assert (uav.x_m, uav.y_m) == pytest.approx((1.0, 32.0))


def test_ncv_transition_and_noise_covariance_is_dt_q() -> None:
    a = transition_matrix(0.5)
    assert a @ np.array([1.0, 2.0, 3.0, 4.0]) == pytest.approx([2.5, 4.0, 3.0, 4.0])
    q = 1e-2 * np.array([[10, 1, 1, 1], [1, 10, 1, 1], [1, 1, 50, 1], [1, 1, 1, 50]], float)
    n = 40_000
    targets = NcvTargets(list(range(n)), np.zeros((n, 4)), q)
    targets.step(0.1, np.random.default_rng(0), None)
    emp = np.cov(targets.states.T)
    # one step from rest: the state is w_k alone, with covariance dt*Q (5.4b)
    assert np.allclose(emp, 0.1 * q, atol=5 * 0.1 * q.max() / math.sqrt(n) * 3)


def test_targets_wrap_around_a_periodic_area() -> None:
    area = Area(0, 0, 100, 50, wrap=True)
    targets = NcvTargets(
        [0, 1], np.array([[99.0, 1.0, 20.0, -20.0], [1.0, 49.0, -20.0, 20.0]]), np.zeros((4, 4))
    )
    targets.step(0.1, np.random.default_rng(0), area)
    assert np.allclose(targets.states[:, :2], [[1.0, 49.0], [99.0, 1.0]])


def test_sensor_sees_across_the_edge_only_when_the_area_wraps() -> None:
    uav = np.array([5.0, 25.0])
    target = np.array([[95.0, 25.0]])
    r = 1e-6 * np.eye(2)
    wrapped = FovSensor(20.0, r, Area(0, 0, 100, 50, wrap=True))
    flat = FovSensor(20.0, r, Area(0, 0, 100, 50, wrap=False))
    assert wrapped.visible(uav, target).tolist() == [True]
    assert flat.visible(uav, target).tolist() == [False]
    det = wrapped.measure(uav, [7], target, np.random.default_rng(1))
    assert [d.target_id for d in det] == [7]
    assert det[0].x_m == pytest.approx(95.0, abs=1e-3)


def test_sensor_noise_has_covariance_r() -> None:
    r = np.array([[5.0, 2.5], [2.5, 5.0]])
    sensor = FovSensor(1e9, r, None)
    n = 20_000
    det = sensor.measure(np.zeros(2), list(range(n)), np.zeros((n, 2)), np.random.default_rng(2))
    y = np.array([[d.x_m, d.y_m] for d in det])
    assert np.allclose(np.cov(y.T), r, atol=0.25)


@pytest.mark.parametrize("wrap", [False, True])
def test_targets_simulated_ahead_follow_the_step_by_step_recursion(wrap: bool) -> None:
    """The block simulation (cumulative sums) against (5.4) stepped one dt at a time with the
    same noise draws, over several blocks and a target added mid-block."""
    q = 1e-2 * np.array([[10, 1, 1, 1], [1, 10, 1, 1], [1, 1, 50, 1], [1, 1, 1, 50]], float)
    area = Area(0, 0, 300, 200, wrap=wrap)
    start = np.array([[10.0, 20.0, 3.0, -1.0], [250.0, 150.0, -2.0, 4.0], [5.0, 5.0, 0.0, 0.0]])
    dt, block = 0.1, 64
    targets = NcvTargets([0, 1, 2], start, q, block=block)
    rng = np.random.default_rng(5)
    reference_rng = np.random.default_rng(5)
    A = transition_matrix(dt)
    w_eig, v_eig = np.linalg.eigh(dt * q)
    factor = v_eig * np.sqrt(np.clip(w_eig, 0.0, None))
    state = start.copy()
    noise = np.empty((0, 3, 4))
    for k in range(300):
        if k == 150:  # a late target: both restart their noise block
            targets.add(9, np.array([100.0, 100.0, 1.0, 1.0]))
            state = np.vstack([state, [100.0, 100.0, 1.0, 1.0]])
            noise = np.empty((0, 4, 4))
        if len(noise) == 0:
            noise = reference_rng.standard_normal((block, len(state), 4)) @ factor.T
        state = state @ A.T + noise[0]
        noise = noise[1:]
        if wrap:
            state[:, 0] %= 300.0
            state[:, 1] %= 200.0
        targets.step(dt, rng, area)
        np.testing.assert_allclose(targets.states, state, rtol=1e-9, atol=1e-9)
    assert targets.ids == [0, 1, 2, 9]
