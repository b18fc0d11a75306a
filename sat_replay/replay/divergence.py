"""How far one plan departs from another, and from the flight actually flown.

A UAV's plan is read as a polyline from the UAV's position through its sampled path (or its
waypoints when it has no path), flown at the UAV's speed. Over a horizon of H seconds:

- ``first_waypoint_m``: distance between the two plans' first waypoints (first path points when
  a plan has no waypoints);
- ``order_agreement``: the fraction of visiting-order positions on which the plans agree, over
  the longer of the two orders (1 when neither has an order);
- ``path_distance_m``: mean distance between the two plans' positions at the same times;
- ``flight_deviation_m``: largest distance from the recorded positions over the horizon to the
  plan's polyline (not time-matched: the autopilot's turns lag a polyline).

:func:`departs` says when the recorded flight no longer follows what the candidate would have
flown: the flight follows the recorded plan, so it is when the candidate's positions leave the
recorded plan's by more than the threshold on average over the horizon (the FOV radius by
default); without a recorded plan, when the flight leaves the candidate's polyline by more.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sat_replay.types import UavPlan, UavState


@dataclass(frozen=True)
class PlanDivergence:
    uav_id: int
    first_waypoint_m: float
    order_agreement: float
    path_distance_m: float
    flight_deviation_m: float


def polyline(plan: UavPlan, start_xy: tuple[float, float]) -> np.ndarray:
    points = list(plan.path) or [(w.x_m, w.y_m) for w in plan.waypoints]
    return np.array([start_xy, *points], dtype=float)


def positions_at(line: np.ndarray, speed_mps: float, times_s: np.ndarray) -> np.ndarray:
    """Positions reached along ``line`` at ``times_s`` after its start at constant speed; the
    last point is held once the line ends."""
    seg = np.hypot(*np.diff(line, axis=0).T) if len(line) > 1 else np.zeros(0)
    s_nodes = np.concatenate([[0.0], np.cumsum(seg)])
    s = np.clip(speed_mps * times_s, 0.0, s_nodes[-1])
    return np.column_stack([np.interp(s, s_nodes, line[:, 0]), np.interp(s, s_nodes, line[:, 1])])


def first_point(plan: UavPlan) -> tuple[float, float] | None:
    if plan.waypoints:
        return (plan.waypoints[0].x_m, plan.waypoints[0].y_m)
    return plan.path[0] if plan.path else None


def order_agreement(a: tuple[int, ...], b: tuple[int, ...]) -> float:
    n = max(len(a), len(b))
    if n == 0:
        return 1.0
    return sum(1 for x, y in zip(a, b, strict=False) if x == y) / n


def compare_plans(
    candidate: UavPlan,
    reference: UavPlan | None,
    uav: UavState,
    flown: np.ndarray,
    horizon_s: float,
    step_s: float = 1.0,
) -> PlanDivergence:
    """Divergence of ``candidate`` from ``reference`` and from ``flown`` ((k, 3) rows of t_s,
    x, y of the recorded flight from the plan's time on)."""
    times = np.arange(0.0, horizon_s + 1e-9, step_s)
    start = (uav.x_m, uav.y_m)
    cand = positions_at(polyline(candidate, start), uav.speed_mps, times)
    first_wp = path_dist = math.nan
    agreement = math.nan
    if reference is not None:
        ref = positions_at(polyline(reference, start), uav.speed_mps, times)
        path_dist = float(np.mean(np.hypot(*(cand - ref).T)))
        a, b = first_point(candidate), first_point(reference)
        if a is not None and b is not None:
            first_wp = math.hypot(a[0] - b[0], a[1] - b[1])
        agreement = order_agreement(candidate.order, reference.order)
    deviation = math.nan
    if len(flown):
        inside = flown[:, 0] - uav.t_s <= horizon_s + 1e-9
        if inside.any():
            line = polyline(candidate, start)
            deviation = float(np.max(distance_to_polyline(flown[inside, 1:], line)))
    return PlanDivergence(uav.uav_id, first_wp, agreement, path_dist, deviation)


def distance_to_polyline(points: np.ndarray, line: np.ndarray) -> np.ndarray:
    """(k,) distance from each point to the nearest point of the polyline ``line`` (m, 2)."""
    if len(line) == 1:
        return np.hypot(*(points - line[0]).T)
    a, b = line[:-1], line[1:]
    ab = b - a
    ab2 = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-12)
    ap = points[:, None, :] - a[None, :, :]
    u = np.clip(np.einsum("kij,ij->ki", ap, ab) / ab2, 0.0, 1.0)
    nearest = a[None, :, :] + u[:, :, None] * ab[None, :, :]
    return np.min(np.hypot(*(points[:, None, :] - nearest).transpose(2, 0, 1)), axis=1)


def departs(div: PlanDivergence, has_reference: bool, threshold_m: float) -> bool:
    if has_reference:
        return div.path_distance_m > threshold_m
    return div.flight_deviation_m > threshold_m
