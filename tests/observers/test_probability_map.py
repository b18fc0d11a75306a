"""The probability map (5.6)-(5.7): hand-computed cases, a reference ODE solver, invariants."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from sat_replay.observers.probability_map import (
    GridGeometry,
    ProbabilityMap,
    default_probability,
    detection_rates,
    exponential_euler_step,
    neighbour_average,
    probability_map_rhs,
)
from sat_replay.types import Area

K0 = 5e-4
Q = 0.01


def test_default_probability_thesis_numbers() -> None:
    # 5.4: 20 cells and 5 unknown objects -> 22.62 %; two of them found -> 14.26 %.
    assert round(100 * default_probability(20, 5), 2) == 22.62
    assert round(100 * default_probability(20, 3), 2) == 14.26
    assert default_probability(20, 0) == 0.0
    assert default_probability(1, 1) == 1.0


def test_grid_shape_and_order() -> None:
    area = Area(100.0, -50.0, 1100.0, 450.0)  # 1000 x 500 m, cell 300 m -> 4 x 2
    pmap = ProbabilityMap(area, 300.0, n_objects=3)
    assert (pmap.nx, pmap.ny) == (4, 2)
    centres = pmap.cell_centres
    assert centres[0] == pytest.approx((250.0, 100.0))  # cell (0, 0)
    assert centres[1 * 4 + 2] == pytest.approx((850.0, 400.0))  # cell (ix=2, iy=1)
    grid = pmap.grid(12.5)
    assert (grid.t_s, grid.nx, grid.ny, grid.cell_size_m) == (12.5, 4, 2, 300.0)
    assert (grid.origin_x_m, grid.origin_y_m) == (100.0, -50.0)
    np.testing.assert_allclose(grid.cell_centres(), centres)
    assert grid.values == pytest.approx([default_probability(8, 3)] * 8)
    table = ProbabilityMap(Area(0.0, 0.0, 2200.0, 1600.0, wrap=True), 200.0, 5)
    assert (table.nx, table.ny) == (11, 8)


def test_rhs_by_hand_two_cells() -> None:
    # Two cells side by side (no wrap), the UAV over cell 0's centre, 200 m from cell 1's.
    geometry = GridGeometry.for_area(Area(0.0, 0.0, 400.0, 200.0), 200.0)
    p = np.array([0.3, 0.1])
    uav = np.array([[100.0, 100.0]])
    rhs = probability_map_rhs(p, uav, geometry, p0=0.2, k0_per_m2=K0, q=Q)
    # cell 0: p_avg = 0.1 < 0.3 -> g = p0 - p = -0.1; decay exp(0) = 1
    # cell 1: p_avg = 0.3 >= 0.1 -> g = p0 + p_avg - 2 p = 0.3; decay exp(-5e-4 * 200^2)
    expected = [-1.0 * 0.3 + Q * -0.1, -math.exp(-20.0) * 0.1 + Q * 0.3]
    np.testing.assert_allclose(rhs, expected, rtol=1e-14)


def test_rhs_by_hand_wrapping_neighbours_and_distance() -> None:
    area = Area(0.0, 0.0, 600.0, 600.0, wrap=True)
    geometry = GridGeometry.for_area(area, 200.0)  # 3 x 3
    p = np.arange(1, 10) / 20.0  # cell i holds (i + 1) / 20
    # cell 0 = (0, 0): its neighbours wrap to (2, 0) = 2, (1, 0) = 1, (0, 2) = 6, (0, 1) = 3
    p_avg = neighbour_average(p, geometry)
    assert p_avg[0] == pytest.approx((p[2] + p[1] + p[6] + p[3]) / 4)
    uav = np.array([[10.0, 10.0]])
    # cell (2, 0) has its centre at (500, 100): across the edge, (-110, 90) from the UAV
    rates = detection_rates(uav, geometry, K0)
    assert rates[2] == pytest.approx(math.exp(-K0 * (110.0**2 + 90.0**2)))
    rhs = probability_map_rhs(p, uav, geometry, p0=0.3, k0_per_m2=K0, q=Q)
    g0 = 0.3 + p_avg[0] - 2 * p[0]  # p_avg,0 >= p_0 -> second branch
    assert rhs[0] == pytest.approx(-math.exp(-K0 * (90.0**2 + 90.0**2)) * p[0] + Q * g0)


def test_border_cells_average_existing_neighbours() -> None:
    geometry = GridGeometry.for_area(Area(0.0, 0.0, 600.0, 400.0), 200.0)  # 3 x 2
    p = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    expected = [
        (0.2 + 0.4) / 2,  # (0, 0): right, above
        (0.1 + 0.3 + 0.5) / 3,  # (1, 0): left, right, above
        (0.2 + 0.6) / 2,
        (0.5 + 0.1) / 2,
        (0.4 + 0.6 + 0.2) / 3,
        (0.5 + 0.3) / 2,
    ]
    np.testing.assert_allclose(neighbour_average(p, geometry), expected)
    lone = GridGeometry.for_area(Area(0.0, 0.0, 100.0, 100.0), 200.0)
    assert neighbour_average(np.array([0.7]), lone) == pytest.approx([0.7])


def test_several_uavs_sum_their_decay_rates() -> None:
    geometry = GridGeometry.for_area(Area(0.0, 0.0, 600.0, 400.0), 200.0)
    one = detection_rates(np.array([[100.0, 100.0]]), geometry)
    other = detection_rates(np.array([[420.0, 310.0]]), geometry)
    both = detection_rates(np.array([[100.0, 100.0], [420.0, 310.0]]), geometry)
    np.testing.assert_allclose(both, one + other)
    np.testing.assert_array_equal(detection_rates(np.empty((0, 2)), geometry), 0.0)


def test_one_step_by_hand() -> None:
    geometry = GridGeometry.for_area(Area(0.0, 0.0, 400.0, 200.0), 200.0)
    p = np.array([0.3, 0.1])
    uav = np.array([[100.0, 100.0]])
    dt = 0.5
    new = exponential_euler_step(p, dt, uav, geometry, p0=0.2, k0_per_m2=K0, q=Q)
    # cell 0: dp/dt = -(1 + q) p + q p0 -> p(dt) = eq + (p - eq) exp(-(1 + q) dt)
    a0, eq0 = 1.0 + Q, Q * 0.2 / (1.0 + Q)
    # cell 1: dp/dt = -(e^-20 + 2q) p + q (p0 + p_avg), p_avg = 0.3 frozen
    a1 = math.exp(-20.0) + 2 * Q
    eq1 = Q * (0.2 + 0.3) / a1
    expected = [eq0 + (0.3 - eq0) * math.exp(-a0 * dt), eq1 + (0.1 - eq1) * math.exp(-a1 * dt)]
    np.testing.assert_allclose(new, expected, rtol=1e-13)


@pytest.mark.parametrize("wrap", [False, True], ids=["bounded", "wrapping"])
def test_steps_converge_to_a_reference_ode_solver(wrap: bool) -> None:
    # The exponential Euler step is first order: its error against DOP853 over 10 s halves
    # with the step.
    area = Area(0.0, 0.0, 1000.0, 800.0, wrap=wrap)
    geometry = GridGeometry.for_area(area, 200.0)
    rng = np.random.default_rng(1)
    p_start = rng.uniform(0.01, 0.5, geometry.n_cell)
    uav = np.array([[130.0, 420.0]])
    p0 = default_probability(geometry.n_cell, 4)
    reference = solve_ivp(
        lambda _t, p: probability_map_rhs(p, uav, geometry, p0),
        (0.0, 10.0),
        p_start,
        method="DOP853",
        rtol=1e-12,
        atol=1e-14,
    ).y[:, -1]
    errors = []
    for dt in (0.2, 0.1, 0.05):
        p = p_start
        for _ in range(round(10.0 / dt)):
            p = exponential_euler_step(p, dt, uav, geometry, p0)
        errors.append(np.abs(p - reference).max())
    assert errors[-1] < 2e-4
    assert errors[0] / errors[1] == pytest.approx(2.0, rel=0.25)
    assert errors[1] / errors[2] == pytest.approx(2.0, rel=0.25)


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    dt_s=st.floats(1e-3, 1.0),
    n_uav=st.integers(0, 30),
    wrap=st.booleans(),
)
def test_stays_inside_open_unit_interval(seed: int, dt_s: float, n_uav: int, wrap: bool) -> None:
    rng = np.random.default_rng(seed)
    area = Area(0.0, 0.0, 1000.0, 600.0, wrap=wrap)
    geometry = GridGeometry.for_area(area, 200.0)
    # Arbitrary starting values, including ones near 0 and 1, and crowds of UAVs.
    p = rng.choice([1e-12, 1e-6, 0.5, 1 - 1e-6, 1 - 1e-12], geometry.n_cell) * rng.uniform(
        0.999, 1.0, geometry.n_cell
    )
    for _ in range(40):
        uavs = rng.uniform(-100.0, 1100.0, (n_uav, 2))
        p0 = default_probability(geometry.n_cell, int(rng.integers(1, 8)))
        p = exponential_euler_step(p, dt_s, uavs, geometry, p0)
        assert np.all(p > 0.0) and np.all(p < 1.0)


def test_map_stays_inside_over_a_mission() -> None:
    pmap = ProbabilityMap(Area(0.0, 0.0, 2200.0, 1600.0, wrap=True), 200.0, n_objects=5)
    rng = np.random.default_rng(4)
    uav = np.array([150.0, 200.0])
    for k in range(3000):
        uav = uav + rng.normal(0.0, 15.0, 2)
        pmap.step(1.0, uav[None, :], n_unknown=5 - k // 700)
        assert np.all(pmap.values > 0.0) and np.all(pmap.values < 1.0)


def test_relaxes_to_p0_when_unobserved() -> None:
    area = Area(0.0, 0.0, 1200.0, 800.0)
    pmap = ProbabilityMap(area, 200.0, n_objects=6)
    for _ in range(300):  # hover over a corner for 30 s
        pmap.step(0.1, np.array([[100.0, 100.0]]), n_unknown=6)
    assert pmap.values.min() < 0.1 * pmap.p0
    for _ in range(5000):  # then fly away; two objects have been found meanwhile
        pmap.step(1.0, np.empty((0, 2)), n_unknown=4)
    assert pmap.p0 == pytest.approx(default_probability(24, 4))
    np.testing.assert_allclose(pmap.values, pmap.p0, rtol=1e-6)


def test_cells_under_the_uav_drop_towards_zero() -> None:
    area = Area(0.0, 0.0, 1000.0, 1000.0)
    pmap = ProbabilityMap(area, 200.0, n_objects=10)
    p0 = pmap.p0
    centre = 2 * 5 + 2  # cell (2, 2), centre (500, 500)
    for _ in range(300):
        pmap.step(0.1, np.array([[500.0, 500.0]]), n_unknown=10)
    values = pmap.values
    assert values[centre] < 0.03 * p0
    far = 0  # cell (0, 0), 566 m away: exp(-k0 d^2) ~ 1e-70
    assert values[far] == pytest.approx(p0, rel=0.02)
    assert np.argmin(values) == centre and np.sum(values < 0.5 * p0) == 1
    # Between two centres (100 m from each) both cells decay, at the rate exp(-k0 100^2).
    between = ProbabilityMap(area, 200.0, n_objects=10)
    for _ in range(300):
        between.step(0.1, np.array([[600.0, 500.0]]), n_unknown=10)
    left, right = between.values[centre], between.values[centre + 1]
    assert left == pytest.approx(right, rel=1e-12)
    # decay alone would leave exp(-30 s * exp(-5)) = 0.82 p0; the coupling pulls back up
    assert 0.82 * p0 < left < 0.9 * p0


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"cell_size_m": 0.0}, "cell_size_m"),
        ({"n_objects": -1}, "n_objects"),
        ({"k0_per_m2": 0.0}, "k0_per_m2"),
    ],
)
def test_bad_parameters(kwargs: dict[str, object], match: str) -> None:
    args: dict[str, object] = {
        "area": Area(0.0, 0.0, 400.0, 400.0),
        "cell_size_m": 200.0,
        "n_objects": 3,
    }
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        ProbabilityMap(**args)  # type: ignore[arg-type]
    pmap = ProbabilityMap(Area(0.0, 0.0, 400.0, 400.0), 200.0, 3)
    with pytest.raises(ValueError, match="uav_positions_m"):
        pmap.step(0.1, np.array([1.0, 2.0]), 3)
    with pytest.raises(ValueError, match="dt_s"):
        pmap.step(0.0, np.zeros((1, 2)), 3)
