"""Benchmark: the 1800 s ``sat`` mission of Table 5.1 with ``lawnmower``, recorded to MCAP
(goal: at least 500x faster than real time, under 3.6 s), and the same mission without a log
(what recording costs). Prints one JSON object per line.

    .venv/bin/python tools/bench_sim.py [--repeat 3] [--duration 1800]
"""

from __future__ import annotations

import argparse
import json
import os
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
    with tempfile.TemporaryDirectory() as tmp:
        for recorded in (True, False):
            walls, cpus = [], []
            for _ in range(args.repeat):
                out = Path(tmp) / "bench.mcap" if recorded else None
                wall, cpu = run_once(args.duration, out)
                walls.append(wall)
                cpus.append(cpu)
            best = min(walls)
            print(
                json.dumps(
                    {
                        "bench": "sim",
                        "scenario": "sat",
                        "planner": "lawnmower",
                        "duration_s": args.duration,
                        "recorded": recorded,
                        "wall_s_best": round(best, 3),
                        "cpu_s_best": round(min(cpus), 3),
                        "times_real_time": round(args.duration / best, 1),
                        "load_avg_1min": os.getloadavg()[0],
                    }
                )
            )


if __name__ == "__main__":
    main()
