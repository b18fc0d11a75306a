"""Accuracy of ``estimate-q`` over seeds: the 1800 s ``sat`` mission with the whole 1000 x 1000 m
torus in a 1000 m FOV (every target always seen), 10 targets, Table 5.1's Q and R, fitted by EM
(1 s step, 200 iterations), from the command's default start or (``--start truth``) from the
true Q and R. Prints one JSON object per seed (the relative error of each diagonal
entry of Q and R, the fit's CPU time) and one with the mean and worst over the seeds.

    .venv/bin/python -m tools.bench_q_fit [--seeds 3] [--duration 1800] [--start truth]
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

from sat_replay.cli.estimate_commands import estimate_q
from sat_replay.mission.run import prepare, run_prepared
from sat_replay.scenarios.sat import Q_TABLE_5_1, R_TABLE_5_1

SETS = {
    "fov_radius_m": "1000",
    "area_x": "1000",
    "area_y": "1000",
    "uav_x_m": "500",
    "uav_y_m": "500",
    "objects": "10",
}
Q_NAMES = ("q_xx", "q_yy", "q_vxvx", "q_vyvy")


def fit_one(seed: int, duration_s: float, folder: Path, from_truth: bool) -> dict[str, float]:
    log = folder / f"q-{seed}.mcap"
    run_prepared(prepare("sat", "lawnmower", seed, SETS, {}, duration_s), log)
    cpu0 = time.process_time()
    start = (Q_TABLE_5_1, R_TABLE_5_1) if from_truth else None
    fit = estimate_q([log], step_s=1.0, max_gap_s=30.0, iterations=200, start=start)
    cpu = time.process_time() - cpu0
    q, r = np.diag(np.array(fit["q"])), np.diag(np.array(fit["r"]))
    out = {
        f"{n}_rel_err": float(v / t - 1)
        for n, v, t in zip(Q_NAMES, q, np.diag(Q_TABLE_5_1), strict=True)
    }
    out |= {
        f"r_{a}_rel_err": float(v / t - 1)
        for a, v, t in zip("xy", r, np.diag(R_TABLE_5_1), strict=True)
    }
    return out | {"fit_cpu_s": cpu, "log_likelihood": fit["log_likelihood"]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--duration", type=float, default=1800.0)
    parser.add_argument("--start", choices=("default", "truth"), default="default")
    args = parser.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for seed in range(args.seeds):
            row = fit_one(seed, args.duration, Path(tmp), args.start == "truth")
            rows.append(row)
            print(
                json.dumps(
                    {"bench": "q-fit-seed", "start": args.start, "seed": seed, **_rounded(row)}
                )
            )
    keys = [k for k in rows[0] if k.endswith("rel_err")]
    summary = {f"{k}_mean": float(np.mean([r[k] for r in rows])) for k in keys}
    summary |= {f"{k}_worst": float(max((r[k] for r in rows), key=abs)) for k in keys}
    print(
        json.dumps(
            {
                "bench": "q-fit",
                "start": args.start,
                "seeds": args.seeds,
                "duration_s": args.duration,
                **_rounded(summary),
            }
        )
    )


def _rounded(row: dict[str, float]) -> dict[str, float]:
    return {k: round(v, 4) for k, v in row.items()}


if __name__ == "__main__":
    main()
