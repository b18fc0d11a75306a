"""Reproduce thesis Table 3.1: integer (MTZ) vs binary (DFJ) TSP formulation, time to optimum.

For every size, ``--instances`` random instances (cities uniform in a 1000 × 1000 square, seeded
per size and index) are solved by each method; one JSON object per line is printed per instance
(with ``--per-instance``) and one summary per (size, method), beside the thesis's figure.

The thesis's figures are *means* over 20 instances with CPLEX in MATLAB (2015-era hardware); an
MTZ run above 30 min is marked "-" there, and at 60 cities its mean leaves out the instances above
30 min. Here a run that hits the cap (``--mtz-cap-s``, ``--dfj-cap-s``) counts at the cap time
and is counted in ``capped``; ``mean_uncapped_s`` is the thesis's way of averaging. ``wall_s``
is elapsed time, ``cpu_s`` the process CPU time (the machine is shared: when other jobs run, wall
time grows and CPU time does not).

    .venv/bin/python -m tools.bench_tsp                       # the full table (long: MTZ caps)
    .venv/bin/python -m tools.bench_tsp --sizes 120,200 --methods dfj --instances 20
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np

from planners.routing.tsp.solve import solve_tsp

#: Table 3.1 of the thesis: mean seconds per size; None where it printed "-" (above 30 min) or
#: the size is not in the table. The 60-city MTZ mean covers only the runs under 30 min.
THESIS_MEAN_S: dict[str, dict[int, float | None]] = {
    "mtz": {5: 0.31, 10: 0.41, 20: 1.75, 30: 3.23, 45: 20.55, 60: 149.98},
    "dfj": {
        5: 0.24,
        10: 0.38,
        20: 0.78,
        30: 1.56,
        45: 3.53,
        60: 5.72,
        75: 9.01,
        90: 14.10,
        120: 27.40,
    },
}
#: The marks of Table 3.1 beside a figure.
THESIS_NOTE: dict[str, dict[int, str]] = {
    "mtz": {
        60: "* mean of the runs under 30 min only",
        75: "- above 30 min",
        90: "- above 30 min",
        120: "- above 30 min",
    },
}
DEFAULT_SIZES = {
    "mtz": [5, 10, 20, 30, 45, 60, 75, 90, 120],
    "dfj": [5, 10, 20, 30, 45, 60, 75, 90, 120, 200, 300],
}
SIDE_M = 1000.0


def instance(size: int, index: int, seed: int) -> np.ndarray:
    """Cities uniform in a SIDE_M square; the same for every method."""
    return np.random.default_rng([seed, size, index]).uniform(0.0, SIDE_M, size=(size, 2))


def run_one(points: np.ndarray, method: str, solver: str, cap_s: float) -> dict[str, object]:
    cpu0 = time.process_time()
    result = solve_tsp(points, method=method, solver=solver, time_limit_s=cap_s)  # type: ignore[arg-type]
    return {
        "wall_s": result.wall_s,
        "cpu_s": time.process_time() - cpu0,
        "optimal": result.optimal,
        "status": result.status,
        "length": result.length,
        "bound": result.bound,
        "gap": result.gap,
        "rounds": result.rounds,
        "cuts": result.cuts,
    }


def summarise(
    size: int, method: str, solver: str, cap_s: float, runs: list[dict[str, object]]
) -> dict[str, object]:
    wall = [float(r["wall_s"]) for r in runs]  # type: ignore[arg-type]
    cpu = [float(r["cpu_s"]) for r in runs]  # type: ignore[arg-type]
    proved = [r for r in runs if r["optimal"]]
    uncapped = [float(r["wall_s"]) for r in proved]  # type: ignore[arg-type]
    return {
        "size": size,
        "method": method,
        "solver": solver,
        "instances": len(runs),
        "proved": len(proved),
        "capped": len(runs) - len(proved),
        "cap_s": cap_s,
        "median_wall_s": round(statistics.median(wall), 4),
        "mean_wall_s": round(statistics.fmean(wall), 4),
        "max_wall_s": round(max(wall), 4),
        "median_cpu_s": round(statistics.median(cpu), 4),
        "mean_cpu_s": round(statistics.fmean(cpu), 4),
        "mean_uncapped_s": round(statistics.fmean(uncapped), 4) if uncapped else None,
        "thesis_mean_s": THESIS_MEAN_S.get(method, {}).get(size),
        "thesis_note": THESIS_NOTE.get(method, {}).get(size, ""),
        "max_gap": max(float(r["gap"]) for r in runs),  # type: ignore[arg-type]
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--sizes", help="comma-separated city counts (default: Table 3.1 + 200, 300)"
    )
    parser.add_argument("--instances", type=int, default=20)
    parser.add_argument("--methods", default="mtz,dfj", help="comma-separated: mtz, dfj")
    parser.add_argument("--solver", default="highs", choices=["highs", "cbc"])
    parser.add_argument("--mtz-cap-s", type=float, default=60.0)
    parser.add_argument("--dfj-cap-s", type=float, default=600.0)
    parser.add_argument("--seed", type=int, default=2018)
    parser.add_argument("--per-instance", action="store_true", help="also print every run")
    args = parser.parse_args(argv)
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    for method in methods:
        if method not in ("mtz", "dfj"):
            parser.error(f"unknown method {method!r} (use mtz, dfj)")
    solve_tsp(instance(8, 0, args.seed), method="dfj")  # warm up imports and HiGHS
    given = [int(s) for s in args.sizes.split(",")] if args.sizes else None
    plan = [
        (size, method)
        for size in sorted(set(given or [s for m in methods for s in DEFAULT_SIZES[m]]))
        for method in methods
        if given is not None or size in DEFAULT_SIZES[method]
    ]
    for size, method in plan:
        cap_s = args.mtz_cap_s if method == "mtz" else args.dfj_cap_s
        runs = []
        for index in range(args.instances):
            run = run_one(instance(size, index, args.seed), method, args.solver, cap_s)
            runs.append(run)
            if args.per_instance:
                print(
                    json.dumps({"size": size, "method": method, "index": index, **run}), flush=True
                )
        print(json.dumps(summarise(size, method, args.solver, cap_s, runs)), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
