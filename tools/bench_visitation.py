"""Benchmark: the chapter 3 visitation MILP (3.14)-(3.19) for 3 UAVs and N icebergs, both
formulations (thesis MTZ, and the position-indexed one this project uses by default), random
instances in the boat scenario's field. Goal: 3 UAVs and 10 icebergs in under 0.5 s (median),
well inside the 5 s replanning period. Prints JSON lines.

    .venv/bin/python -m tools.bench_visitation [--icebergs 5 10 15] [--instances 10]
"""

from __future__ import annotations

import argparse
import json
import os

import numpy as np

from planners.visitation.milp import VisitationProblem, solve_visitation


def instance(seed: int, n_uav: int, n_ice: int) -> VisitationProblem:
    rng = np.random.default_rng(seed)
    poses = np.column_stack(
        [rng.uniform(0, 1500, n_uav), rng.uniform(0, 1500, n_uav), rng.uniform(-3, 3, n_uav)]
    )
    return VisitationProblem(
        poses, rng.uniform(0, 1500, (n_ice, 2)), rng.uniform(1, 200, n_ice), 105.0
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--icebergs", type=int, nargs="+", default=[5, 10, 15])
    parser.add_argument("--uavs", type=int, default=3)
    parser.add_argument("--instances", type=int, default=10)
    parser.add_argument("--time-limit", type=float, default=60.0)
    args = parser.parse_args()
    for n_ice in args.icebergs:
        for formulation in ("position", "mtz"):
            walls, objectives, optimal = [], [], 0
            for seed in range(args.instances):
                sol = solve_visitation(
                    instance(seed, args.uavs, n_ice), args.time_limit, formulation=formulation
                )
                walls.append(sol.wall_s)
                objectives.append(sol.objective)
                optimal += sol.status == "optimal"
            print(
                json.dumps(
                    {
                        "bench": "visitation-milp",
                        "formulation": formulation,
                        "uavs": args.uavs,
                        "icebergs": n_ice,
                        "instances": args.instances,
                        "median_s": round(float(np.median(walls)), 4),
                        "max_s": round(float(np.max(walls)), 4),
                        "proved_optimal": optimal,
                        "objective_median": float(np.median(objectives)),
                        "load_avg_1min": os.getloadavg()[0],
                    }
                )
            )


if __name__ == "__main__":
    main()
