"""Benchmark how long ``sat-replay`` takes to start: wall time of whole commands against a bare
interpreter.

    python -m tools.bench_cli_startup [--runs 15] [--log LOG.mcap] [--importtime] [--top 12]

Each command runs as a fresh ``python -m sat_replay ...`` process (the same interpreter as this
script), output discarded; the rounds are interleaved (every command once, then again), so that
a burst of load on the shared machine falls on all of them alike. One JSON object per command:
best and median wall time over ``--runs``, the same for ``python -c pass`` (the baseline), the
difference and whether it is within the goal (0.3 s over the baseline for ``--help``, ``info``
and ``planners``), and the child's best CPU time (user + system). The best is the least
disturbed figure; the median says how noisy it was; the CPU time moves less than the wall time
when other processes share the cores.

``--importtime`` adds, per command, one run under ``python -X importtime``: the import time
(self, summed over every module of a top-level package) of the ``--top`` costliest packages,
and the costliest single modules. Import time under ``-X importtime`` runs slower than without;
compare the figures with each other, not with the wall times.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path
from typing import Any

GOAL_S = 0.3
"""Allowed start-up over a bare ``python -c pass``, for the commands a user types most."""
DEFAULT_LOG = Path("logs/golden-sat-random.mcap")


TYPER_FLOOR = """
from pathlib import Path
import typer
app = typer.Typer(add_completion=False)
@app.command()
def info(log: Path) -> None:
    print(log)
@app.command()
def other() -> None:
    pass
app()
"""
"""A typer app of two commands, one taking a path: what the framework alone costs a command
(typer validates every argument through pydantic)."""


def commands(log: Path) -> dict[str, tuple[list[str], bool]]:
    """Name -> (arguments after ``python``, whether the goal applies)."""
    cli = ["-m", "sat_replay"]
    return {
        "python -c pass": (["-c", "pass"], False),
        "typer floor: info PATH": (["-c", TYPER_FLOOR, "info", str(log)], False),
        "sat-replay --help": ([*cli, "--help"], True),
        "sat-replay --version": ([*cli, "--version"], False),
        f"sat-replay info {log}": ([*cli, "info", str(log)], True),
        f"sat-replay info {log} --json": ([*cli, "info", str(log), "--json"], False),
        "sat-replay planners": ([*cli, "planners"], True),
        "sat-replay planners --json": ([*cli, "planners", "--json"], False),
        "sat-replay scenarios --json": ([*cli, "scenarios", "--json"], False),
        "sat-replay simulate --help": ([*cli, "simulate", "--help"], False),
    }


def _env() -> dict[str, str]:
    """The environment of a user's shell: the width of a usual terminal for the help texts and
    tables (the output is discarded), and bytecode cached as an installed package has it
    (PYTHONDONTWRITEBYTECODE would compile every module of sat_replay at every start)."""
    env = {**os.environ, "COLUMNS": "100"}
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    return env


def time_once(args: list[str]) -> tuple[float, float, int]:
    """(wall s, CPU s, exit code) of one run of ``python ARGS``; CPU is user + system time of
    the child, less disturbed than the wall time by other processes on the machine. A command
    that fails is timed all the same (an older checkout may not have it) and says so."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    started = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, *args], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=_env()
    )
    wall = time.perf_counter() - started
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, proc.returncode


def import_times(args: list[str], top: int) -> dict[str, Any]:
    """The costliest packages and modules of one ``-X importtime`` run of ``args``."""
    proc = subprocess.run(
        [sys.executable, "-X", "importtime", *args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        env=_env(),
    )
    by_package: Counter[str] = Counter()
    by_module: Counter[str] = Counter()
    for line in proc.stderr.splitlines():
        if not line.startswith("import time:") or "self [us]" in line:
            continue
        self_us, _, name = (part.strip() for part in line[len("import time:") :].split("|"))
        by_package[name.split(".")[0]] += int(self_us)
        by_module[name] += int(self_us)
    return {
        "importtime_total_ms": round(sum(by_package.values()) / 1000, 1),
        "importtime_packages_ms": {k: round(v / 1000, 1) for k, v in by_package.most_common(top)},
        "importtime_modules_ms": {k: round(v / 1000, 1) for k, v in by_module.most_common(top)},
        "modules_imported": len(by_module),
    }


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--runs", type=int, default=15, help="runs of each command")
    ap.add_argument("--log", type=Path, default=DEFAULT_LOG, help="mission log for `info`")
    ap.add_argument("--importtime", action="store_true", help="also the top import offenders")
    ap.add_argument("--top", type=int, default=12, help="packages and modules listed")
    args = ap.parse_args(argv)
    todo = commands(args.log)
    for argv_ in todo.values():  # once untimed: the .pyc files are written, the disk cache warm
        time_once(argv_[0])
    walls: dict[str, list[float]] = {name: [] for name in todo}
    cpus: dict[str, list[float]] = {name: [] for name in todo}
    exit_codes: dict[str, int] = {}
    for _ in range(args.runs):
        for name, (cmd, _goal) in todo.items():
            wall, cpu, exit_codes[name] = time_once(cmd)
            walls[name].append(wall)
            cpus[name].append(cpu)
    base = walls["python -c pass"]
    base_best, base_median = min(base), statistics.median(base)
    base_cpu = min(cpus["python -c pass"])
    print(
        json.dumps(
            {
                "python": platform.python_version(),
                "machine": platform.processor() or platform.machine(),
                "cpus": os.cpu_count(),
                "load_1min": round(os.getloadavg()[0], 2),
                "runs": args.runs,
            }
        )
    )
    for name, (cmd, goal) in todo.items():
        best, median = min(walls[name]), statistics.median(walls[name])
        row: dict[str, Any] = {
            "command": name,
            "best_s": round(best, 4),
            "median_s": round(median, 4),
            "baseline_best_s": round(base_best, 4),
            "baseline_median_s": round(base_median, 4),
            "over_baseline_best_s": round(best - base_best, 4),
            "over_baseline_median_s": round(median - base_median, 4),
            "cpu_best_s": round(min(cpus[name]), 4),
            "cpu_over_baseline_best_s": round(min(cpus[name]) - base_cpu, 4),
        }
        if exit_codes[name]:
            row["exit_code"] = exit_codes[name]
        if goal:
            row["goal_over_baseline_s"] = GOAL_S
            row["met"] = best - base_best <= GOAL_S
        if args.importtime:
            row.update(import_times(cmd, args.top))
        print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
