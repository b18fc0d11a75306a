"""Time the team prize-collecting branch-and-cut (:mod:`planners.routing.team`) against OR-Tools
CP-SAT on the same instances, both to proven optimality: one JSON line per instance.

    .venv/bin/python -m tools.bench_team --cells 88 --vehicles 1 2 3 --objects 5 --seeds 0 1 2

Instances: a 2200 x 1600 m area; cells on a grid (88: the map of Table 5.1, one cell per FOV
radius of 200 m; 24: the ``sat`` 2 planner's search blocks) with prizes uniform in
[0.01, 0.06] (map values near p0 of (5.6)); the vehicles at random points; ``--objects``
objects split round-robin among them, each with a cap of U t for t uniform in [100, 300] s
(raised to the straight distance where that is longer), every route capped at U 200 s = 4400 m
(the ``sat`` 2 planner's routes: its due objects, typically 0-2, and 200 s of flight).
Times: wall and CPU of this process (CP-SAT's search runs in its own threads:
``--cpsat-workers``, wall time only).
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import time

import numpy as np

from planners.routing.team.branch_cut import solve_team
from planners.routing.team.problem import Route, TeamProblem, team_problem
from planners.sat.blocks import Blocks
from sat_replay.types import Area
from tests.support.cpsat_team import cpsat_team

AREA = Area(0.0, 0.0, 2200.0, 1600.0, wrap=True)


def instance(seed: int, cells: int, vehicles: int, objects: int) -> TeamProblem:
    rng = np.random.default_rng(seed)
    half = 100.0 if cells == 88 else 200.0  # 88 cells of 200 m or 24 blocks of ~400 m
    xy = Blocks.for_area(AREA, half, 1).centres_m
    uav = rng.uniform([0, 0], [2200, 1600], (vehicles, 2))
    obj = rng.uniform([0, 0], [2200, 1600], (objects, 2))
    routes = []
    for k in range(vehicles):
        objs = tuple(range(k, objects, vehicles))
        stops = [uav[k], *obj[list(objs)]]
        straight = np.cumsum([np.hypot(*(b - a)) for a, b in itertools.pairwise(stops)])
        caps = [*(22.0 * t for t in np.sort(rng.uniform(100, 300, len(objs)))), 4400.0]
        caps = np.maximum(caps, np.r_[straight, straight[-1] if objs else 0.0])
        routes.append(Route(k, objs, tuple(np.maximum.accumulate(caps).tolist())))
    prizes = rng.uniform(0.01, 0.06, xy.shape[0])
    return team_problem(uav, obj, list(range(objects)), xy, prizes, routes)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cells", type=int, default=88, choices=(24, 88))
    ap.add_argument("--vehicles", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--objects", type=int, nargs="+", default=[0, 2])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--time-limit", type=float, default=300.0)
    ap.add_argument("--cpsat-workers", type=int, default=1)
    ap.add_argument("--no-cpsat", action="store_true")
    args = ap.parse_args()
    print(json.dumps({"kind": "machine", "load": os.getloadavg(), "cpus": os.cpu_count()}))
    for vehicles, objects, seed in itertools.product(args.vehicles, args.objects, args.seeds):
        problem = instance(seed, args.cells, vehicles, objects)
        w0, c0 = time.perf_counter(), time.process_time()
        got = solve_team(problem, args.time_limit)
        row = {
            "kind": "instance",
            "cells": args.cells,
            "vehicles": vehicles,
            "objects": objects,
            "seed": seed,
            "bc_status": got.status,
            "bc_prize": got.prize,
            "bc_wall_s": time.perf_counter() - w0,
            "bc_cpu_s": time.process_time() - c0,
            "bc_nodes": got.nodes,
            "bc_cuts": got.cuts,
        }
        if not args.no_cpsat:
            prize, status, wall = cpsat_team(problem, args.time_limit, args.cpsat_workers)
            row.update(cpsat_status=status, cpsat_prize=prize, cpsat_wall_s=wall)
            row["agree"] = bool(abs(prize - got.prize) <= 1e-5)
        print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
