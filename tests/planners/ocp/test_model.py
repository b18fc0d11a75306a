"""The OCP's building blocks against independent computations: the Dubins model (4.4) against
scipy's ODE solver, the uncertainty dynamics (4.5) and attraction (5.7) against the formulas
written out in numpy, T_est (4.5) by hand, the random cases against Table 4.1."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from planners.ocp.attraction import attraction_model
from planners.ocp.cases import Z0, seeded_case
from planners.ocp.dubins_model import PathBounds, dubins_arc, turn_rate_limit_rps
from planners.ocp.horizon import estimated_horizon_s
from planners.ocp.problem import tracking_instance, tracking_model
from planners.ocp.simulate import simulate
from sat_replay.types import Area


def test_turn_rate_limit_is_table_4_1() -> None:
    u_max = turn_rate_limit_rps(22.0)
    assert u_max == pytest.approx(9.81 / 22.0 * math.tan(math.radians(25.0)))
    assert u_max == pytest.approx(0.2079, abs=1e-4)
    assert 22.0 / u_max == pytest.approx(105.8, abs=0.1)  # Table 5.1's turn radius


@pytest.mark.parametrize("u", [-0.2, -0.03, 0.0, 1e-12, 0.15])
def test_dubins_arc_matches_ode_solver(u: float) -> None:
    z0 = np.array([10.0, -20.0, 0.7])
    t = np.linspace(0.0, 30.0, 7)
    sol = solve_ivp(
        lambda _t, z: [22.0 * math.cos(z[2]), 22.0 * math.sin(z[2]), u],
        (0.0, 30.0),
        z0,
        t_eval=t,
        rtol=1e-11,
        atol=1e-9,
    )
    np.testing.assert_allclose(dubins_arc(z0, u, 22.0, t), sol.y.T, atol=1e-6)


def test_path_bounds_from_area_with_margin() -> None:
    b = PathBounds.from_area(Area(0.0, 0.0, 1000.0, 1600.0), 0.2, eta_m=150.0)  # (5.29d-e)
    assert (b.x_min_m, b.x_max_m, b.y_min_m, b.y_max_m) == (-150.0, 1150.0, -150.0, 1750.0)
    assert b.max_squared_distance_m2 == pytest.approx(1900.0**2)  # (4.5f)
    with pytest.raises(ValueError, match="empty"):
        PathBounds(1.0, 0.0, 0.0, 1.0, 0.2)


def _numpy_tracking_rhs(x: np.ndarray, u: float, t: float, inst_theta: dict) -> np.ndarray:
    """(4.4a), (4.5a)-(4.5f) written out independently of the CasADi model."""
    xi = inst_theta["xi0"] + t * inst_theta["v"]  # (4.5d)
    d = (x[0] - xi[:, 0]) ** 2 + (x[1] - xi[:, 1]) ** 2  # (4.5c), squared
    c = np.exp(-inst_theta["k0"] * d)  # (4.5b)
    q = inst_theta["q0"] / inst_theta["d_max"] * d  # (4.5e)
    p = x[3:]
    p_dot = -(p**2) / inst_theta["r"] * c**2 + q  # (4.5a)
    return np.concatenate([[22.0 * math.cos(x[2]), 22.0 * math.sin(x[2]), u], p_dot])


def test_tracking_rhs_matches_the_written_out_equations() -> None:
    rng = np.random.default_rng(3)
    xi0 = rng.uniform(-500, 500, (4, 2))
    v = rng.uniform(-0.2, 0.2, (4, 2))
    p0 = rng.uniform(100, 300, 4)
    bounds = PathBounds(-500.0, 500.0, -500.0, 500.0, 0.2)
    inst = tracking_instance(xi0, v, p0, z0=np.array(Z0), bounds=bounds, horizon_s=50.0)
    ref = {"xi0": xi0, "v": v, "k0": 3.3e-5, "q0": 1.0, "r": 5e3, "d_max": 1000.0**2}
    for _ in range(5):
        x = np.concatenate(
            [rng.uniform(-500, 500, 2), [rng.uniform(-3, 3)], rng.uniform(50, 300, 4)]
        )
        u, t = float(rng.uniform(-0.2, 0.2)), float(rng.uniform(0, 100))
        got = np.asarray(inst.model.rhs(x, u, t, inst.theta)).ravel()
        np.testing.assert_allclose(got, _numpy_tracking_rhs(x, u, t, ref), rtol=1e-12)
        lag = np.asarray(inst.model.lagrange(x, u, t, inst.theta)).ravel()
        np.testing.assert_allclose(lag, [1e-4 * np.sum(x[3:] ** 2), 1e-6 * u**2])  # (4.7)


def test_uncertainty_falls_near_the_uav_and_grows_far_away() -> None:
    model = tracking_model(1)
    bounds = PathBounds(-500.0, 500.0, -500.0, 500.0, 0.2)
    inst = tracking_instance(
        np.array([[0.0, 0.0]]),
        np.zeros((1, 2)),
        np.array([200.0]),
        z0=np.array(Z0),
        bounds=bounds,
        horizon_s=10.0,
    )
    near = float(model.rhs([0.0, 0.0, 0.0, 200.0], 0.0, 0.0, inst.theta)[3])
    far = float(model.rhs([500.0, 500.0, 0.0, 200.0], 0.0, 0.0, inst.theta)[3])
    assert near == pytest.approx(-(200.0**2) / 5e3)  # c_FOV = 1 on top of the iceberg
    assert far > 0.0  # q_i = q0 d / d_max dominates  (4.5e)


def test_attraction_decays_as_exp_of_squared_distance() -> None:
    model = attraction_model(2)
    theta = np.array([22.0, 5e-4, 0.1, 0.0, 0.0, 100.0, 0.0])
    x = np.array([30.0, 0.0, 0.0, 1.0, 0.5])
    p_dot = np.asarray(model.rhs(x, 0.0, 0.0, theta)).ravel()[3:]
    np.testing.assert_allclose(p_dot, [-math.exp(-5e-4 * 900) * 1.0, -math.exp(-5e-4 * 4900) * 0.5])
    lag = np.asarray(model.lagrange(x, 0.1, 0.0, theta)).ravel()
    np.testing.assert_allclose(lag, [0.1 * (1.0 + 0.25), 0.01])  # (5.29a)


def test_estimated_horizon_by_hand() -> None:
    uav = np.array([0.0, -500.0])
    icebergs = np.array([[0.0, 0.0], [300.0, -100.0], [-300.0, 100.0]])
    off = icebergs - uav  # (0, 500), (300, 400), (-300, 600)
    sd_e = math.sqrt((0**2 + 300**2 + 300**2) / 2)  # mean east offset 0
    sd_n = math.sqrt((0**2 + 100**2 + 100**2) / 2)  # mean north offset 500
    expected = (3 * math.hypot(sd_e, sd_n) + math.hypot(*off.mean(axis=0))) / 22.0
    assert estimated_horizon_s(uav, icebergs, 22.0) == pytest.approx(expected)
    assert estimated_horizon_s(uav, icebergs[:1], 22.0) == pytest.approx(500.0 / 22.0)


def test_random_cases_follow_table_4_1() -> None:
    a, b = seeded_case(6, 4), seeded_case(6, 4)
    np.testing.assert_array_equal(a.xi0_m, b.xi0_m)  # same seed, same case
    assert not np.array_equal(a.xi0_m, seeded_case(6, 5).xi0_m)
    assert np.all(np.abs(a.xi0_m) <= 500.0) and np.all(np.abs(a.v_mps) <= 0.2)
    assert np.all((a.p0_m2 >= 100.0) & (a.p0_m2 <= 300.0))
    inst = a.instance
    assert inst.horizon_s == pytest.approx(estimated_horizon_s(np.array(Z0), a.xi0_m, 22.0))
    assert inst.dt_s == pytest.approx(2.0, abs=0.1)
    np.testing.assert_allclose(inst.z0, Z0)


def test_simulation_matches_ode_solver() -> None:
    """The fine RK4 re-simulation that scores every transcription, against scipy's RK45."""
    inst = seeded_case(2, 2, horizon_s=20.0).instance
    rng = np.random.default_rng(0)
    u = rng.uniform(-0.2, 0.2, inst.n_intervals)
    ev = simulate(inst, u)
    h = inst.dt_s
    model = inst.model

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        k = min(int(t / h), inst.n_intervals - 1)
        x = y[: model.n_x]
        dx = np.asarray(model.rhs(x, u[k], t, inst.theta)).ravel()
        dq = np.asarray(model.lagrange(x, u[k], t, inst.theta)).ravel()
        return np.concatenate([dx, dq])

    y = np.concatenate([inst.x0, [0.0, 0.0]])
    for k in range(inst.n_intervals):  # integrate interval by interval (u jumps)
        y = solve_ivp(rhs, (k * h, (k + 1) * h), y, rtol=1e-9, atol=1e-7).y[:, -1]
        np.testing.assert_allclose(ev.trajectory.z[k + 1], y[:3], atol=1e-3)
        np.testing.assert_allclose(ev.trajectory.p[k + 1], y[3 : model.n_x], rtol=1e-6)
    assert ev.terms["J1"] == pytest.approx(y[model.n_x], rel=1e-6)
    assert ev.terms["J2"] == pytest.approx(y[model.n_x + 1], rel=1e-4)
    assert ev.terms["J2"] == pytest.approx(1e-6 * h * np.sum(u**2), rel=1e-12)  # u constant
