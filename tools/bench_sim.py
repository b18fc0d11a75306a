"""Benchmark: the 1800 s ``sat`` mission of Table 5.1 with ``lawnmower``, recorded to MCAP
(goal: at least 500x faster than real time, under 3.6 s), and the same mission without a log
(what recording costs: the recorder runs in a child process, so this is wall time), runs
interleaved. Prints one JSON object per line.

    .venv/bin/python tools/bench_sim.py [--repeat 3] [--duration 1800]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from sat_replay.mission.run import prepare, run_prepared


def run_once(duration_s: float, out: Path | None) -> tuple[float, float]:
    mission = prepare("sat", "lawnmower", 1, {}, {}, duration_s)
    wall0, cpu0 = time.perf_counter(), time.process_time()
    run_prepared(mission, out)
    return time.perf_counter() - wall0, time.process_time() - cpu0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--duration", type=float, default=1800.0)
    args = parser.parse_args()
    walls: dict[bool, list[float]] = {True: [], False: []}
    cpus: dict[bool, list[float]] = {True: [], False: []}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.repeat):  # interleaved, so both see the same machine
            for recorded in (True, False):
                out = Path(tmp) / "bench.mcap" if recorded else None
                wall, cpu = run_once(args.duration, out)
                walls[recorded].append(wall)
                cpus[recorded].append(cpu)
    for recorded in (True, False):
        best = min(walls[recorded])
        print(
            json.dumps(
                {
                    "bench": "sim",
                    "scenario": "sat",
                    "planner": "lawnmower",
                    "duration_s": args.duration,
                    "recorded": recorded,
                    "wall_s_best": round(best, 3),
                    "wall_s_median": round(statistics.median(walls[recorded]), 3),
                    "cpu_s_best": round(min(cpus[recorded]), 3),
                    "times_real_time": round(args.duration / best, 1),
                    "load_avg_1min": os.getloadavg()[0],
                }
            )
        )
    pairs = [rec / plain - 1.0 for rec, plain in zip(walls[True], walls[False], strict=True)]
    print(
        json.dumps(
            {
                "bench": "sim-recording-overhead",
                "best_to_best": round(min(walls[True]) / min(walls[False]) - 1.0, 4),
                "median_of_pairs": round(statistics.median(pairs), 4),
                "pairs": [round(p, 4) for p in pairs],
            }
        )
    )


if __name__ == "__main__":
    main()
