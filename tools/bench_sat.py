"""Benchmark the SaT planner on Table 5.1 missions: planner wall (and CPU) time per replan, by
stage, and the score H against other planners flown with the same world seeds.

Prints JSON, one object per line: one ``"kind": "mission"`` line per (planner, seed), then one
``"kind": "summary"`` line per planner over all its missions. Times are seconds; medians and
``p95`` (the 95th percentile) are those of ``sat_replay.metrics.quantile``, as ``simulate``
reports them. CPU time is the planner process's own (time.process_time), which is what the
planner costs when the machine is shared; wall time is what the mission loop waits.

    .venv/bin/python -m tools.bench_sat --seeds 0 1 2 --duration 1800 --area-x 2200 \\
        --compare lawnmower oracle

The planners are built directly (``sat``, ``oracle`` and the base cases), so the benchmark runs
before they are registered as entry points.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from collections import defaultdict
from collections.abc import Mapping
from typing import Any

import numpy as np

from planners.baselines.lawnmower import LawnmowerPlanner
from planners.baselines.loop import LoopPlanner
from planners.baselines.oracle import OraclePlanner
from planners.baselines.random_waypoints import RandomWaypointPlanner
from planners.sat.planner import SatPlanner
from sat_replay.metrics import quantile
from sat_replay.mission.loop import MissionLoop
from sat_replay.mission.run import resolve_planner_params
from sat_replay.mission.world import rng_stream
from sat_replay.scenarios import get_scenario
from sat_replay.sim.simulator import SimulatedSource

PLANNERS: dict[str, Any] = {
    "sat": SatPlanner,
    "oracle": OraclePlanner,
    "lawnmower": LawnmowerPlanner,
    "loop": LoopPlanner,
    "random": RandomWaypointPlanner,
}


class TimedPlanner:
    """Wraps a planner: records wall and CPU time of every ``plan`` call."""

    def __init__(self, planner: Any) -> None:
        self.planner = planner
        self.replan_period_s = planner.replan_period_s
        self.replan_on = planner.replan_on
        self.wall: list[float] = []
        self.cpu: list[float] = []

    def plan(self, snapshot: Any) -> Any:
        w0, c0 = time.perf_counter(), time.process_time()
        out = self.planner.plan(snapshot)
        self.wall.append(time.perf_counter() - w0)
        self.cpu.append(time.process_time() - c0)
        return out


def run_mission(
    name: str, seed: int, overrides: Mapping[str, Any], params: Mapping[str, Any]
) -> dict[str, Any]:
    spec = get_scenario("sat")
    resolved = spec.resolve(dict(overrides))
    world = spec.build(resolved, rng_stream(seed, "world"))
    factory = PLANNERS[name]
    pparams = resolve_planner_params(factory.Params, world.planner_params, params)
    t_build = time.perf_counter()
    planner = TimedPlanner(factory(pparams, rng_stream(seed, "planner")))
    build_s = time.perf_counter() - t_build
    loop = MissionLoop(
        world,
        SimulatedSource(world, seed),
        planner,
        [],
        factory.name,
        factory.version,
        oracle=factory.oracle,
    )
    t0 = time.perf_counter()
    result = loop.run()
    stages: dict[str, list[float]] = defaultdict(list)
    statuses: dict[str, dict[str, int]] = defaultdict(lambda: defaultdict(int))
    gaps: list[float] = []
    for plan in result.plans:
        for stage in plan.stages:
            stages[stage.name].append(stage.stats.wall_s)
            statuses[stage.name][stage.stats.status] += 1
            if stage.name == "mpctsp" and math.isfinite(stage.stats.gap):
                gaps.append(stage.stats.gap)
    return {
        "kind": "mission",
        "planner": name,
        "seed": seed,
        "area_x": resolved.area_x,
        "objects": resolved.objects,
        "duration_s": result.duration_s,
        "score_H": result.score_h,
        "replans": result.replans,
        "fallbacks": result.fallbacks,
        "wall_median_s": quantile(planner.wall, 0.5),
        "wall_p95_s": quantile(planner.wall, 0.95),
        "wall_max_s": max(planner.wall, default=math.nan),
        "cpu_median_s": quantile(planner.cpu, 0.5),
        "cpu_p95_s": quantile(planner.cpu, 0.95),
        "planning_wall_total_s": float(sum(planner.wall)),
        "planning_cpu_total_s": float(sum(planner.cpu)),
        "planner_build_s": build_s,
        "mission_wall_s": time.perf_counter() - t0,
        "stage_wall_median_s": {k: quantile(v, 0.5) for k, v in stages.items()},
        "stage_wall_p95_s": {k: quantile(v, 0.95) for k, v in stages.items()},
        "stage_status": {k: dict(v) for k, v in statuses.items()},
        "fallback_messages": [
            [plan.t_s, plan.stats.message]
            for plan in result.plans
            if plan.stats.status == "fallback"
        ],
        "mpctsp_gap_median": quantile(gaps, 0.5),
        "mpctsp_gap_p95": quantile(gaps, 0.95),
        "_walls": planner.wall,
        "_cpus": planner.cpu,
    }


def summarise(name: str, missions: list[dict[str, Any]]) -> dict[str, Any]:
    walls = [w for m in missions for w in m["_walls"]]
    cpus = [c for m in missions for c in m["_cpus"]]
    scores = [m["score_H"] for m in missions]
    return {
        "kind": "summary",
        "planner": name,
        "missions": len(missions),
        "seeds": [m["seed"] for m in missions],
        "score_H_mean": float(np.mean(scores)) if scores else math.nan,
        "score_H_std": float(np.std(scores)) if scores else math.nan,
        "replans": len(walls),
        "fallbacks": int(sum(m["fallbacks"] for m in missions)),
        "wall_median_s": quantile(walls, 0.5),
        "wall_p95_s": quantile(walls, 0.95),
        "cpu_median_s": quantile(cpus, 0.5),
        "cpu_p95_s": quantile(cpus, 0.95),
        "planning_wall_per_mission_s": float(
            np.mean([m["planning_wall_total_s"] for m in missions])
        ),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--duration", type=float, default=1800.0)
    ap.add_argument("--area-x", type=float, default=2200.0)
    ap.add_argument("--objects", type=int, default=5)
    ap.add_argument("--compare", nargs="*", default=["lawnmower"], choices=sorted(PLANNERS))
    ap.add_argument(
        "--param", action="append", default=[], help="sat planner parameter key=value (repeatable)"
    )
    args = ap.parse_args()
    params = {key: value for key, _, value in (item.partition("=") for item in args.param)}
    overrides = {"area_x": args.area_x, "objects": args.objects, "duration_s": args.duration}
    for name in ["sat", *[p for p in args.compare if p != "sat"]]:
        missions = []
        for seed in args.seeds:
            m = run_mission(name, seed, overrides, params if name == "sat" else {})
            missions.append(m)
            print(json.dumps({k: v for k, v in m.items() if not k.startswith("_")}), flush=True)
        print(json.dumps(summarise(name, missions)), flush=True)


if __name__ == "__main__":
    main()
