"""The CPU and wall time of one campaign run per planner: a ``sat`` scenario mission flown in
this process without a log, as a campaign worker flies it, JSON lines.

    .venv/bin/python -m tools.run_cost --planners sat,sat@1,lawnmower,loop,random,oracle \\
        --set area_x=2200 --duration 600

CPU is ``time.process_time`` of this process over the mission (the solvers run in it), the
cost a run has on a core of its own; the wall time is what it took on this machine at the
load printed. The ``sat`` planners stop their stages at wall-clock limits, so on a loaded
machine they do less work per replan and their CPU here is a lower bound of an idle core's.
"""

from __future__ import annotations

import argparse
import json
import os
import time

from sat_replay.mission.run import prepare, run_prepared


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--planners", default="sat,sat@1,lawnmower,loop,random,oracle")
    ap.add_argument("--set", action="append", default=[], help="scenario key=value (repeat)")
    ap.add_argument("--duration", type=float, default=600.0)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    overrides = dict(s.split("=", 1) for s in args.set)
    for ref in args.planners.split(","):
        load = os.getloadavg()[0]
        mission = prepare("sat", ref, args.seed, overrides, {}, args.duration)
        w0, c0 = time.perf_counter(), time.process_time()
        result = run_prepared(mission, None)
        line = {
            "kind": "run",
            "planner": ref,
            "version": mission.config.planner_version,
            "overrides": overrides,
            "duration_s": args.duration,
            "cpu_s": time.process_time() - c0,
            "wall_s": time.perf_counter() - w0,
            "load": load,
            "score_H": result.score_h,
        }
        print(json.dumps(line), flush=True)


if __name__ == "__main__":
    main()
