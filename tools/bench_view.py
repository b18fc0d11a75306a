"""Benchmark: convert an 1800 s ``sat`` mission log into a Rerun recording.

The log comes from ``sat-replay simulate sat --planner lawnmower --duration 1800`` when that
works, else from ``tests.support.synthetic_mission.SAT_LIKE`` (same message rates: 10 Hz UAV
state, truth and detections; 1 Hz tracks, grid and NVP; a plan every 40 s), or from ``--log``.
Prints one JSON object per line: one per repetition, then a summary (median and best of the
wall times of reading, logging and in total, and the process CPU time, s; the SDK encodes on
its own threads, which the CPU time includes). On a shared machine the CPU time is the steadier
figure.

    .venv/bin/python -m tools.bench_view [--log LOG.mcap] [--repeat 3] [--compare]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

os.environ.setdefault("RERUN_ANALYTICS", "0")

DURATION_S = 1800.0


def make_log(directory: Path) -> tuple[Path, str]:
    """An 1800 s ``sat`` log: simulated if the simulator runs, else synthetic."""
    log = directory / "sat-1800.mcap"
    command = [sys.executable, "-m", "sat_replay", "simulate", "sat", "--planner", "lawnmower"]
    command += ["--duration", str(DURATION_S), "--out", str(log), "--json"]
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode == 0 and log.exists():
        return log, "simulate"
    from tests.support.synthetic_mission import SAT_LIKE, write_mission

    write_mission(log, replace(SAT_LIKE, duration_s=DURATION_S), write_foxglove_grid=False)
    return log, "synthetic"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--log", type=Path, help="mission log to convert (default: make one)")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--compare", action="store_true", help="also the log against itself")
    args = parser.parse_args()

    started = time.perf_counter()
    import rerun  # noqa: F401  (timed: the SDK's import is part of a CLI run)

    from sat_replay.log.reader import MissionReader
    from sat_replay.views.recording import write_recording

    import_s = time.perf_counter() - started
    with tempfile.TemporaryDirectory() as tmp:
        directory = Path(tmp)
        log, source = (args.log, "given") if args.log else make_log(directory)
        with MissionReader(log) as reader:
            summary = reader.summary
        cases = [("view", [log])] + ([("compare", [log, log])] if args.compare else [])
        for case, logs in cases:
            read, logged, totals, cpus = [], [], [], []
            for i in range(args.repeat):
                rrd = directory / f"{case}-{i}.rrd"
                cpu_started = time.process_time()
                result = write_recording(logs, rrd)
                cpus.append(time.process_time() - cpu_started)
                read.append(result.read_s)
                logged.append(result.log_s)
                totals.append(result.seconds)
                row = {
                    "bench": "view",
                    "case": case,
                    "run": i,
                    "read_s": round(result.read_s, 3),
                    "log_s": round(result.log_s, 3),
                    "total_s": round(result.seconds, 3),
                    "cpu_s": round(cpus[-1], 3),
                    "rrd_mb": round(rrd.stat().st_size / 1e6, 2),
                }
                print(json.dumps(row), flush=True)
            print(
                json.dumps(
                    {
                        "bench": "view",
                        "case": case,
                        "summary": True,
                        "log_source": source,
                        "mission_s": summary.duration_s,
                        "messages": summary.messages,
                        "logs": len(logs),
                        "import_s": round(import_s, 3),
                        "read_s_median": round(statistics.median(read), 3),
                        "log_s_median": round(statistics.median(logged), 3),
                        "total_s_median": round(statistics.median(totals), 3),
                        "total_s_best": round(min(totals), 3),
                        "cpu_s_median": round(statistics.median(cpus), 3),
                        "goal_s": 5.0,
                        "cpus": os.cpu_count(),
                        "load_1min": round(os.getloadavg()[0], 2),
                    }
                ),
                flush=True,
            )


if __name__ == "__main__":
    main()
