"""``visitation``: the chapter 3 target visitation planner (3.5) as a plug-in.

At each replan: icebergs whose uncertainty sigma = tr(P_pos) (3.11) is below 10 % of the mean are
left out (3.5.6, so a UAV does not loop between the icebergs it just saw); the MILP of
:mod:`planners.visitation.milp` orders the rest for every UAV; a UAV left without an iceberg
flies to the nearest one in Dubins distance with free final heading (3.5.7). Icebergs are taken
as stationary at their current estimate over the plan (assumption 2 of 3.5.1).

Replanning is sample-based every ``replan_period_s`` (5 s in Table 3.2) or, with
``event_based``, at every loiter start (3.7.2: the ground station re-optimises while the UAV
circles an iceberg for ``loiter_s``).

Lost tracks: a track whose uncertainty tr(P_pos) passes ``lost_trace_m2`` or whose last update
is older than ``lost_age_s`` is left out of the problem, as the thesis's SaT leaves out a track
unlikely to be found (5.6.1); both limits are off (0) by default, the thesis's Ch. 3
setting, where the icebergs are known and revisited.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import ClassVar

import numpy as np

from planners.geometry.dubins import dubins_distances_to_points, dubins_path_to_point, sample_path
from planners.visitation.factory import VISITATION
from planners.visitation.milp import (
    VisitationInfeasible,
    VisitationProblem,
    VisitationSolution,
    solve_visitation,
)
from planners.visitation.params import VisitationParams
from sat_replay.observers.tracker import tracks_in_reach
from sat_replay.types import (
    Plan,
    SolverStats,
    TrackEstimate,
    UavPlan,
    UavState,
    Waypoint,
    WorldSnapshot,
)


def kept_icebergs(tracks: tuple[TrackEstimate, ...], fraction: float) -> list[TrackEstimate]:
    """3.5.6: drop the icebergs whose sigma is below ``fraction`` of the mean sigma."""
    if not tracks:
        return []
    sigma = np.array([t.position_uncertainty_m2 for t in tracks])
    threshold = fraction * float(sigma.mean())
    kept = [t for t, s in zip(tracks, sigma, strict=True) if s >= threshold]
    return kept or list(tracks)


class VisitationPlanner:
    name = VISITATION.name
    version = VISITATION.version
    description = VISITATION.description
    oracle = VISITATION.oracle
    Params: ClassVar[type[VisitationParams]] = VisitationParams

    def __init__(self, params: VisitationParams, rng: np.random.Generator) -> None:
        self.params = params
        self.replan_period_s = math.inf if params.event_based else params.replan_period_s
        self.replan_on = frozenset({"loiter_started"}) if params.event_based else frozenset()

    def plan(self, snapshot: WorldSnapshot) -> Plan:
        started = time.perf_counter()
        # lost tracks (uncertainty or age past the limits) are left out, as SaT leaves them
        reach = tracks_in_reach(snapshot.tracks, self.params.lost_trace_m2, self.params.lost_age_s)
        if len(reach) != len(snapshot.tracks):
            snapshot = dataclasses.replace(snapshot, tracks=reach)
        radius = snapshot.platform.turn_radius_m
        icebergs = kept_icebergs(snapshot.tracks, self.params.exclude_fraction)
        if not icebergs:
            stats = SolverStats(
                "heuristic", wall_s=time.perf_counter() - started, message="no tracks"
            )
            return Plan(snapshot.t_s, self.name, self.version, (), stats)
        problem = VisitationProblem(
            uav_poses=np.array([u.pose for u in snapshot.uavs]),
            iceberg_xy=np.array([t.position for t in icebergs]),
            sigma=np.array([t.position_uncertainty_m2 for t in icebergs]),
            turn_radius_m=radius,
            tau=self.params.tau,
        )
        try:
            solution: VisitationSolution | None = solve_visitation(
                problem,
                self.params.time_limit_s,
                self.params.solver,
                self.params.formulation,
            )
            sequences = list(solution.sequences) if solution is not None else []
            status = solution.status if solution is not None else "failed"
            message = "" if status == "optimal" else "time limit: best sequence found, not proved"
        except VisitationInfeasible as exc:
            solution, sequences = None, [() for _ in snapshot.uavs]
            status, message = "fallback", f"{exc}; every UAV goes to its nearest iceberg"
        for k, uav in enumerate(snapshot.uavs):
            if not sequences[k]:  # 3.5.7: a UAV without an iceberg tracks the nearest one
                dist = dubins_distances_to_points(uav.pose, problem.iceberg_xy, radius)
                sequences[k] = (int(np.argmin(dist)),)
        uav_plans = tuple(
            self._uav_plan(uav, [icebergs[i] for i in seq], radius)
            for uav, seq in zip(snapshot.uavs, sequences, strict=True)
        )
        wall = time.perf_counter() - started
        if solution is None:
            stats = SolverStats(status, wall_s=wall, message=message)
            terms: tuple[tuple[str, float], ...] = ()
        else:
            stats = SolverStats(status, objective=solution.objective, wall_s=wall)
            terms = (("F1", solution.f1), ("F2", solution.f2), ("mu", solution.mu))
        return Plan(snapshot.t_s, self.name, self.version, uav_plans, stats, terms=terms)

    def _uav_plan(self, uav: UavState, visits: list[TrackEstimate], radius: float) -> UavPlan:
        loiter = self.params.loiter_s
        waypoints = tuple(
            Waypoint(float(t.mean[0]), float(t.mean[1]), loiter, t.target_id) for t in visits
        )
        first = sample_path(dubins_path_to_point(uav.pose, visits[0].position, radius), 20.0)
        path = [(float(x), float(y)) for x, y, _ in first]
        path += [(w.x_m, w.y_m) for w in waypoints[1:]]
        return UavPlan(uav.uav_id, waypoints, tuple(path), tuple(t.target_id for t in visits))
