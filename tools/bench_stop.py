"""Benchmark: how fast a signal stops ``sat-replay simulate``, and how much of the mission the
log loses, for each signal sent to the process or to its process group.

``latency`` flies a 600 s mission (``--mission sat``: the ``sat`` scenario and planner, whose
solves are the mPCTSP's branch-and-cut and the OCP's IPOPT; ``--mission tracking-ocp``: the
``tracking-ocp`` scenario and planner, an IPOPT solve per replan), sends the signal a random
0-100 ms after a random one of the first eight solves started
(``tests/support/solve_probe.py`` announces them), and times signal -> exit.
``loss`` sends each signal (SIGINT, SIGTERM, SIGHUP, SIGKILL) to the process, to its process
group, and SIGKILL to everything (the group and the recorder process), once the mission
reaches a random time in 60-540 s, and compares that time (the probe's progress file) with the
last message time of the log it left. Prints one JSON object per line: one per trial, then one
summary per case (``--summary-only`` prints the summaries alone).

    .venv/bin/python -m tools.bench_stop latency [--trials 40] [--signal SIGINT] [--mission sat]
    .venv/bin/python -m tools.bench_stop loss [--trials 8] [--signal S] [--target group]
        [--code-root DIR]

In ``loss`` mode ``--signal`` and ``--target`` keep the cases of that signal or target alone.

``--code-root DIR`` runs another checkout's ``sat_replay`` and ``planners`` (through
PYTHONPATH) under the same probe, for a before/after comparison.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import statistics
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from sat_replay.errors import SatReplayError
from sat_replay.log.recovery import inspect
from tests.support.solve_probe import ProbedRun, read_progress

MISSIONS = ("sat", "tracking-ocp")
"""Each names its scenario and its planner."""
STOP_SIGNALS = ("SIGINT", "SIGTERM", "SIGHUP", "SIGKILL")
TARGETS = ("process", "group", "all")


def mission_args(mission: str) -> list[str]:
    return ["simulate", mission, "--planner", mission, "--duration", "600", "--seed", "1"]


def start(folder: Path, code_root: Path | None, mission: str = "sat") -> tuple[ProbedRun, Path]:
    """The probed mission, writing ``folder/mission.mcap``."""
    env = dict(os.environ)
    if code_root is not None:
        env["PYTHONPATH"] = f"{code_root}{os.pathsep}{env.get('PYTHONPATH', '')}"
    out = folder / "mission.mcap"
    args = [*mission_args(mission), "--out", str(out), "--json"]
    run = ProbedRun.start(folder / "progress", args, env)
    return run, out


def latency_trial(folder: Path, name: str, code_root: Path | None, mission: str) -> dict[str, Any]:
    run, _ = start(folder, code_root, mission)
    try:
        index = random.randrange(8)
        started = run.wait_solve(index, 300.0)
        if started is None:
            return {"error": f"solve {index} never started (exit {run.proc.poll()})"}
        time.sleep(random.uniform(0.0, 0.1))
        t_signal = run.send(getattr(signal, name))
        run.proc.wait(timeout=120)
        exit_s = time.monotonic() - t_signal
        time.sleep(0.05)  # the SOLVED line of the stopped solve, if any
        stage = next(st for kind, st, t in run.solves if kind == "SOLVE" and t == started)
        ended = [t for kind, st, t in run.solves if kind == "SOLVED" and t >= t_signal]
        return {
            "signal": name,
            "mission": mission,
            "solve": index,
            "stage": stage,
            "in_solve": run.in_solve_at(t_signal),
            "solve_ended_s": round(ended[0] - t_signal, 4) if ended else None,
            "exit_s": round(exit_s, 4),
            "exit_code": run.proc.returncode,
        }
    finally:
        run.kill()


def loss_trial(folder: Path, name: str, target: str, code_root: Path | None) -> dict[str, Any]:
    run, out = start(folder, code_root)
    try:
        at_s = random.uniform(60.0, 540.0)
        if not run.wait_mission_time(at_s, 600.0):
            return {"error": f"the mission never reached {at_s:.0f} s"}
        t_signal = run.send(getattr(signal, name), target)
        run.proc.wait(timeout=120)
        exit_s = time.monotonic() - t_signal
        reached = read_progress(run.progress)
        log = _finished_log(out, wait_s=0.0 if target == "all" else 30.0)
        row: dict[str, Any] = {
            "signal": name,
            "target": target,
            "reached_s": round(reached, 3),
            "exit_s": round(exit_s, 4),
            "exit_code": run.proc.returncode,
            "file": log.name if log is not None else None,
        }
        if log is not None:
            row.update(_log_facts(log, reached))
        return row
    finally:
        run.kill()


def _finished_log(out: Path, wait_s: float) -> Path | None:
    """The log under its name once its recorder published it, else the partial file."""
    deadline = time.monotonic() + wait_s
    partial = out.with_name(out.name + ".partial")
    while True:
        if out.exists():
            return out
        if time.monotonic() >= deadline:
            return partial if partial.exists() else None
        time.sleep(0.05)


def _log_facts(log: Path, reached_s: float) -> dict[str, Any]:
    try:
        info = inspect(log)
    except SatReplayError as exc:
        return {"unreadable": str(exc)}
    end_s = info.end_s or 0.0
    return {
        "log_end_s": round(end_s, 3),
        "lost_s": round(max(0.0, reached_s - end_s), 3),
        "has_summary": info.has_summary,
        "status": info.status,
        "cut_short_at_s": info.cut_short_at_s,
        "cut_reason": info.cut_reason,
    }


def _quantiles(values: list[float]) -> dict[str, float]:
    if not values:
        return {}
    values = sorted(values)
    q = statistics.quantiles(values, n=10, method="inclusive") if len(values) > 1 else values * 9
    return {
        "min": values[0],
        "median": statistics.median(values),
        "p90": q[8],
        "max": values[-1],
        "mean": round(statistics.fmean(values), 4),
    }


def _trials(args: argparse.Namespace) -> Iterator[tuple[str, dict[str, Any]]]:
    code_root = Path(args.code_root).resolve() if args.code_root else None
    if args.mode == "latency":
        cases = [(args.signal or "SIGINT", f"process/{args.mission}")]
    else:
        cases = [(s, t) for s in STOP_SIGNALS for t in TARGETS[:2]]
        cases.append(("SIGKILL", "all"))
        cases = [(s, t) for s, t in cases if args.signal in (None, s) and args.target in (None, t)]
    for name, target in cases:
        for _ in range(args.trials):
            with tempfile.TemporaryDirectory(prefix="bench-stop-") as tmp:
                if args.mode == "latency":
                    row = latency_trial(Path(tmp), name, code_root, args.mission)
                else:
                    row = loss_trial(Path(tmp), name, target, code_root)
            yield f"{name}/{target}", row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("mode", choices=("latency", "loss"))
    parser.add_argument("--trials", type=int, default=None)
    parser.add_argument("--signal", default=None, choices=STOP_SIGNALS)
    parser.add_argument("--target", default=None, choices=TARGETS)
    parser.add_argument("--mission", default="sat", choices=MISSIONS)
    parser.add_argument("--code-root", default=None)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--summary-only", action="store_true")
    args = parser.parse_args()
    if args.mode == "latency" and args.signal == "SIGKILL":
        parser.error("--signal: latency is measured for SIGINT, SIGTERM and SIGHUP")
    args.trials = args.trials or (40 if args.mode == "latency" else 8)
    random.seed(args.seed)
    cases: dict[str, list[dict[str, Any]]] = {}
    for case, row in _trials(args):
        cases.setdefault(case, []).append(row)
        if not args.summary_only:
            print(json.dumps({"case": case, **row}), flush=True)
    for case, rows in cases.items():
        good = [r for r in rows if "error" not in r]
        summary: dict[str, Any] = {
            "summary": case,
            "trials": len(rows),
            "errors": len(rows) - len(good),
        }
        summary["exit_s"] = _quantiles([r["exit_s"] for r in good])
        summary["exit_codes"] = sorted({r["exit_code"] for r in good})
        if args.mode == "latency":
            summary["in_solve"] = sum(r["in_solve"] for r in good)
        else:
            summary["lost_s"] = _quantiles([r["lost_s"] for r in good if "lost_s" in r])
            summary["published"] = sum(r.get("file") == "mission.mcap" for r in good)
            summary["with_summary"] = sum(bool(r.get("has_summary")) for r in good)
            summary["reads_cut_short"] = sum(r.get("status") == "cut short" for r in good)
        print(json.dumps(summary), flush=True)


if __name__ == "__main__":
    main()
