"""Where a search-and-track planner gains or loses the score H over mission time, against the
base cases on the same worlds: one JSON line per (planner, area, run).

    .venv/bin/python -m tools.sat_diagnose --planners sat@1,lawnmower,loop,oracle \\
        --area-x 1000 1600 2200 --runs 6 --duration 600 --workers 2 --out out/diagnose.jsonl

Every (area, run) pair gets the world seed a campaign with ``--seed`` (2018) would give it
(:func:`sat_replay.campaign.spec.derive_seed`), so the lines pair with the campaign's rows and
with each other. Each line holds, besides the score:

* ``h_by_minute``: H over each minute of mission time (the mean of h_i(k) (5.35b) over the
  objects and the samples of that minute); ``h_cumulative_by_minute``: H from the start to the
  end of each minute;
* ``coverage_by_minute``: the fraction of the area the sensor has seen at least once by the end
  of each minute (a 25 m raster, each point counted when within the FOV radius of the UAV at a
  1 s sample, across the edges of a periodic area); ``new_coverage_per_km``: area seen for the
  first time per km flown in the first 5 minutes, in km^2;
* ``first_detection_s``: per object, the time of its first detection (null: never);
  ``losses``: per object, how many times its estimate left the FOV radius after being inside;
* ``time_near_tracks_fraction``: the share of the 1 s samples at which the UAV sees an object
  it already had a track of (tracking) rather than only unseen ground;
* for planners that record stages: per stage the status counts and median wall time, the
  fallbacks with their stage, the mPCTSP's time-limit hits and median proven gap, the number
  of cell nodes and the prize of each mPCTSP answer, and how far the UAV flew along each plan
  before the next one (``flown_per_plan_m``).
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import sys
from collections import defaultdict
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from sat_replay.campaign.spec import derive_seed
from sat_replay.metrics import quantile
from sat_replay.mission.run import prepare, run_prepared
from sat_replay.types import (
    Area,
    DetectionSet,
    Event,
    NvpSet,
    Plan,
    ProbabilityGrid,
    TrackSet,
    TruthSet,
    UavState,
)

RASTER_M = 25.0


class DiagnosisSink:
    """Collects what the diagnosis needs from one mission (the loop's Sink protocol)."""

    def __init__(self, area: Area, fov_radius_m: float) -> None:
        self.area = area
        self.fov = fov_radius_m
        self.states: list[tuple[float, int, float, float]] = []
        self.first_seen: dict[int, float] = {}
        self.seen_tracked = 0
        self.seen_samples = 0
        self.flags: list[tuple[float, dict[int, bool]]] = []
        self.plans: list[Plan] = []
        self._tracked: set[int] = set()
        self._last_state_t: dict[int, float] = {}

    def uav_state(self, state: UavState) -> None:
        if state.t_s >= self._last_state_t.get(state.uav_id, -1.0) + 1.0 - 1e-9:
            self._last_state_t[state.uav_id] = state.t_s
            self.states.append((state.t_s, state.uav_id, state.x_m, state.y_m))

    def scan(self, scan: DetectionSet) -> None:
        ids = [d.target_id for d in scan.detections]
        for tid in ids:
            self.first_seen.setdefault(tid, scan.t_s)
        if abs(scan.t_s - round(scan.t_s)) < 1e-6:
            self.seen_samples += 1
            self.seen_tracked += any(t in self._tracked for t in ids)

    def truth(self, truth: TruthSet) -> None:
        self._truth = truth

    def estimates(self, tracks: TrackSet, grid: ProbabilityGrid | None, nvp: NvpSet) -> None:
        self._tracked = {t.target_id for t in tracks.tracks}
        truth = getattr(self, "_truth", None)
        if truth is None or abs(truth.t_s - tracks.t_s) > 1e-9:
            return
        by_id = {t.target_id: t for t in tracks.tracks}
        flags = {}
        for target in truth.targets:
            track = by_id.get(target.target_id)
            ok = False
            if track is not None:
                dx, dy = track.mean[0] - target.x_m, track.mean[1] - target.y_m
                if self.area.wrap:
                    dx -= self.area.width_m * round(dx / self.area.width_m)
                    dy -= self.area.height_m * round(dy / self.area.height_m)
                ok = dx * dx + dy * dy <= self.fov**2
            flags[target.target_id] = ok
        self.flags.append((tracks.t_s, flags))

    def plan(self, plan: Plan) -> None:
        self.plans.append(plan)

    def event(self, event: Event) -> None:
        pass


def coverage_by_minute(sink: DiagnosisSink, area: Area, minutes: int) -> tuple[list, float]:
    """Cumulative fraction of the area seen by the end of each minute; km^2 of new ground per
    km flown in the first five minutes (or the whole mission if shorter)."""
    xs = np.arange(area.x_min_m + RASTER_M / 2, area.x_max_m, RASTER_M)
    ys = np.arange(area.y_min_m + RASTER_M / 2, area.y_max_m, RASTER_M)
    gx, gy = np.meshgrid(xs, ys)
    pts = np.column_stack([gx.ravel(), gy.ravel()])
    seen = np.zeros(pts.shape[0], dtype=bool)
    period = np.array([area.width_m, area.height_m])
    rows = [(t, x, y) for t, _, x, y in sink.states]
    states = np.array(rows) if rows else np.zeros((0, 3))
    out = []
    flown_5 = 0.0
    seen_5 = 0.0
    k = 0
    first = min(5, minutes)
    prev: np.ndarray | None = None
    for minute in range(1, minutes + 1):
        while k < states.shape[0] and states[k, 0] <= 60.0 * minute + 1e-9:
            d = pts - states[k, 1:]
            if area.wrap:
                d -= period * np.rint(d / period)
            seen |= np.einsum("ij,ij->i", d, d) <= sink.fov**2
            if prev is not None and states[k, 0] <= 60.0 * first + 1e-9:
                flown_5 += float(np.hypot(*(states[k, 1:] - prev)))
            prev = states[k, 1:]
            k += 1
        out.append(float(seen.mean()))
        if minute == first:
            seen_5 = float(seen.mean()) * area.width_m * area.height_m / 1e6
    rate = seen_5 / (flown_5 / 1000.0) if flown_5 > 0 else math.nan
    return out, rate


def h_by_minute(sink: DiagnosisSink, minutes: int) -> tuple[list, list]:
    per = defaultdict(lambda: [0, 0])
    for t, flags in sink.flags:
        m = min(minutes - 1, int(max(0.0, t - 1e-9) // 60.0))
        per[m][0] += sum(flags.values())
        per[m][1] += len(flags)
    h = [per[m][0] / per[m][1] if per[m][1] else math.nan for m in range(minutes)]
    cum, num, den = [], 0, 0
    for m in range(minutes):
        num += per[m][0]
        den += per[m][1]
        cum.append(num / den if den else math.nan)
    return h, cum


def losses(sink: DiagnosisSink) -> dict[int, int]:
    out: dict[int, int] = defaultdict(int)
    last: dict[int, bool] = {}
    for _, flags in sink.flags:
        for tid, ok in flags.items():
            if last.get(tid) and not ok:
                out[tid] += 1
            last[tid] = ok
    return dict(out)


def stage_figures(sink: DiagnosisSink) -> dict[str, Any]:
    status: dict[str, dict[str, int]] = defaultdict(lambda: defaultdict(int))
    walls: dict[str, list[float]] = defaultdict(list)
    gaps, cells, prizes = [], [], []
    fallbacks: dict[str, int] = defaultdict(int)
    for plan in sink.plans:
        for st in plan.stages:
            status[st.name][st.stats.status] += 1
            walls[st.name].append(st.stats.wall_s)
            if st.name == "mpctsp":
                if math.isfinite(st.stats.gap):
                    gaps.append(st.stats.gap)
                cells.append(sum(1 for n in st.nodes if n < 0))
        if plan.stats.status == "fallback":
            fallbacks[plan.stats.message.split(":")[0]] += 1
        prize = plan.term("prize")
        if prize is not None:
            prizes.append(prize)
    return {
        "stage_status": {k: dict(v) for k, v in status.items()},
        "stage_wall_median_s": {k: quantile(v, 0.5) for k, v in walls.items()},
        "fallbacks_by_stage": dict(fallbacks),
        "mpctsp_time_limit": status.get("mpctsp", {}).get("time_limit", 0),
        "mpctsp_gap_median": quantile(gaps, 0.5),
        "mpctsp_cells_median": quantile(cells, 0.5),
        "prize_median": quantile(prizes, 0.5),
        "planner_wall_median_s": quantile([p.stats.wall_s for p in sink.plans], 0.5),
        "planner_wall_p95_s": quantile([p.stats.wall_s for p in sink.plans], 0.95),
    }


def flown_per_plan(sink: DiagnosisSink) -> list[float]:
    times = [p.t_s for p in sink.plans]
    states = [(t, x, y) for t, u, x, y in sink.states if u == 0]
    out = []
    for a, b in zip(times, [*times[1:], math.inf], strict=True):
        pts = [(x, y) for t, x, y in states if a - 1e-9 <= t <= b + 1e-9]
        out.append(
            float(sum(math.hypot(q[0] - p[0], q[1] - p[1]) for p, q in itertools.pairwise(pts)))
        )
    return out


def diagnose(task: dict[str, Any]) -> dict[str, Any]:
    setting = {"area_x": task["area_x"], "objects": task["objects"], **task.get("scenario", {})}
    mission = prepare(
        "sat", task["planner"], task["seed"], setting, task.get("params", {}), task["duration"]
    )
    world = mission.world
    sink = DiagnosisSink(world.area, world.fov_radius_m)
    result = run_prepared(mission, None, extra_sinks=(sink,))
    minutes = max(1, math.ceil(task["duration"] / 60.0 - 1e-9))
    h_min, h_cum = h_by_minute(sink, minutes)
    cov, rate = coverage_by_minute(sink, world.area, minutes)
    ids = list(world.target_ids)
    row = {
        "planner": task["planner"],
        "version": mission.config.planner_version,
        "area_x": task["area_x"],
        "objects": task["objects"],
        "run": task["run"],
        "seed": task["seed"],
        "duration_s": task["duration"],
        "score_H": result.score_h,
        "h_by_minute": h_min,
        "h_cumulative_by_minute": h_cum,
        "coverage_by_minute": cov,
        "new_coverage_km2_per_km_5min": rate,
        "first_detection_s": {str(i): sink.first_seen.get(i) for i in ids},
        "losses": {str(i): losses(sink).get(i, 0) for i in ids},
        "time_near_tracks_fraction": sink.seen_tracked / max(1, sink.seen_samples),
        "replans": result.replans,
        "fallbacks": result.fallbacks,
        "flown_per_plan_m_median": quantile(flown_per_plan(sink), 0.5),
        **stage_figures(sink),
    }
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--planners", default="sat@1,lawnmower,loop,random,oracle")
    ap.add_argument("--area-x", type=float, nargs="+", default=[1000.0, 1600.0, 2200.0])
    ap.add_argument("--objects", type=int, default=5)
    ap.add_argument("--runs", type=int, default=6)
    ap.add_argument("--first-run", type=int, default=0)
    ap.add_argument("--duration", type=float, default=600.0)
    ap.add_argument("--seed", type=int, default=2018, help="the campaign seed of the pairs")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--param", action="append", default=[], help="PLANNER.key=value")
    ap.add_argument("--out", type=Path, help="also append the lines to this file")
    args = ap.parse_args()
    params: dict[str, dict[str, str]] = defaultdict(dict)
    for item in args.param:
        lhs, _, value = item.partition("=")
        planner, _, key = lhs.partition(".")
        params[planner][key] = value
    tasks = []
    for run in range(args.first_run, args.first_run + args.runs):
        for x in args.area_x:
            setting = (("area_x", float(x)),)
            seed = derive_seed(args.seed, setting, run)
            for planner in args.planners.split(","):
                tasks.append(
                    {
                        "planner": planner,
                        "area_x": float(x),
                        "objects": args.objects,
                        "run": run,
                        "seed": seed,
                        "duration": args.duration,
                        "params": params.get(planner, {}),
                    }
                )
    out = args.out.open("a") if args.out else None
    with ProcessPoolExecutor(args.workers) as pool:
        for row in pool.map(diagnose, tasks):
            line = json.dumps(row)
            print(line, flush=True)
            if out is not None:
                out.write(line + "\n")
                out.flush()
    if out is not None:
        out.close()
    sys.exit(0)


if __name__ == "__main__":
    main()
