"""Time a replan of the ``sat`` planners on the same snapshots: ``sat`` (2.x) against ``sat@1``
(the thesis's), one JSON line per planner and group of snapshots.

    .venv/bin/python -m tools.bench_sat2 --area-x 2200 --objects 5 --duration 1800 --seed 1

The snapshots are those a ``sat`` 2 mission of the Table 5.1 scenario hands its planner (one
every 40 s); each planner then plans them in order, as in a mission (both keep state between
replans: warm starts, the belief), and every call is timed: wall (time.perf_counter) and CPU
(time.process_time; on a shared machine the CPU time is the planner's own cost). Groups: all
snapshots, and those with ``--objects`` tracks (the replan of the goal: 1 UAV, 5 objects,
2200 x 1600 m). With ``--uavs`` N the scenario has N UAVs and only ``sat`` is timed.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from typing import Any

import numpy as np

from sat_replay.metrics import quantile
from sat_replay.mission.loop import MissionLoop
from sat_replay.mission.run import prepare, resolve_planner_params
from sat_replay.mission.world import rng_stream
from sat_replay.planning.registry import get
from sat_replay.sim.simulator import SimulatedSource


class Recorder:
    """Wraps a planner and keeps every snapshot it is handed."""

    def __init__(self, planner: Any) -> None:
        self.planner = planner
        self.replan_period_s = planner.replan_period_s
        self.replan_on = planner.replan_on
        self.snapshots: list[Any] = []

    def plan(self, snapshot: Any) -> Any:
        self.snapshots.append(snapshot)
        return self.planner.plan(snapshot)


def snapshots(area_x: float, objects: int, uavs: int, duration_s: float, seed: int) -> list:
    mission = prepare(
        "sat", "sat", seed, {"area_x": area_x, "objects": objects, "uavs": uavs}, {}, duration_s
    )
    rec = Recorder(mission.planner)
    loop = MissionLoop(
        mission.world,
        SimulatedSource(mission.world, seed),
        rec,
        [],
        mission.config.planner,
        mission.config.planner_version,
    )
    loop.run()
    return rec.snapshots


def time_planner(ref: str, snaps: list, seed: int) -> list[dict[str, Any]]:
    info, factory = get(ref)
    world_params: dict[str, Any] = {"eta_m": 150.0, "t_end_s": 100.0, "dt_sim_s": 40.0}
    params = resolve_planner_params(factory.Params, world_params, {})
    planner = factory(params, rng_stream(seed, "planner"))
    out = []
    for snap in snaps:
        w0, c0 = time.perf_counter(), time.process_time()
        plan = planner.plan(snap)
        out.append(
            {
                "wall_s": time.perf_counter() - w0,
                "cpu_s": time.process_time() - c0,
                "tracks": len(snap.tracks),
                "status": plan.stats.status,
                "version": info.version,
            }
        )
    return out


def summary(ref: str, rows: list[dict[str, Any]], group: str) -> dict[str, Any]:
    walls = [r["wall_s"] for r in rows]
    cpus = [r["cpu_s"] for r in rows]
    return {
        "kind": "replan",
        "planner": ref,
        "version": rows[0]["version"] if rows else None,
        "group": group,
        "replans": len(rows),
        "wall_median_s": quantile(walls, 0.5),
        "wall_p95_s": quantile(walls, 0.95),
        "cpu_median_s": quantile(cpus, 0.5),
        "cpu_p95_s": quantile(cpus, 0.95),
        "fallbacks": sum(r["status"] == "fallback" for r in rows),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--area-x", type=float, default=2200.0)
    ap.add_argument("--objects", type=int, default=5)
    ap.add_argument("--uavs", type=int, default=1)
    ap.add_argument("--duration", type=float, default=1800.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--planners", default="sat,sat@1")
    args = ap.parse_args()
    load = os.getloadavg()
    print(json.dumps({"kind": "machine", "load": load, "python": platform.python_version()}))
    snaps = snapshots(args.area_x, args.objects, args.uavs, args.duration, args.seed)
    refs = args.planners.split(",") if args.uavs == 1 else ["sat"]
    for ref in refs:
        rows = time_planner(ref, snaps, args.seed)
        print(json.dumps(summary(ref, rows, "all")), flush=True)
        full = [r for r in rows if r["tracks"] == args.objects]
        print(json.dumps(summary(ref, full, f"{args.objects} tracks")), flush=True)
        cpus = np.array([r["cpu_s"] for r in rows])
        print(json.dumps({"kind": "cpu_s", "planner": ref, "values": cpus.round(4).tolist()}))


if __name__ == "__main__":
    main()
