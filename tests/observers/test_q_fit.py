"""The EM fit of Q and R (sat_replay.observers.q_fit): pykalman's EM is the oracle on one
segment with missing observations, the step map inverts the filters' discretisation, and the
fit recovers a known Q and R from a simulated 1800 s mission (tolerances stated below)."""

from __future__ import annotations

import numpy as np
import pytest

from sat_replay.models.target import transition_matrix
from sat_replay.observers import q_fit
from sat_replay.scenarios.sat import Q_TABLE_5_1, R_TABLE_5_1


def _simulated_segment(rng: np.random.Generator, steps: int, step_s: float) -> np.ndarray:
    A = transition_matrix(step_s)
    q = q_fit.step_q(Q_TABLE_5_1 * 20.0, step_s, 0.1)
    x = np.array([0.0, 0.0, 1.0, -1.0])
    y = np.empty((steps, 2))
    for k in range(steps):
        if k:
            x = A @ x + rng.multivariate_normal(np.zeros(4), q)
        y[k] = x[:2] + rng.multivariate_normal(np.zeros(2), R_TABLE_5_1)
    first = y[0].copy()
    y[rng.random(steps) < 0.3] = np.nan  # missing observations
    y[0] = first  # a segment starts with a measurement
    return y


def test_em_is_pykalmans_on_one_segment() -> None:
    pykalman = pytest.importorskip("pykalman")
    rng = np.random.default_rng(4)
    step_s = 1.0
    y = _simulated_segment(rng, 300, step_s)
    data = q_fit.Segments.from_lists([y], step_s)
    q0, r0 = np.diag([0.1, 0.1, 0.2, 0.2]), 3.0 * np.eye(2)
    ours = q_fit.fit_noise(data, q0, r0, iterations=15, tolerance=0.0)
    x0 = np.array([y[0, 0], y[0, 1], 0.0, 0.0])
    p0 = np.zeros((4, 4))
    p0[:2, :2] = 10.0 * r0
    p0[2:, 2:] = 25.0 * np.eye(2)
    kf = pykalman.KalmanFilter(
        transition_matrices=transition_matrix(step_s),
        observation_matrices=np.hstack([np.eye(2), np.zeros((2, 2))]),
        transition_covariance=q0,
        observation_covariance=r0,
        initial_state_mean=x0,
        initial_state_covariance=p0,
        em_vars=["transition_covariance", "observation_covariance"],
    )
    theirs = kf.em(np.ma.masked_invalid(y), n_iter=15)
    assert ours.iterations == 15
    np.testing.assert_allclose(ours.q_step, theirs.transition_covariance, rtol=1e-6, atol=1e-10)
    np.testing.assert_allclose(ours.r, theirs.observation_covariance, rtol=1e-6, atol=1e-10)


def test_step_map_is_the_filters_discretisation() -> None:
    """Q_Delta over n steps of dt is what n predictions (5.4b) add, and continuous_q inverts it."""
    dt, n = 0.1, 10
    A = transition_matrix(dt)
    P = np.zeros((4, 4))
    for _ in range(n):
        P = A @ P @ A.T + dt * Q_TABLE_5_1
    np.testing.assert_allclose(q_fit.step_q(Q_TABLE_5_1, n * dt, dt), P, rtol=1e-12)
    np.testing.assert_allclose(q_fit.continuous_q(P, n * dt, dt), Q_TABLE_5_1, rtol=1e-9)
    with pytest.raises(ValueError, match="whole number"):
        q_fit.step_map(0.25, 0.1)


@pytest.mark.slow
def test_a_known_q_is_recovered_from_an_1800_s_mission(tmp_path) -> None:
    """The whole torus in the FOV (1000 m radius over 1000 x 1000 m), 10 targets, 1800 s: R
    within 5 %, the velocity variances of Q within 15 %, the position variances within 60 %
    (over a 1 s step they add 1e-3 m^2 against R's 5 m^2, so the data say little of them)."""
    from sat_replay.cli.estimate_commands import estimate_q
    from sat_replay.mission.run import prepare, run_prepared

    sets = {
        "fov_radius_m": "1000",
        "area_x": "1000",
        "area_y": "1000",
        "uav_x_m": "500",
        "uav_y_m": "500",
        "objects": "10",
    }
    log = tmp_path / "q.mcap"
    run_prepared(prepare("sat", "lawnmower", 3, sets, {}, 1800.0), log)
    fit = estimate_q([log], step_s=1.0, max_gap_s=30.0, iterations=200)
    q, r = np.array(fit["q"]), np.array(fit["r"])
    np.testing.assert_allclose(np.diag(r), np.diag(R_TABLE_5_1), rtol=0.05)
    assert r[0, 1] == pytest.approx(R_TABLE_5_1[0, 1], rel=0.05)
    np.testing.assert_allclose(np.diag(q)[2:], np.diag(Q_TABLE_5_1)[2:], rtol=0.15)
    np.testing.assert_allclose(np.diag(q)[:2], np.diag(Q_TABLE_5_1)[:2], rtol=0.6)
    assert fit["set"][0] == "q_source=params" and len(fit["set"]) == 11


def test_the_fits_assignments_set_the_filters_q() -> None:
    from sat_replay.mission.run import prepare
    from sat_replay.scenarios.base import parse_assignments
    from sat_replay.scenarios.fields import q_assignments

    q = Q_TABLE_5_1 * 1.7
    sets = parse_assignments(q_assignments(q))
    mission = prepare("sat", "lawnmower", 0, sets, {}, 10.0)
    np.testing.assert_allclose(mission.world.q_filter, q, rtol=1e-5)
    np.testing.assert_allclose(
        np.array(mission.world.observer_model(5).q).reshape(4, 4), q, rtol=1e-5
    )
