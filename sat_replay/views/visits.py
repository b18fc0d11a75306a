"""When a plan will visit each target: the time to set against the target's NVP deadline.

For each UAV of a plan, in this order of preference:

1. waypoints that name a target (``target_id >= 0``): the UAV flies from its position at the
   plan time along its planned ``path`` when it has one (arc length up to the path vertex nearest
   the waypoint, searched forward from the previous visit, so a path that passes a point twice
   is followed in order), else straight from waypoint to waypoint; loiters of earlier
   waypoints add their ``loiter_s``. Time = distance / UAV speed.
2. only a visiting ``order`` (target ids): the UAV intercepts each target's estimate in turn,
   the estimate moving with its velocity from the plan time (the intercept derived for (5.27),
   see docs/thesis-notes.md), in straight lines at the UAV speed.

Both ignore the turn radius (a Dubins detour adds a few seconds per turn), so a planned visit
close to the deadline is a warning rather than proof of a miss.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from sat_replay.types import Plan, TrackEstimate, UavPlan

Vec2 = tuple[float, float]


def intercept_time_s(
    uav_xy_m: Vec2, target_xy_m: Vec2, target_v_mps: Vec2, speed_mps: float
) -> float:
    """Smallest tau >= 0 with |s0 + v tau - p| = U tau: a UAV at p flying at U meets a target at s0
    moving with v. From w = s0 - p: (U^2 - |v|^2) tau^2 - 2 (w.v) tau - |w|^2 = 0 (the quadratic of
    (5.27) in docs/thesis-notes.md, with t_k = 0). inf when the target outruns the UAV."""
    wx, wy = target_xy_m[0] - uav_xy_m[0], target_xy_m[1] - uav_xy_m[1]
    vx, vy = target_v_mps
    a = speed_mps * speed_mps - (vx * vx + vy * vy)
    b = wx * vx + wy * vy  # (w.v); the equation is a tau^2 - 2 b tau - |w|^2 = 0
    c = wx * wx + wy * wy
    if c == 0.0:
        return 0.0
    if a > 0.0:  # the UAV is faster: exactly one positive root
        return (b + math.sqrt(b * b + a * c)) / a
    if b >= 0.0:  # as fast or slower, and the target is not closing in
        return math.inf
    if a == 0.0:
        return -c / (2.0 * b)
    disc = b * b + a * c  # a < 0: the target closes in, met only if it comes near enough
    return (b + math.sqrt(disc)) / a if disc >= 0.0 else math.inf


def _waypoint_visits(uav_plan: UavPlan, start_xy_m: Vec2, speed_mps: float) -> dict[int, float]:
    """Seconds from the plan time to each target waypoint (case 1 of the module docstring)."""
    out: dict[int, float] = {}
    path = np.asarray(uav_plan.path, dtype=float).reshape(-1, 2)
    if len(path) >= 2:
        lead = math.dist(start_xy_m, tuple(path[0]))
        steps = np.hypot(*np.diff(path, axis=0).T)
        arc = lead + np.concatenate([[0.0], np.cumsum(steps)])
    loiter_s = 0.0
    cursor = 0
    here = start_xy_m
    distance_m = 0.0
    for wp in uav_plan.waypoints:
        if len(path) >= 2:
            d2 = np.sum((path[cursor:] - (wp.x_m, wp.y_m)) ** 2, axis=1)
            cursor += int(np.argmin(d2))
            distance_m = float(arc[cursor]) + math.sqrt(float(d2.min()))
        else:
            distance_m += math.dist(here, (wp.x_m, wp.y_m))
            here = (wp.x_m, wp.y_m)
        if wp.target_id >= 0 and wp.target_id not in out:
            out[wp.target_id] = distance_m / speed_mps + loiter_s
        loiter_s += wp.loiter_s
    return out


def _order_visits(
    order: tuple[int, ...],
    start_xy_m: Vec2,
    speed_mps: float,
    tracks: Mapping[int, TrackEstimate],
) -> dict[int, float]:
    """Seconds from the plan time to each target of ``order`` (case 2 of the docstring)."""
    out: dict[int, float] = {}
    here, t_s = start_xy_m, 0.0
    for target_id in order:
        track = tracks.get(target_id)
        if track is None or target_id in out:
            continue
        x, y, vx, vy = track.mean
        s_now = (x + vx * t_s, y + vy * t_s)  # the estimate when the UAV sets off
        tau = intercept_time_s(here, s_now, (vx, vy), speed_mps)
        if not math.isfinite(tau):
            break
        t_s += tau
        here = (x + vx * t_s, y + vy * t_s)
        out[target_id] = t_s
    return out


def planned_visits(
    plan: Plan,
    uav_xy_m: Mapping[int, Vec2],
    speed_mps: Mapping[int, float],
    tracks: Mapping[int, TrackEstimate],
) -> dict[int, float]:
    """Mission time (s) at which ``plan`` visits each target it names, over all its UAVs (the
    earliest when several do). ``uav_xy_m`` and ``speed_mps``: each UAV's position and speed at
    the plan time (UAVs missing from either are skipped); ``tracks``: the estimates at the plan
    time, by target id (used for plans that give only a visiting order)."""
    visits: dict[int, float] = {}
    for uav_plan in plan.uavs:
        start = uav_xy_m.get(uav_plan.uav_id)
        speed = speed_mps.get(uav_plan.uav_id)
        if start is None or speed is None or speed <= 0:
            continue
        if any(wp.target_id >= 0 for wp in uav_plan.waypoints):
            rel = _waypoint_visits(uav_plan, start, speed)
        else:
            rel = _order_visits(uav_plan.order, start, speed, tracks)
        for target_id, dt_s in rel.items():
            t_s = plan.t_s + dt_s
            if t_s < visits.get(target_id, math.inf):
                visits[target_id] = t_s
    return visits
