"""Benchmark the observers of a Table 5.1 mission: the Kalman bank, the probability map, the NVP.

A mission of 1800 s at dt = 0.1 s (18 000 steps) with 10 targets moving by (5.1) on the
2200 x 1600 m wrapping area; a point flying random waypoints at 22 m/s detects the targets
within 200 m (across the edges). The detections are generated first, then timed:

* the numpy ``KalmanBank`` (no wrap, so that it computes exactly what filterpy computes),
* one filterpy ``KalmanFilter`` per target on the same detections (the reference),
* the ``KalmanBank`` on the wrapping area (what the mission loop runs),
* the ``ProbabilityMap`` on the 11 x 8 grid (cell 200 m) following the point,
* ``necessary_visitation_periods`` for the 10 tracks, as at each replanning.

Prints one JSON object a line; times are the best of ``--repeat`` runs, in seconds. The machine
is shared (2 cores with other work), so treat the numbers as indicative.

    .venv/bin/python -m tools.bench_observers [--repeat 3] [--seed 0]
"""

from __future__ import annotations

import argparse
import json
import os
import time
from collections.abc import Callable

import numpy as np
from filterpy.kalman import KalmanFilter

from sat_replay.observers import (
    KalmanBank,
    ProbabilityMap,
    ncv_transition,
    necessary_visitation_periods,
    periodic_delta,
    wrap_position,
)
from sat_replay.types import Area, Detection

DT_S = 0.1
DURATION_S = 1800.0
N_TARGETS = 10
FOV_RADIUS_M = 200.0
UAV_SPEED_MPS = 22.0
AREA = Area(0.0, 0.0, 2200.0, 1600.0, wrap=True)
Q = 1e-4 * np.array([[10, 1, 1, 1], [1, 10, 1, 1], [1, 1, 50, 1], [1, 1, 1, 50]], dtype=float)
R = np.array([[5.0, 2.5], [2.5, 5.0]])
V_RANGE_MPS = (-3.0, 3.0)


def simulate(seed: int) -> tuple[np.ndarray, list[list[Detection]]]:
    """UAV positions (n, 2) and the detections of each step."""
    rng = np.random.default_rng(seed)
    n_steps = round(DURATION_S / DT_S)
    low = np.array([AREA.x_min_m, AREA.y_min_m])
    size = np.array([AREA.width_m, AREA.height_m])
    state = np.hstack([low + rng.random((N_TARGETS, 2)) * size, rng.uniform(-3, 3, (N_TARGETS, 2))])
    A = ncv_transition(DT_S)
    noise = np.linalg.cholesky(DT_S * Q)
    meas = np.linalg.cholesky(R)
    uav = np.array([150.0, 200.0])
    goal = low + rng.random(2) * size
    uavs = np.empty((n_steps, 2))
    detections: list[list[Detection]] = []
    for k in range(n_steps):
        state = state @ A.T + rng.standard_normal((N_TARGETS, 4)) @ noise.T
        state[:, :2] = wrap_position(state[:, :2], AREA)
        to_goal = goal - uav
        if np.hypot(*to_goal) < UAV_SPEED_MPS * DT_S:
            goal = low + rng.random(2) * size
        uav = uav + UAV_SPEED_MPS * DT_S * to_goal / max(np.hypot(*to_goal), 1e-9)
        uavs[k] = uav
        gap = periodic_delta(state[:, :2] - uav, AREA)
        seen = np.flatnonzero(np.hypot(gap[:, 0], gap[:, 1]) <= FOV_RADIUS_M)
        z = wrap_position(state[seen, :2] + rng.standard_normal((len(seen), 2)) @ meas.T, AREA)
        detections.append(
            [Detection(int(i), float(x), float(y)) for i, (x, y) in zip(seen, z, strict=True)]
        )
    return uavs, detections


def filter_steps(detections: list[list[Detection]]) -> int:
    """Sum over steps of the filters alive (a target's filter starts at its first detection)."""
    first: dict[int, int] = {}
    for k, step_detections in enumerate(detections):
        for d in step_detections:
            first.setdefault(d.target_id, k)
    return sum(len(detections) - k for k in first.values())


def run_bank(detections: list[list[Detection]], area: Area | None) -> KalmanBank:
    bank = KalmanBank(Q, R, DT_S, V_RANGE_MPS, area=area)
    for k, step_detections in enumerate(detections):
        bank.step(k * DT_S, step_detections)
    return bank


def run_filterpy(detections: list[list[Detection]]) -> dict[int, KalmanFilter]:
    A = ncv_transition(DT_S)
    H = np.hstack([np.eye(2), np.zeros((2, 2))])
    P0 = KalmanBank(Q, R, DT_S, V_RANGE_MPS).initial_covariance
    filters: dict[int, KalmanFilter] = {}
    for step_detections in detections:
        for kf in filters.values():
            kf.predict()
        for d in step_detections:
            kf = filters.get(d.target_id)
            if kf is not None:
                kf.update(np.array([d.x_m, d.y_m]))
                continue
            kf = KalmanFilter(dim_x=4, dim_z=2)
            kf.F, kf.H, kf.Q, kf.R = A.copy(), H.copy(), DT_S * Q, R.copy()
            kf.x = np.array([[d.x_m], [d.y_m], [0.0], [0.0]])
            kf.P = P0.copy()
            filters[d.target_id] = kf
    return filters


def run_map(uavs: np.ndarray) -> ProbabilityMap:
    pmap = ProbabilityMap(AREA, FOV_RADIUS_M, N_TARGETS)
    for uav in uavs:
        pmap.step(DT_S, uav[None, :], N_TARGETS)
    return pmap


def best_of(repeat: int, fn: Callable[[], object]) -> tuple[float, object]:
    best, result = float("inf"), None
    for _ in range(repeat):
        start = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - start)
    return best, result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    uavs, detections = simulate(args.seed)
    n_steps = len(detections)
    common = {"steps": n_steps, "targets": N_TARGETS, "dt_s": DT_S}
    print(
        json.dumps(
            {
                "bench": "scenario",
                **common,
                "steps_with_detections": sum(1 for d in detections if d),
                "detections": sum(len(d) for d in detections),
                "filter_steps": filter_steps(detections),
                "cpu_count": os.cpu_count(),
                "load_avg_1min": os.getloadavg()[0],
            }
        )
    )

    wall, bank = best_of(args.repeat, lambda: run_bank(detections, None))
    print(json.dumps({"bench": "kalman_bank_numpy", **common, "wall_s": wall}))
    wall_fp, filters = best_of(args.repeat, lambda: run_filterpy(detections))
    assert isinstance(bank, KalmanBank) and isinstance(filters, dict)
    ids = bank.target_ids
    fp_means = np.array([filters[i].x.ravel() for i in ids])
    fp_covs = np.array([filters[i].P for i in ids])
    diff = max(
        float(np.abs(bank.means() - fp_means).max() / np.abs(fp_means).max()),
        float(np.abs(bank.covariances() - fp_covs).max() / np.abs(fp_covs).max()),
    )
    print(
        json.dumps(
            {
                "bench": "kalman_filterpy",
                **common,
                "wall_s": wall_fp,
                "speedup_numpy": wall_fp / wall,
                "max_rel_diff_vs_bank": diff,
            }
        )
    )
    wall, _ = best_of(args.repeat, lambda: run_bank(detections, AREA))
    print(json.dumps({"bench": "kalman_bank_numpy_wrap", **common, "wall_s": wall}))

    wall, pmap = best_of(args.repeat, lambda: run_map(uavs))
    assert isinstance(pmap, ProbabilityMap)
    print(
        json.dumps(
            {
                "bench": "probability_map",
                "steps": n_steps,
                "grid": [pmap.nx, pmap.ny],
                "wall_s": wall,
                "final_mean_p": float(pmap.values.mean()),
            }
        )
    )

    P_batch = bank.covariances()
    calls = 1000
    wall, _ = best_of(
        args.repeat,
        lambda: [
            necessary_visitation_periods(P_batch, Q, DT_S, FOV_RADIUS_M, 0.85) for _ in range(calls)
        ],
    )
    print(
        json.dumps(
            {
                "bench": "nvp_batch",
                "tracks": len(P_batch),
                "calls": calls,
                "wall_s": wall,
                "per_call_us": wall / calls * 1e6,
            }
        )
    )


if __name__ == "__main__":
    main()
