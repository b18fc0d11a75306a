"""Benchmark: open-loop replay of an 1800 s ``sat`` mission through the observers alone (no
planner: the recorded plans are not recomputed; a do-nothing planner is asked at the recorded
times). Goal: at least 1000x faster than real time (under 1.8 s). Prints JSON lines.

    .venv/bin/python -m tools.bench_replay [--repeat 3]
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from sat_replay.log.reader import MissionReader
from sat_replay.mission.loop import MissionLoop
from sat_replay.mission.run import prepare, run_prepared
from sat_replay.replay.contents import ContentFilter
from sat_replay.replay.engine import RecordedTimesPolicy
from sat_replay.replay.log_source import LogSource, RecordedMission
from sat_replay.replay.world_of import log_bounds, world_of
from sat_replay.types import Plan, SolverStats, WorldSnapshot


class NoPlanner:
    """Answers at once, so only the source and the observers are timed."""

    replan_period_s = float("inf")
    replan_on: frozenset[str] = frozenset()

    def plan(self, snapshot: WorldSnapshot) -> Plan:
        return Plan(snapshot.t_s, "none", "0", (), SolverStats("heuristic"))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--duration", type=float, default=1800.0)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "recorded.mcap"
        run_prepared(prepare("sat", "random", 1, {}, {}, args.duration), log)
        results = []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            with MissionReader(log) as reader:
                config = reader.config
                contents = ContentFilter(log_bounds(log, config))
                recorded = RecordedMission.read(reader, contents)
            t_read = time.perf_counter() - t0
            world = world_of(config)
            steps = frozenset(round(p.t_s / world.dt_s) for p in recorded.plans)
            loop = MissionLoop(
                world,
                LogSource(world, recorded),
                NoPlanner(),
                [],
                "none",
                "0",
                policy=RecordedTimesPolicy(steps),
            )
            result = loop.run()
            total = time.perf_counter() - t0
            results.append((total, t_read, result.score_h))
        total, t_read, score = min(results)
        print(
            json.dumps(
                {
                    "bench": "replay-open-observers",
                    "duration_s": args.duration,
                    "wall_s_best": round(total, 3),
                    "read_s": round(t_read, 3),
                    "times_real_time": round(args.duration / total, 1),
                    "score_H": score,
                    "load_avg_1min": os.getloadavg()[0],
                }
            )
        )


if __name__ == "__main__":
    main()
