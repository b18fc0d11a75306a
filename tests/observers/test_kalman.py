"""The Kalman bank (5.1)-(5.5) against filterpy, a hand-computed step, and the periodic area."""

from __future__ import annotations

import numpy as np
import pytest
from filterpy.kalman import KalmanFilter

from sat_replay.observers import KalmanBank, initial_covariance, ncv_transition
from sat_replay.observers.wrap import periodic_delta, wrap_position
from sat_replay.types import Area, Detection, TrackSet

Q_TABLE = 1e-4 * np.array([[10, 1, 1, 1], [1, 10, 1, 1], [1, 1, 50, 1], [1, 1, 1, 50]], float)
R_TABLE = np.array([[5.0, 2.5], [2.5, 5.0]])
DT = 0.1
V_RANGE = (-3.0, 3.0)
C = np.hstack([np.eye(2), np.zeros((2, 2))])


def reference_filter(z: Detection, P0: np.ndarray) -> KalmanFilter:
    kf = KalmanFilter(dim_x=4, dim_z=2)
    kf.F = ncv_transition(DT)
    kf.H = C.copy()
    kf.Q = DT * Q_TABLE
    kf.R = R_TABLE.copy()
    kf.x = np.array([[z.x_m], [z.y_m], [0.0], [0.0]])
    kf.P = P0.copy()
    return kf


def random_detections(
    rng: np.random.Generator, n_steps: int, n_targets: int
) -> list[list[Detection]]:
    """Targets on NCV tracks, each seen in random windows (long gaps in between), appearing at
    random times; sometimes seen twice in one step (two UAVs)."""
    state = np.hstack([rng.uniform(0, 2000, (n_targets, 2)), rng.uniform(-3, 3, (n_targets, 2))])
    A = ncv_transition(DT)
    L = np.linalg.cholesky(R_TABLE)
    visible = np.zeros(n_targets, dtype=bool)
    born = rng.integers(0, n_steps // 3, n_targets)
    steps = []
    for k in range(n_steps):
        state = state @ A.T + rng.normal(0, 0.02, state.shape)
        flip = rng.random(n_targets) < 0.01
        visible = np.where(flip, ~visible, visible) & (born <= k)
        detections = []
        for i in np.flatnonzero(visible):
            z = state[i, :2] + L @ rng.standard_normal(2)
            detections.append(Detection(int(i) * 3 + 1, float(z[0]), float(z[1])))
            if rng.random() < 0.05:
                z2 = state[i, :2] + L @ rng.standard_normal(2)
                detections.append(Detection(int(i) * 3 + 1, float(z2[0]), float(z2[1])))
        rng.shuffle(detections)
        steps.append(detections)
    return steps


def test_agrees_with_filterpy_over_a_long_sequence_with_gaps() -> None:
    rng = np.random.default_rng(2024)
    steps = random_detections(rng, n_steps=3000, n_targets=6)
    bank = KalmanBank(Q_TABLE, R_TABLE, DT, V_RANGE)
    P0 = initial_covariance(R_TABLE, DT, V_RANGE)
    reference: dict[int, KalmanFilter] = {}
    last_seen: dict[int, float] = {}
    checked = 0
    for k, detections in enumerate(steps):
        t_s = k * DT
        bank.step(t_s, detections)
        for kf in reference.values():
            kf.predict()
        for d in detections:
            if d.target_id in reference:
                reference[d.target_id].update(np.array([d.x_m, d.y_m]))
            else:
                reference[d.target_id] = reference_filter(d, P0)
            last_seen[d.target_id] = t_s
        if k % 50 == 49 and reference:
            ids = sorted(reference)
            assert bank.target_ids == tuple(ids)
            means = np.array([reference[i].x.ravel() for i in ids])
            covs = np.array([reference[i].P for i in ids])
            np.testing.assert_allclose(
                bank.means(), means, rtol=1e-12, atol=1e-12 * np.abs(means).max()
            )
            np.testing.assert_allclose(
                bank.covariances(), covs, rtol=1e-12, atol=1e-12 * np.abs(covs).max()
            )
            ages = [t_s - last_seen[i] for i in ids]
            np.testing.assert_allclose(bank.ages_s(), ages, atol=1e-9)
            checked += 1
    assert checked > 50 and len(bank) == 6


def test_one_step_by_hand() -> None:
    # R = I, Q = I, dt = 0.5, v in [-1, 1] (v_R = 1): the axes decouple, and each is the 2x2
    # filter P0 = [[1, .5], [.5, 1]], P- = A P0 A^T + dt I = [[2.25, 1], [1, 1.5]].
    bank = KalmanBank(np.eye(4), np.eye(2), 0.5, (-1.0, 1.0))
    bank.step(0.0, [Detection(4, 0.0, 0.0)])
    np.testing.assert_allclose(bank.means(), [[0.0, 0.0, 0.0, 0.0]])
    P0 = np.array([[1, 0, 0.5, 0], [0, 1, 0, 0.5], [0.5, 0, 1, 0], [0, 0.5, 0, 1]])
    np.testing.assert_allclose(bank.covariances()[0], P0)

    bank.step(0.5, [Detection(4, 2.0, -1.0)])
    # S = 3.25, K = [9/13, 4/13]; innovations 2 and -1.
    np.testing.assert_allclose(bank.means()[0], [18 / 13, -9 / 13, 8 / 13, -4 / 13], rtol=1e-14)
    P_axis = np.array([[9 / 13, 4 / 13], [4 / 13, 31 / 26]])
    expected = np.zeros((4, 4))
    expected[np.ix_([0, 2], [0, 2])] = P_axis
    expected[np.ix_([1, 3], [1, 3])] = P_axis
    np.testing.assert_allclose(bank.covariances()[0], expected, atol=1e-14)
    (track,) = bank.tracks()
    assert track.target_id == 4 and track.age_s == 0.0
    assert track.covariance_matrix == pytest.approx(expected, abs=1e-14)


def test_undetected_targets_are_only_predicted() -> None:
    bank = KalmanBank(Q_TABLE, R_TABLE, DT, V_RANGE)
    bank.step(0.0, [Detection(1, 10.0, 20.0), Detection(2, 50.0, 60.0)])
    bank.step(0.1, [Detection(1, 10.5, 20.5), Detection(2, 50.0, 60.0)])
    before_mean, before_cov = bank.means(), bank.covariances()
    bank.step(0.2, [Detection(2, 50.0, 60.0)])  # target 1 out of the FOV: mu = 0 (5.5)
    A = ncv_transition(DT)
    np.testing.assert_allclose(bank.means()[0], A @ before_mean[0], rtol=1e-15)
    np.testing.assert_allclose(
        bank.covariances()[0], A @ before_cov[0] @ A.T + DT * Q_TABLE, rtol=1e-14
    )
    tracks = bank.tracks()
    assert [t.age_s for t in tracks] == pytest.approx([0.1, 0.0])


def test_several_steps_at_once_equal_empty_steps() -> None:
    one = KalmanBank(Q_TABLE, R_TABLE, DT, V_RANGE)
    many = KalmanBank(Q_TABLE, R_TABLE, DT, V_RANGE)
    for bank in (one, many):
        bank.step(0.0, [Detection(1, 0.0, 0.0)])
        bank.step(0.1, [Detection(1, 0.3, 0.1)])
    for k in range(2, 12):
        one.step(k * DT)
    many.step(1.1)
    np.testing.assert_allclose(many.means(), one.means(), rtol=1e-13)
    np.testing.assert_allclose(many.covariances(), one.covariances(), rtol=1e-13)
    with pytest.raises(ValueError, match="whole number"):
        many.step(1.15)
    with pytest.raises(ValueError, match="whole number"):
        many.step(1.0)


def test_periodic_area_agrees_with_the_unwrapped_filter() -> None:
    # On the torus, a filter fed wrapped measurements must equal the plain filter fed the
    # unwrapped ones, modulo the periods: innovations use the shortest periodic difference and
    # the estimate is wrapped into the area.
    area = Area(-100.0, 50.0, 900.0, 550.0, wrap=True)
    rng = np.random.default_rng(7)
    state = np.array([[850.0, 500.0, 2.5, 1.5], [0.0, 100.0, -2.0, -2.5]])
    plain = KalmanBank(Q_TABLE, R_TABLE, DT, V_RANGE)
    torus = KalmanBank(Q_TABLE, R_TABLE, DT, V_RANGE, area=area)
    A = ncv_transition(DT)
    for k in range(3000):
        state = state @ A.T
        seen = (k // 400) % 2 == 0  # observed 40 s, then 40 s unobserved
        z = state[:, :2] + rng.normal(0, 1.0, (2, 2))
        plain.step(k * DT, [Detection(i, *z[i]) for i in range(2)] if seen else [])
        wrapped = wrap_position(z, area)
        torus.step(k * DT, [Detection(i, *wrapped[i]) for i in range(2)] if seen else [])
        means = torus.means()
        assert np.all(means[:, :2] >= [area.x_min_m, area.y_min_m])
        assert np.all(means[:, :2] < [area.x_max_m, area.y_max_m])
    gap = periodic_delta(torus.means()[:, :2] - plain.means()[:, :2], area)
    np.testing.assert_allclose(gap, 0.0, atol=1e-8)
    np.testing.assert_allclose(torus.means()[:, 2:], plain.means()[:, 2:], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(torus.covariances(), plain.covariances(), rtol=1e-12)
    # Both targets crossed both edges: the plain estimates are outside the area.
    inside_x = (plain.means()[:, 0] >= area.x_min_m) & (plain.means()[:, 0] < area.x_max_m)
    inside_y = (plain.means()[:, 1] >= area.y_min_m) & (plain.means()[:, 1] < area.y_max_m)
    assert not np.any(inside_x | inside_y)


def test_wrap_innovation_across_the_edge() -> None:
    area = Area(0.0, 0.0, 1000.0, 500.0, wrap=True)
    bank = KalmanBank(np.eye(4), np.eye(2), 0.5, (-1.0, 1.0), area=area)
    bank.step(0.0, [Detection(1, 999.0, 499.0)])
    bank.step(0.5, [Detection(1, 1.0, 498.0)])  # 2 m to the right, across the edge
    # as the hand-computed case with innovation (2, -1): x = 999 + 18/13 wraps to 18/13 - 1
    np.testing.assert_allclose(
        bank.means()[0], [18 / 13 - 1.0, 499.0 - 9 / 13, 8 / 13, -4 / 13], rtol=1e-12
    )


def test_tracks_and_track_set() -> None:
    bank = KalmanBank(Q_TABLE, R_TABLE, DT, V_RANGE)
    bank.step(3.0, [Detection(9, 1.0, 2.0), Detection(2, 3.0, 4.0)])
    bank.step(3.1, [Detection(9, 1.0, 2.0)])
    tracks = bank.tracks()
    assert [t.target_id for t in tracks] == [2, 9] == list(bank.target_ids)
    assert tracks[0].mean == pytest.approx((3.0, 4.0, 0.0, 0.0))
    assert tracks[0].age_s == pytest.approx(0.1) and tracks[1].age_s == 0.0
    np.testing.assert_array_equal(tracks[1].covariance_matrix, bank.covariances()[1])
    track_set = bank.track_set()
    assert isinstance(track_set, TrackSet) and track_set.t_s == 3.1
    assert track_set.tracks == tracks


def test_remove() -> None:
    bank = KalmanBank(Q_TABLE, R_TABLE, DT, V_RANGE)
    bank.step(0.0, [Detection(i, float(i), 0.0) for i in (5, 1, 3)])
    bank.remove(3)
    assert bank.target_ids == (1, 5) and 3 not in bank and 5 in bank
    np.testing.assert_allclose(bank.means()[:, 0], [1.0, 5.0])
    with pytest.raises(KeyError, match="not tracked"):
        bank.remove(3)
    bank.step(0.1, [Detection(3, 7.0, 0.0)])  # a removed id starts afresh
    assert bank.target_ids == (1, 3, 5)
    assert bank.means()[1, 0] == 7.0


def test_initial_covariance_is_5_4b() -> None:
    P0 = initial_covariance(R_TABLE, DT, V_RANGE)
    v_r = 3.0  # (3 - (-3)) / 2
    np.testing.assert_allclose(P0[:2, :2], R_TABLE)
    np.testing.assert_allclose(P0[:2, 2:], v_r * DT * R_TABLE)
    np.testing.assert_allclose(P0[2:, :2], v_r * DT * R_TABLE)
    np.testing.assert_allclose(P0[2:, 2:], v_r * np.eye(2))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"dt_s": 0.0}, "dt_s"),
        ({"r": np.array([[1.0, 2.0], [2.0, 1.0]])}, "r must be positive definite"),
        ({"q_continuous": np.ones((3, 3))}, "q_continuous"),
        ({"v_range_mps": (3.0, -3.0)}, "v_range_mps"),
    ],
)
def test_bad_parameters(kwargs: dict[str, object], match: str) -> None:
    args: dict[str, object] = {
        "q_continuous": Q_TABLE,
        "r": R_TABLE,
        "dt_s": DT,
        "v_range_mps": V_RANGE,
    }
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        KalmanBank(**args)  # type: ignore[arg-type]


def test_an_indefinite_p0_is_refused_when_a_track_would_start_from_it() -> None:
    # Table 5.1's R and v_R give an indefinite P_0 at dt = 1 s
    bank = KalmanBank(Q_TABLE, R_TABLE, 1.0, V_RANGE)
    bank.add_track(1, np.zeros(4), np.eye(4), 0.0)  # known tracks do not need P_0
    bank.step(1.0, [Detection(1, 0.5, 0.5)])
    with pytest.raises(ValueError, match="P_0"):
        bank.step(2.0, [Detection(2, 10.0, 10.0)])


def test_add_track_starts_from_a_known_estimate_and_predicts_like_the_others() -> None:
    q = np.diag([0.5, 0.5, 0.0, 0.0])
    bank = KalmanBank(q, 5.0 * np.eye(2), 0.1, (0.0, 0.0))
    cov = np.diag([2.0, 3.0, 0.1, 0.1])
    bank.add_track(4, np.array([10.0, 20.0, 1.0, -1.0]), cov, 0.0)
    bank.add_track(1, np.array([0.0, 0.0, 0.0, 0.0]), np.zeros((4, 4)), 0.0)
    assert bank.target_ids == (1, 4)
    for k in range(1, 11):
        bank.step(0.1 * k)
    a = ncv_transition(0.1)
    p = cov
    for _ in range(10):
        p = a @ p @ a.T + 0.1 * q
    assert np.allclose(bank.covariances()[1], p, atol=1e-12)
    assert np.allclose(bank.means()[1], [11.0, 19.0, 1.0, -1.0])
    # tr(P_pos) of the zero-covariance track grows 1 m^2/s (Ny-Ålesund's sigma, 3.7.2)
    assert bank.tracks()[0].position_uncertainty_m2 == pytest.approx(1.0)
    with pytest.raises(ValueError, match="tracked already"):
        bank.add_track(4, np.zeros(4), np.eye(4))
