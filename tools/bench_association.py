"""Benchmark: one scan's association and update, the project's track manager against Stone Soup
(the tests' oracle, a dev extra): 10 confirmed tracks, one detection near each and 5 false
alarms, GNN and JPDA. Prints one JSON object per line with the median time per scan.

    .venv/bin/python -m tools.bench_association [--scans 200]
"""

from __future__ import annotations

import argparse
import datetime
import json
import math
import os
import statistics
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

from sat_replay.observers.association import gate_threshold
from sat_replay.observers.tracker import TrackerSettings, TrackManager

DT = 0.1
Q = 1e-4 * np.diag([10.0, 10.0, 50.0, 50.0])
R = np.array([[5.0, 2.5], [2.5, 5.0]])
N_TRACKS, N_CLUTTER = 10, 5
T0 = datetime.datetime(2026, 1, 1)


def _scene(rng: np.random.Generator) -> tuple[list[tuple[np.ndarray, np.ndarray]], np.ndarray]:
    tracks = []
    for i in range(N_TRACKS):
        mean = np.array([40.0 * (i % 5), 40.0 * (i // 5), rng.uniform(-2, 2), rng.uniform(-2, 2)])
        tracks.append((mean, np.diag([20.0, 20.0, 1.0, 1.0])))
    z = [m[:2] + DT * m[2:] + rng.normal(scale=2.0, size=2) for m, _ in tracks]
    z += [rng.uniform(-20.0, 180.0, size=2) for _ in range(N_CLUTTER)]
    return tracks, np.array(z)


def ours(association: str, scenes: list) -> list[float]:
    settings = TrackerSettings(association=association, p_detect=0.9, clutter_per_scan=N_CLUTTER)
    times = []
    for tracks, z in scenes:
        manager = TrackManager(settings, Q, R, DT, (-3.0, 3.0), None, 200.0)
        for m, P in tracks:
            manager.add_track(m, P, 0.0)
        t0 = time.perf_counter()
        manager.scan(DT, np.array([[80.0, 20.0]]), z)
        times.append(time.perf_counter() - t0)
    return times


def stone_soup(association: str, scenes: list) -> list[float]:
    from stonesoup.dataassociator.neighbour import GNNWith2DAssignment
    from stonesoup.dataassociator.probability import JPDA
    from stonesoup.functions import gm_reduce_single
    from stonesoup.hypothesiser.distance import DistanceHypothesiser
    from stonesoup.hypothesiser.probability import PDAHypothesiser
    from stonesoup.measures import Mahalanobis
    from stonesoup.models.measurement.linear import LinearGaussian
    from stonesoup.models.transition.linear import LinearGaussianTimeInvariantTransitionModel
    from stonesoup.predictor.kalman import KalmanPredictor
    from stonesoup.types.detection import Detection
    from stonesoup.types.state import GaussianState
    from stonesoup.types.track import Track
    from stonesoup.updater.kalman import KalmanUpdater

    from sat_replay.observers.kalman import ncv_transition

    predictor = KalmanPredictor(
        LinearGaussianTimeInvariantTransitionModel(
            transition_matrix=ncv_transition(DT), covariance_matrix=DT * Q
        )
    )
    measurement = LinearGaussian(ndim_state=4, mapping=(0, 1), noise_covar=R)
    updater = KalmanUpdater(measurement)
    if association == "gnn":
        hypothesiser = DistanceHypothesiser(
            predictor, updater, Mahalanobis(), missed_distance=math.sqrt(gate_threshold(0.99))
        )
        associator = GNNWith2DAssignment(hypothesiser)
    else:
        density = N_CLUTTER / (math.pi * 200.0**2)
        associator = JPDA(
            PDAHypothesiser(
                predictor, updater, density, prob_detect=0.9, prob_gate=0.99, include_all=False
            )
        )
    t1 = T0 + datetime.timedelta(seconds=DT)
    times = []
    for tracks, z in scenes:
        theirs = [Track([GaussianState(m.reshape(4, 1), P, timestamp=T0)]) for m, P in tracks]
        detections = {
            Detection(zj.reshape(2, 1), timestamp=t1, measurement_model=measurement) for zj in z
        }
        t0 = time.perf_counter()
        hypotheses = associator.associate(theirs, detections, t1)
        for track in theirs:
            hyp = hypotheses[track]
            if association == "gnn":
                track.append(updater.update(hyp) if hyp.measurement else hyp.prediction)
                continue
            states = [updater.update(h) if h else h.prediction for h in hyp]
            weights = np.array([float(h.probability) for h in hyp])
            gm_reduce_single(
                np.hstack([s.state_vector for s in states]),
                np.stack([s.covar for s in states], axis=2),
                weights / weights.sum(),
            )
        times.append(time.perf_counter() - t0)
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--scans", type=int, default=200)
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    scenes = [_scene(rng) for _ in range(args.scans)]
    load = os.getloadavg()[0]
    for association in ("gnn", "jpda"):
        for name, run in (("sat_replay", ours), ("stonesoup", stone_soup)):
            times = run(association, scenes)
            print(
                json.dumps(
                    {
                        "bench": f"association-{association}-{name}",
                        "tracks": N_TRACKS,
                        "detections": N_TRACKS + N_CLUTTER,
                        "scans": args.scans,
                        "median_scan_us": round(1e6 * statistics.median(times), 1),
                        "load_avg_1min": round(load, 2),
                    }
                )
            )


if __name__ == "__main__":
    main()
