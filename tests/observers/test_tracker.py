"""Association and track management (sat_replay.observers.association, .tracker): GNN and
JPDA against brute force, the gate's chi-square probability, M-of-N confirmation, deletion,
two-point initiation, and clutter kept out of the confirmed tracks."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from sat_replay.observers.association import gate_threshold, gnn, jpda_weights
from sat_replay.observers.tracker import TrackerSettings, TrackManager, tracks_in_reach
from sat_replay.types import TrackEstimate

Q = 1e-4 * np.diag([10.0, 10.0, 50.0, 50.0])
R = np.array([[5.0, 2.5], [2.5, 5.0]])
DT = 0.1


def test_the_gate_keeps_a_true_detection_with_its_probability() -> None:
    rng = np.random.default_rng(0)
    d2 = (rng.standard_normal((200_000, 2)) ** 2).sum(axis=1)  # chi-square(2)
    for p in (0.9, 0.99):
        assert np.mean(d2 <= gate_threshold(p)) == pytest.approx(p, abs=0.003)


@pytest.mark.parametrize("seed", range(30))
def test_gnn_is_the_cheapest_assignment(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n_t, n_d = rng.integers(1, 5), rng.integers(1, 5)
    d2 = rng.uniform(0, 14, size=(n_t, n_d))
    gamma = gate_threshold(0.99)
    pairs = gnn(d2, gamma)
    assert len({t for t, _ in pairs}) == len(pairs) == len({j for _, j in pairs})

    def cost(assignment: list[tuple[int, int]]) -> float:
        missed = n_t - len(assignment)
        return sum(math.sqrt(d2[t, j]) for t, j in assignment) + missed * math.sqrt(gamma)

    best = math.inf
    for choice in itertools.product(*[[-1, *range(n_d)] for _ in range(n_t)]):
        used = [j for j in choice if j >= 0]
        if len(used) != len(set(used)) or any(
            j >= 0 and d2[t, j] > gamma for t, j in enumerate(choice)
        ):
            continue
        best = min(best, cost([(t, j) for t, j in enumerate(choice) if j >= 0]))
    assert cost(pairs) == pytest.approx(best)


@pytest.mark.parametrize("seed", range(20))
def test_jpda_weights_are_the_marginals_of_the_joint_events(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n_t, n_d = rng.integers(1, 5), rng.integers(1, 5)
    ratios = np.where(rng.random((n_t, n_d)) < 0.6, rng.uniform(0.1, 5.0, (n_t, n_d)), 0.0)
    miss = 0.1
    beta = jpda_weights(ratios, miss)
    expected = np.zeros((n_t, n_d + 1))
    for choice in itertools.product(*[[-1, *range(n_d)] for _ in range(n_t)]):
        used = [j for j in choice if j >= 0]
        if len(used) != len(set(used)) or any(
            j >= 0 and ratios[t, j] == 0 for t, j in enumerate(choice)
        ):
            continue
        w = math.prod(miss if j < 0 else ratios[t, j] for t, j in enumerate(choice))
        for t, j in enumerate(choice):
            expected[t, j + 1] += w
    expected /= expected.sum(axis=1, keepdims=True)
    np.testing.assert_allclose(beta, expected, rtol=1e-12, atol=1e-15)


def _manager(**settings: object) -> TrackManager:
    return TrackManager(TrackerSettings(**settings), Q, R, DT, (-3.0, 3.0), None, 200.0)  # type: ignore[arg-type]


def _fly(manager: TrackManager, scans: list[np.ndarray]) -> None:
    for k, z in enumerate(scans):
        manager.scan(round((k + 1) * DT, 9), np.array([[0.0, 0.0]]), z)


def test_a_target_is_confirmed_at_its_third_hit() -> None:
    rng = np.random.default_rng(1)
    target = np.array([50.0, -20.0])
    manager = _manager(confirm_hits=3, confirm_window=5)
    confirmed_at = []
    for k in range(6):
        z = (target + rng.multivariate_normal([0, 0], R))[None, :]
        manager.scan(round((k + 1) * DT, 9), np.array([[0.0, 0.0]]), z)
        confirmed_at.append(manager.n_confirmed)
    assert confirmed_at == [0, 0, 1, 1, 1, 1]  # candidate, tentative (2 hits), confirmed (3)
    confirmed, tentative = manager.tracks()
    assert len(confirmed) == 1 and not tentative
    assert np.hypot(*(np.array(confirmed[0].mean[:2]) - target)) < 5.0


def test_a_confirmed_track_is_deleted_after_its_misses_in_the_fov() -> None:
    rng = np.random.default_rng(2)
    target = np.array([30.0, 30.0])
    manager = _manager(delete_misses=4)
    scans = [(target + rng.multivariate_normal([0, 0], R))[None, :] for _ in range(5)]
    _fly(manager, scans + [np.empty((0, 2))] * 3)
    assert manager.n_confirmed == 1
    _fly_more = [np.empty((0, 2))]
    manager.scan(round(9 * DT, 9), np.array([[0.0, 0.0]]), _fly_more[0])
    assert len(manager) == 0


def test_a_track_out_of_the_fov_is_not_missed_but_is_lost_by_its_uncertainty() -> None:
    rng = np.random.default_rng(3)
    target = np.array([30.0, 30.0])
    manager = _manager(delete_misses=2, delete_trace_m2=400.0)
    _fly(manager, [(target + rng.multivariate_normal([0, 0], R))[None, :] for _ in range(4)])
    far = np.array([[5000.0, 5000.0]])
    t = 4 * DT
    for _ in range(20):
        t = round(t + DT, 9)
        manager.scan(t, far, np.empty((0, 2)))
    assert manager.n_confirmed == 1  # not seen, not missed
    while len(manager) and t < 100:
        t = round(t + 10 * DT, 9)
        manager.scan(t, far, np.empty((0, 2)))
    assert len(manager) == 0 and t < 100  # its variance grew past the limit: lost


@pytest.mark.parametrize("association", ["gnn", "jpda"])
def test_clutter_alone_is_never_confirmed(association: str) -> None:
    rng = np.random.default_rng(4)
    manager = _manager(association=association, clutter_per_scan=5.0)
    tentative = 0
    for k in range(2000):
        n = rng.poisson(5.0)
        radius, angle = 200.0 * np.sqrt(rng.random(n)), 2 * math.pi * rng.random(n)
        z = np.column_stack([radius * np.cos(angle), radius * np.sin(angle)])
        manager.scan(round((k + 1) * DT, 9), np.array([[0.0, 0.0]]), z)
        tentative += len(manager)
    assert manager.n_confirmed == 0
    assert tentative / 2000 < 0.5  # two-point initiation: few tentative tracks at a time


@pytest.mark.parametrize("association", ["gnn", "jpda"])
def test_targets_are_found_through_clutter_and_misses(association: str) -> None:
    rng = np.random.default_rng(5)
    targets = np.array([[-80.0, 0.0], [60.0, 50.0], [0.0, -120.0]])
    manager = _manager(association=association, p_detect=0.8, clutter_per_scan=3.0)
    for k in range(300):
        seen = rng.random(3) < 0.8
        z = targets[seen] + rng.multivariate_normal([0, 0], R, size=int(seen.sum()))
        n = rng.poisson(3.0)
        radius, angle = 200.0 * np.sqrt(rng.random(n)), 2 * math.pi * rng.random(n)
        z = np.vstack([z, np.column_stack([radius * np.cos(angle), radius * np.sin(angle)])])
        manager.scan(round((k + 1) * DT, 9), np.array([[0.0, 0.0]]), rng.permutation(z))
    confirmed, _ = manager.tracks()
    assert len(confirmed) == 3
    found = np.array(sorted(t.mean[:2] for t in confirmed))
    np.testing.assert_allclose(found, np.array(sorted(map(tuple, targets))), atol=3.0)


def test_lost_tracks_are_out_of_reach() -> None:
    tight = TrackEstimate(0, (0.0, 0.0, 0.0, 0.0), tuple(np.eye(4).ravel()), age_s=1.0)
    wide = TrackEstimate(1, (0.0, 0.0, 0.0, 0.0), tuple((1e4 * np.eye(4)).ravel()), age_s=1.0)
    old = TrackEstimate(2, (0.0, 0.0, 0.0, 0.0), tuple(np.eye(4).ravel()), age_s=500.0)
    assert tracks_in_reach((tight, wide, old), 1e3, 100.0) == (tight,)
    assert tracks_in_reach((tight, wide, old), 0.0, 0.0) == (tight, wide, old)
