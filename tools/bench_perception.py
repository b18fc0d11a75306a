"""Benchmark: the 1800 s ``sat`` mission with ``lawnmower``, 10 targets, unlabelled detections
with 5 false alarms a scan and p_detect 0.9, associated by GNN and by JPDA (goal: at least
500x faster than real time), beside the same mission with the thesis's ideal sensor (labelled,
no misses, no clutter) as the reference. Not recorded. Prints one JSON object per line.

Each line gives the wall and CPU time of the best of ``--repeat`` interleaved runs, the speed
against real time by both, the host's load average at the start (the machine is shared: CPU
time is the steadier figure), and the track manager's time per scan (the association and
track management cost, measured around ``TrackManager.scan``).

    .venv/bin/python -m tools.bench_perception [--repeat 3] [--duration 1800]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from sat_replay.errors import ParameterError, PlannerError
from sat_replay.mission.run import prepare, run_prepared
from sat_replay.observers.tracker import TrackManager
from sat_replay.scenarios.base import parse_assignments

ERRORS = ["objects=10", "p_detect=0.9", "clutter_per_scan=5", "labelled=false"]
CASES = {
    "ideal-10-targets": ["objects=10"],
    "clutter-gnn": [*ERRORS, "association=gnn"],
    "clutter-jpda": [*ERRORS, "association=jpda"],
}


class _ScanClock:
    """Wraps TrackManager.scan to time it (calls and seconds)."""

    def __init__(self) -> None:
        self.calls = 0
        self.seconds = 0.0
        self._scan = TrackManager.scan

    def __enter__(self) -> _ScanClock:
        clock, scan = self, self._scan

        def timed(manager: TrackManager, *args: object) -> None:
            t0 = time.perf_counter()
            scan(manager, *args)  # type: ignore[arg-type]
            clock.seconds += time.perf_counter() - t0
            clock.calls += 1

        TrackManager.scan = timed  # type: ignore[method-assign]
        return self

    def __exit__(self, *_: object) -> None:
        TrackManager.scan = self._scan  # type: ignore[method-assign]


def run_once(sets: list[str], duration_s: float) -> dict[str, float]:
    mission = prepare("sat", "lawnmower", 1, parse_assignments(sets), {}, duration_s)
    with _ScanClock() as clock:
        wall0, cpu0 = time.perf_counter(), time.process_time()
        result = run_prepared(mission, None)
        wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    summary = result.summary()
    return {
        "wall_s": wall,
        "cpu_s": cpu,
        "scan_us": 1e6 * clock.seconds / clock.calls if clock.calls else 0.0,
        "score_H": summary["score_H"],
        "gospa_m": summary["gospa_m"],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--duration", type=float, default=1800.0)
    args = parser.parse_args()
    try:
        for sets in CASES.values():
            prepare("sat", "lawnmower", 1, parse_assignments(sets), {}, args.duration)
    except (PlannerError, ParameterError) as exc:
        sys.exit(f"bench_perception: {exc}")
    load = os.getloadavg()[0]
    runs: dict[str, list[dict[str, float]]] = {name: [] for name in CASES}
    for _ in range(args.repeat):
        for name, sets in CASES.items():
            runs[name].append(run_once(sets, args.duration))
    for name, sets in CASES.items():
        best = min(runs[name], key=lambda r: r["cpu_s"])
        print(
            json.dumps(
                {
                    "bench": f"perception-{name}",
                    "set": sets,
                    "duration_s": args.duration,
                    "repeat": args.repeat,
                    "wall_s": round(best["wall_s"], 3),
                    "cpu_s": round(best["cpu_s"], 3),
                    "x_real_time_wall": round(args.duration / best["wall_s"], 1),
                    "x_real_time_cpu": round(args.duration / best["cpu_s"], 1),
                    "manager_scan_us": round(best["scan_us"], 1),
                    "score_H": round(best["score_H"], 4),
                    "gospa_m": round(best["gospa_m"], 2),
                    "load_avg_1min": round(load, 2),
                    "goal_met": args.duration / best["cpu_s"] >= 500.0,
                }
            )
        )


if __name__ == "__main__":
    main()
