"""Timing of planners/dubins.py, one JSON object per line (never asserted in tests).

Usage: ``.venv/bin/python -m tools.bench_dubins [--calls N] [--seed S]``. Figures are wall-clock
medians of 5 repeats on whatever machine runs this (shared cores make them noisy); OMPL's
DubinsStateSpace.distance is timed beside ours when it can be imported.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from collections.abc import Callable

import numpy as np

from planners.geometry.dubins import (
    dubins_distance,
    dubins_distance_to_point,
    dubins_distances_to_points,
    dubins_path,
    sample_path,
)

RADIUS_M = 105.8  # Tables 4.1 / 5.1


def _median_us(run: Callable[[], object], calls: int, repeats: int = 5) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        run()
        times.append((time.perf_counter() - t0) / calls * 1e6)
    return statistics.median(times)


def _emit(name: str, us_per_call: float, **extra: object) -> None:
    print(json.dumps({"bench": name, "us_per_call": round(us_per_call, 3), **extra}), flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=5000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    n = args.calls
    starts = [(*rng.uniform(-2000, 2000, 2), rng.uniform(-np.pi, np.pi)) for _ in range(n)]
    goals = [(*rng.uniform(-2000, 2000, 2), rng.uniform(-np.pi, np.pi)) for _ in range(n)]
    points = [g[:2] for g in goals]

    def pose_to_pose() -> None:
        for a, b in zip(starts, goals, strict=True):
            dubins_distance(a, b, RADIUS_M)

    def pose_to_point() -> None:
        for a, p in zip(starts, points, strict=True):
            dubins_distance_to_point(a, p, RADIUS_M)

    _emit("dubins_distance", _median_us(pose_to_pose, n), calls=n)
    _emit("dubins_distance_to_point", _median_us(pose_to_point, n), calls=n)

    batch = np.array(points[:19])
    reps = max(1, n // 19)

    def batched() -> None:
        for a in starts[:reps]:
            dubins_distances_to_points(a, batch, RADIUS_M)

    _emit("dubins_distances_to_points_k19", _median_us(batched, reps), calls=reps)

    path = dubins_path((0.0, 0.0, 0.0), (1500.0, 800.0, 2.0), RADIUS_M)
    _emit(
        "sample_path_1m_step",
        _median_us(lambda: sample_path(path, 1.0), 1, repeats=20),
        path_length_m=round(path.length, 3),
    )

    try:
        from ompl import base as ob
    except ImportError:
        print(json.dumps({"bench": "ompl_distance", "skipped": "ompl not importable"}))
        return
    space = ob.DubinsStateSpace(RADIUS_M)
    states = []
    for a, b in zip(starts, goals, strict=True):
        sa, sb = space.allocState(), space.allocState()
        sa.setX(a[0]), sa.setY(a[1]), sa.setYaw(a[2])
        sb.setX(b[0]), sb.setY(b[1]), sb.setYaw(b[2])
        states.append((sa, sb))

    def ompl_run() -> None:
        for sa, sb in states:
            space.distance(sa, sb)

    _emit("ompl_distance", _median_us(ompl_run, n), calls=n)


if __name__ == "__main__":
    main()
