"""Stone Soup as the oracle of the association and the tracking metrics: on the same tracks
and detections, its Kalman predictor and updater with GNN (2-D assignment) and JPDA give the
same associations and estimates as the project's track manager, and its GOSPA the same value
and parts as :mod:`sat_replay.gospa`."""

from __future__ import annotations

import datetime
import math

import numpy as np
import pytest

from sat_replay.gospa import gospa
from sat_replay.observers.association import gate_threshold
from sat_replay.observers.kalman import ncv_transition
from sat_replay.observers.tracker import TrackerSettings, TrackManager

stonesoup = pytest.importorskip("stonesoup")

from stonesoup.dataassociator.neighbour import GNNWith2DAssignment  # noqa: E402
from stonesoup.dataassociator.probability import JPDA  # noqa: E402
from stonesoup.functions import gm_reduce_single  # noqa: E402
from stonesoup.hypothesiser.distance import DistanceHypothesiser  # noqa: E402
from stonesoup.hypothesiser.probability import PDAHypothesiser  # noqa: E402
from stonesoup.measures import Mahalanobis  # noqa: E402
from stonesoup.metricgenerator.ospametric import GOSPAMetric  # noqa: E402
from stonesoup.models.measurement.linear import LinearGaussian  # noqa: E402
from stonesoup.models.transition.linear import (  # noqa: E402
    LinearGaussianTimeInvariantTransitionModel,
)
from stonesoup.predictor.kalman import KalmanPredictor  # noqa: E402
from stonesoup.types.detection import Detection  # noqa: E402
from stonesoup.types.state import GaussianState, State  # noqa: E402
from stonesoup.types.track import Track  # noqa: E402
from stonesoup.updater.kalman import KalmanUpdater  # noqa: E402

DT = 0.5
Q = 1e-2 * np.array(
    [[1.0, 0.1, 0.1, 0.1], [0.1, 1.0, 0.1, 0.1], [0.1, 0.1, 5.0, 0.1], [0.1, 0.1, 0.1, 5.0]]
)
R = np.array([[5.0, 1.0], [1.0, 4.0]])
T0 = datetime.datetime(2026, 1, 1)


def _tracks(rng: np.random.Generator, n: int) -> list[tuple[np.ndarray, np.ndarray]]:
    out = []
    for i in range(n):
        mean = np.array([30.0 * i, 10.0 * (i % 2), rng.uniform(-2, 2), rng.uniform(-2, 2)])
        root = rng.normal(size=(4, 4))
        cov = np.diag([20.0, 25.0, 2.0, 2.0]) + 0.5 * root @ root.T
        out.append((mean, cov))
    return out


def _detections(rng: np.random.Generator, tracks: list, clutter: int) -> np.ndarray:
    """Detections near the predicted tracks (two near each of the close pair) and clutter."""
    z = [m[:2] + DT * m[2:] + rng.normal(scale=3.0, size=2) for m, _ in tracks]
    z.append(tracks[0][0][:2] + rng.normal(scale=4.0, size=2))  # a second one in a shared gate
    z += [rng.uniform(-20, 100, size=2) for _ in range(clutter)]
    return np.array(z)


def _ours(association: str, tracks: list, z: np.ndarray, p_detect: float, clutter: float):
    settings = TrackerSettings(
        association=association, gate_probability=0.99, p_detect=p_detect, clutter_per_scan=clutter
    )
    manager = TrackManager(settings, Q, R, DT, (-3.0, 3.0), None, fov_radius_m=200.0)
    ids = [manager.add_track(m, P, 0.0) for m, P in tracks]
    manager.scan(DT, np.array([[40.0, 0.0]]), z)
    predicted = np.array([ncv_transition(DT) @ m for m, _ in tracks])
    updated = ~np.all(np.isclose(manager.bank.means()[: len(tracks)], predicted), axis=1)
    assert updated.sum() >= 2  # the scan is associated, not only predicted
    means = manager.bank.means()
    covs = manager.bank.covariances()
    return ids, means, covs


def _models():
    transition = LinearGaussianTimeInvariantTransitionModel(
        transition_matrix=ncv_transition(DT), covariance_matrix=DT * Q
    )
    measurement = LinearGaussian(ndim_state=4, mapping=(0, 1), noise_covar=R)
    return KalmanPredictor(transition), KalmanUpdater(measurement), measurement


def _theirs_tracks(tracks: list) -> list[Track]:
    return [Track([GaussianState(m.reshape(4, 1), P, timestamp=T0)]) for m, P in tracks]


@pytest.mark.parametrize("seed", range(6))
def test_gnn_gives_stone_soups_assignment_and_estimates(seed: int) -> None:
    rng = np.random.default_rng(seed)
    tracks = _tracks(rng, 3)
    z = _detections(rng, tracks, clutter=3)
    _, means, covs = _ours("gnn", tracks, z, 1.0, 0.0)
    predictor, updater, measurement = _models()
    hypothesiser = DistanceHypothesiser(
        predictor, updater, measure=Mahalanobis(), missed_distance=math.sqrt(gate_threshold(0.99))
    )
    theirs = _theirs_tracks(tracks)
    t1 = T0 + datetime.timedelta(seconds=DT)
    detections = {
        Detection(zj.reshape(2, 1), timestamp=t1, measurement_model=measurement) for zj in z
    }
    hypotheses = GNNWith2DAssignment(hypothesiser).associate(theirs, detections, t1)
    for row, track in enumerate(theirs):
        hyp = hypotheses[track]
        state = updater.update(hyp) if hyp.measurement else hyp.prediction
        np.testing.assert_allclose(means[row], np.ravel(state.state_vector), rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(covs[row], state.covar, rtol=1e-8, atol=1e-9)


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize(("p_detect", "clutter"), [(0.9, 5.0), (0.7, 1.0)])
def test_jpda_gives_stone_soups_weights_and_estimates(
    seed: int, p_detect: float, clutter: float
) -> None:
    rng = np.random.default_rng(100 + seed)
    tracks = _tracks(rng, 3)
    z = _detections(rng, tracks, clutter=4)
    _, means, covs = _ours("jpda", tracks, z, p_detect, clutter)
    predictor, updater, measurement = _models()
    density = clutter / (math.pi * 200.0**2)
    hypothesiser = PDAHypothesiser(
        predictor, updater, clutter_spatial_density=density, prob_detect=p_detect, prob_gate=0.99
    )
    theirs = _theirs_tracks(tracks)
    t1 = T0 + datetime.timedelta(seconds=DT)
    detections = {
        Detection(zj.reshape(2, 1), timestamp=t1, measurement_model=measurement) for zj in z
    }
    hypotheses = JPDA(hypothesiser).associate(theirs, detections, t1)
    for row, track in enumerate(theirs):
        states, weights = [], []
        for hyp in hypotheses[track]:
            states.append(updater.update(hyp) if hyp.measurement else hyp.prediction)
            weights.append(float(hyp.probability))
        mean, cov = gm_reduce_single(
            np.array([np.ravel(s.state_vector) for s in states]).T.reshape(4, -1),
            np.stack([s.covar for s in states], axis=2),
            np.array(weights),
        )
        np.testing.assert_allclose(means[row], np.ravel(mean), rtol=1e-7, atol=1e-7)
        np.testing.assert_allclose(covs[row], cov, rtol=1e-6, atol=1e-7)


@pytest.mark.parametrize("seed", range(8))
def test_gospa_is_stone_soups(seed: int) -> None:
    rng = np.random.default_rng(seed)
    truth = rng.uniform(0, 500, size=(rng.integers(0, 7), 2))
    tracks = rng.uniform(0, 500, size=(rng.integers(0, 7), 2))
    c, p = 200.0, 2.0
    distance, localisation, pairs = gospa(truth, tracks, c, p)
    metric = GOSPAMetric(c=c, p=p)
    theirs, _ = metric.compute_gospa_metric(
        [State(y.reshape(2, 1), timestamp=T0) for y in tracks],
        [State(x.reshape(2, 1), timestamp=T0) for x in truth],
    )
    value = theirs.value
    unassigned_cost = 0.5 * c**p
    assert distance == pytest.approx(value["distance"], rel=1e-12, abs=1e-9)
    assert localisation == pytest.approx(value["localisation"], rel=1e-12, abs=1e-9)
    assert (len(truth) - len(pairs)) * unassigned_cost == pytest.approx(value["missed"])
    assert (len(tracks) - len(pairs)) * unassigned_cost == pytest.approx(value["false"])
