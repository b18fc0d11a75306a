"""Benchmark: the 1800 s ``sat`` mission of Table 5.1 with ``lawnmower``, recorded to MCAP
(goal: at least 500x faster than real time, under 3.6 s), and the same mission without a log
(what recording costs: the recorder runs in a child process, so this is wall time), runs
interleaved. Prints one JSON object per line.

The recorded line gives the recorder child's CPU time too. The overhead line also gives what a
busy process on the other core does to an unrecorded run on this host at the time
(``other_core_busy_slowdown``, from a third run per round beside a spinning process): on a
virtual machine whose two cores share a physical one, the child's work slows the simulation
by that much while it runs, so the figure says how to read the overhead (it moves by several
per cent within an hour on the development machine: docs/benchmarks.md). ``--no-probe`` skips it.

``--planner sat`` flies the SaT planner instead (a plan every 40 s, the mission
``tools/bench_log.py`` writes): its solves, not the simulation, take most of the run.

    .venv/bin/python -m tools.bench_sim [--repeat 3] [--duration 1800] [--no-probe]
        [--planner lawnmower]
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from sat_replay.errors import ParameterError, PlannerError
from sat_replay.mission.run import prepare, run_prepared


def run_once(planner: str, duration_s: float, out: Path | None) -> tuple[float, float, float]:
    """(wall, CPU of this process, CPU of the recorder child) of one mission, in seconds."""
    mission = prepare("sat", planner, 1, {}, {}, duration_s)
    children0 = _children_cpu()
    wall0, cpu0 = time.perf_counter(), time.process_time()
    run_prepared(mission, out)
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    for child in multiprocessing.active_children():  # the recorder, fsyncing after close
        child.join()
    return wall, cpu, _children_cpu() - children0


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def run_beside_spinner(planner: str, duration_s: float) -> float:
    """Wall time of an unrecorded mission while another process spins on the other core."""
    spinner = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    try:
        time.sleep(0.2)
        return run_once(planner, duration_s, None)[0]
    finally:
        spinner.kill()
        spinner.wait()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--duration", type=float, default=1800.0)
    parser.add_argument(
        "--planner", default="lawnmower", help="lawnmower (the default) plans least: the worst case"
    )
    parser.add_argument("--no-probe", action="store_true", help="skip the runs beside a spinner")
    args = parser.parse_args()
    try:
        prepare("sat", args.planner, 1, {}, {}, args.duration)
    except (PlannerError, ParameterError) as exc:
        sys.exit(f"bench_sim: {exc}")
    walls: dict[bool, list[float]] = {True: [], False: []}
    cpus: dict[bool, list[float]] = {True: [], False: []}
    child_cpus: list[float] = []
    beside_spinner: list[float] = []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.repeat):  # interleaved, so all see the same machine
            for recorded in (True, False):
                out = Path(tmp) / "bench.mcap" if recorded else None
                wall, cpu, child_cpu = run_once(args.planner, args.duration, out)
                walls[recorded].append(wall)
                cpus[recorded].append(cpu)
                if recorded:
                    child_cpus.append(child_cpu)
            if not args.no_probe:
                beside_spinner.append(run_beside_spinner(args.planner, args.duration))
    for recorded in (True, False):
        best = min(walls[recorded])
        line = {
            "bench": "sim",
            "scenario": "sat",
            "planner": args.planner,
            "duration_s": args.duration,
            "recorded": recorded,
            "wall_s_best": round(best, 3),
            "wall_s_median": round(statistics.median(walls[recorded]), 3),
            "cpu_s_best": round(min(cpus[recorded]), 3),
            "times_real_time": round(args.duration / best, 1),
            "load_avg_1min": os.getloadavg()[0],
        }
        if recorded:
            line["recorder_child_cpu_s_median"] = round(statistics.median(child_cpus), 3)
        print(json.dumps(line))
    pairs = [rec / plain - 1.0 for rec, plain in zip(walls[True], walls[False], strict=True)]
    overhead = {
        "bench": "sim-recording-overhead",
        "planner": args.planner,
        "best_to_best": round(min(walls[True]) / min(walls[False]) - 1.0, 4),
        "median_of_pairs": round(statistics.median(pairs), 4),
        "pairs": [round(p, 4) for p in pairs],
    }
    if beside_spinner:
        rounds = zip(beside_spinner, walls[False], strict=True)
        slowdowns = [busy / plain - 1.0 for busy, plain in rounds]
        overhead["other_core_busy_slowdown"] = round(statistics.median(slowdowns), 4)
    print(json.dumps(overhead))


if __name__ == "__main__":
    main()
