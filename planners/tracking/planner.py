"""The Chapter 4 tracking OCP as a receding-horizon planner plug-in (``tracking-ocp``).

At every replanning time the planner states the OCP (4.4), (4.5a)-(4.5f), (4.7) from the
snapshot: one UAV, each track an iceberg with xi_hat_0 and v from the track mean and p0 from its
position covariance, the area from ``snapshot.area``, a horizon T_est (4.5). It solves it with a
named strategy of :mod:`planners.ocp.solve` (``fast`` by default), warm-started from its own
previous solution shifted by the time elapsed, and returns the path sampled every
``path_dt_s`` seconds, which the autopilot flies as waypoints.

If the solve fails, or takes longer than ``max_solve_s``, the plan falls back to the rest of the
previous plan (or, with none, a pursuit of the area centre) and says so: status ``fallback``
and a message naming the reason.

Choice of p0: the OCP's scalar p is the variance per axis of an isotropic position error
(Q = q I, R = r I in 4.4). A track's 2 x 2 position covariance is mapped to the isotropic one
with the same trace, p0 = (P_xx + P_yy) / 2, the mean of the two position variances: it keeps
the expected squared position error E|e|^2 = tr P, which is what the tracking objective weighs.

Lost tracks: a track whose uncertainty tr(P_pos) passes ``lost_trace_m2`` or whose last update
is older than ``lost_age_s`` is left out of the OCP, as the thesis's SaT leaves out a track
unlikely to be found (5.6.1); both limits are off (0) by default, as in Ch. 4.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from planners.ocp.dubins_model import PathBounds, dubins_arc, turn_rate_limit_rps
from planners.ocp.guess import shifted_guess
from planners.ocp.horizon import estimated_horizon_s
from planners.ocp.problem import OcpInstance, TrackingParams, intervals_for, tracking_instance
from planners.ocp.result import OcpSolution
from planners.ocp.solve import STRATEGIES, solve
from planners.tracking.factory import TRACKING_OCP
from planners.tracking.params import TrackingOcpParams
from sat_replay.angles import wrap_pi
from sat_replay.observers.tracker import tracks_in_reach
from sat_replay.types import (
    Area,
    Plan,
    PlanStage,
    SolverStats,
    TrackEstimate,
    UavPlan,
    UavState,
    Vec2,
    WorldSnapshot,
)


@dataclass(frozen=True)
class _Previous:
    """The last successful solution and when it was computed."""

    t_s: float
    solution: OcpSolution


class TrackingOcpPlanner:
    """Receding-horizon tracking OCP of Chapter 4 for one UAV (see the module docstring)."""

    name = TRACKING_OCP.name
    version = TRACKING_OCP.version
    description = TRACKING_OCP.description
    oracle = TRACKING_OCP.oracle
    Params: ClassVar[type[TrackingOcpParams]] = TrackingOcpParams

    def __init__(self, params: TrackingOcpParams, rng: np.random.Generator) -> None:
        self.params = params
        self.strategy = params.strategy
        self.rng = rng
        self.replan_period_s = params.replan_period_s
        self.replan_on: frozenset[str] = frozenset()
        self._previous: _Previous | None = None

    # ------------------------------------------------------------------ set-up

    def tracking_params(self, speed_mps: float) -> TrackingParams:
        p = self.params
        return TrackingParams(
            mu1=p.mu1,
            mu2=p.mu2,
            mu3=p.mu3,
            speed_mps=speed_mps,
            u_max_rps=turn_rate_limit_rps(speed_mps, math.radians(p.max_bank_deg)),
            q0_m2=p.q0_m2,
            r_m2=p.r_m2,
            k0_per_m2=p.k0_per_m2,
            dt_s=p.dt_s,
        )

    def instance(
        self, uav: UavState, tracks: tuple[TrackEstimate, ...], area: Area, speed_mps: float
    ) -> OcpInstance:
        """The OCP at the snapshot: time 0 is the snapshot time, tracks as icebergs; the UAV
        flies at ``speed_mps``."""
        prm = self.tracking_params(speed_mps)
        xi0 = np.array([t.mean[:2] for t in tracks], dtype=float)
        v = np.array([t.mean[2:] for t in tracks], dtype=float)
        p0 = np.array([0.5 * (t.covariance[0] + t.covariance[5]) for t in tracks])  # tr/2
        bounds = PathBounds.from_area(area, prm.u_max_rps, self.params.eta_m)
        horizon = self.params.horizon_s
        if horizon <= 0.0:
            horizon = estimated_horizon_s(np.array(uav.pose[:2]), xi0, speed_mps)  # (4.5)
        horizon = max(horizon, self.params.min_horizon_s)
        multiple = self.params.interval_multiple
        n = intervals_for(horizon, prm.dt_s)
        n = multiple * math.ceil(n / multiple)
        inst = tracking_instance(
            xi0, v, p0, z0=np.array(uav.pose), bounds=bounds, horizon_s=n * prm.dt_s, params=prm
        )
        return inst.with_intervals(n)

    # ------------------------------------------------------------------ planning

    def plan(self, snapshot: WorldSnapshot) -> Plan:
        t_start = time.perf_counter()
        # lost tracks (uncertainty or age past the limits) are left out, as SaT leaves them
        reach = tracks_in_reach(snapshot.tracks, self.params.lost_trace_m2, self.params.lost_age_s)
        if len(reach) != len(snapshot.tracks):
            snapshot = dataclasses.replace(snapshot, tracks=reach)
        if not snapshot.uavs:
            return self._plan(
                snapshot, (), SolverStats("fallback", message="no UAV in the snapshot")
            )
        uav = snapshot.uavs[0]
        others = tuple(self._remainder(snapshot, u) for u in snapshot.uavs[1:])
        if not snapshot.tracks:
            loiter, what = self._fallback_path(snapshot, uav)
            stats = SolverStats(
                "fallback",
                wall_s=time.perf_counter() - t_start,
                message=f"no tracks to plan for; {what}",
            )
            return self._plan(snapshot, (UavPlan(uav.uav_id, path=loiter), *others), stats)
        try:
            inst = self.instance(uav, snapshot.tracks, snapshot.area, _speed(snapshot, uav))
            options = {}
            if STRATEGIES[self.strategy].solver == "ipopt":
                options["ipopt.max_wall_time"] = self.params.max_solve_s
            sol = self._solve(inst, snapshot, options)
        except Exception as err:  # never raise for a feasible world: fall back, say why
            return self._fallback(
                snapshot, uav, others, t_start, f"OCP set-up or solve failed: {err}"
            )
        if sol.stats.status not in ("optimal", "feasible"):
            reason = f"solver status {sol.stats.status} ({sol.stats.message})"
            return self._fallback(snapshot, uav, others, t_start, reason, sol)
        if sol.stats.wall_s > self.params.max_solve_s:
            reason = (
                f"solve took {sol.stats.wall_s:.2f} s > max_solve_s {self.params.max_solve_s} s"
            )
            return self._fallback(snapshot, uav, others, t_start, reason, sol)
        self._previous = _Previous(snapshot.t_s, sol)
        path = _as_path(sol.path_xy(self.params.path_dt_s))
        order = _closest_approach_order(sol, inst, snapshot.tracks)
        stats = SolverStats(
            status=sol.stats.status,
            objective=sol.objective,
            wall_s=time.perf_counter() - t_start,
            iterations=sol.stats.iterations,
            message=(
                f"{self.strategy}: {sol.stats.message}; horizon {inst.horizon_s:.0f} s, "
                f"{inst.n_intervals} intervals, solver {sol.stats.solver_s:.3f} s, "
                f"build {sol.stats.build_s:.2f} s"
            ),
        )
        stages = (PlanStage("ocp", path=path, nodes=order, stats=stats),)
        terms = (*sol.terms.items(), ("horizon_s", inst.horizon_s))
        uavs = (UavPlan(uav.uav_id, path=path, order=order), *others)
        return self._plan(snapshot, uavs, stats, stages, terms)

    def _solve(
        self, inst: OcpInstance, snapshot: WorldSnapshot, options: dict[str, float]
    ) -> OcpSolution:
        """Warm-started from the previous solution: its turn rates from the elapsed time on,
        flown from the UAV's state now, then the visiting-order pursuit (``shifted_guess``).

        Shifting the previous NLP's primal and dual values instead (an exact IPOPT warm start)
        was tried and saved nothing: over a 200 s horizon the new 20 s of tail and the moved
        icebergs shift the optimum enough that IPOPT needs as many iterations either way.
        """
        prev = self._previous
        if prev is None:
            return solve(inst, self.strategy, options=options)
        guess = shifted_guess(inst, prev.solution.trajectory, snapshot.t_s - prev.t_s)
        return solve(inst, self.strategy, guess=guess, options=options)

    def _plan(
        self,
        snapshot: WorldSnapshot,
        uavs: tuple[UavPlan, ...],
        stats: SolverStats,
        stages: tuple[PlanStage, ...] = (),
        terms: tuple[tuple[str, float], ...] = (),
    ) -> Plan:
        return Plan(
            t_s=snapshot.t_s,
            planner=self.name,
            version=self.version,
            uavs=uavs,
            stats=stats,
            stages=stages,
            terms=tuple((k, float(v)) for k, v in terms),
        )

    def _fallback(
        self,
        snapshot: WorldSnapshot,
        uav: UavState,
        others: tuple[UavPlan, ...],
        t_start: float,
        reason: str,
        sol: OcpSolution | None = None,
    ) -> Plan:
        prev = self._remainder(snapshot, uav)
        if prev.path or prev.waypoints:
            path, what = prev.path, "flying the previous plan's remainder"
            plan_uav = prev
        else:
            path, what = self._fallback_path(snapshot, uav)
            plan_uav = UavPlan(uav.uav_id, path=path)
        stats = SolverStats(
            "fallback",
            objective=sol.objective if sol is not None else math.nan,
            wall_s=time.perf_counter() - t_start,
            iterations=sol.stats.iterations if sol is not None else 0,
            message=f"{reason}; {what}",
        )
        return self._plan(snapshot, (plan_uav, *others), stats)

    @staticmethod
    def _remainder(snapshot: WorldSnapshot, uav: UavState) -> UavPlan:
        """The previous plan of this UAV from the path point nearest to it on."""
        prev = snapshot.previous_plan.for_uav(uav.uav_id) if snapshot.previous_plan else None
        if prev is None:
            return UavPlan(uav.uav_id)
        path = prev.path
        if path:
            pts = np.asarray(path)
            k = int(np.argmin(np.hypot(pts[:, 0] - uav.x_m, pts[:, 1] - uav.y_m)))
            path = path[k:]
        return UavPlan(uav.uav_id, waypoints=prev.waypoints, path=path, order=prev.order)

    def _fallback_path(
        self, snapshot: WorldSnapshot, uav: UavState
    ) -> tuple[tuple[Vec2, ...], str]:
        """A pure pursuit of the area centre over one replanning period and more."""
        a = snapshot.area
        centre = ((a.x_min_m + a.x_max_m) / 2, (a.y_min_m + a.y_max_m) / 2)
        speed = _speed(snapshot, uav)
        u_max = turn_rate_limit_rps(speed, math.radians(self.params.max_bank_deg))
        dt = self.params.path_dt_s
        z = np.array(uav.pose, dtype=float)
        pts: list[Vec2] = [(float(z[0]), float(z[1]))]
        for _ in range(max(1, math.ceil(2.0 * self.replan_period_s / dt))):
            bearing = math.atan2(centre[1] - z[1], centre[0] - z[0])
            err = wrap_pi(bearing - z[2])
            z = dubins_arc(z, float(np.clip(err, -u_max, u_max)), speed, np.array([dt]))[0]
            pts.append((float(z[0]), float(z[1])))
        return tuple(pts), "pursuing the area centre"


def _speed(snapshot: WorldSnapshot, uav: UavState) -> float:
    """The UAV's reported speed, else the platform's."""
    return uav.speed_mps if uav.speed_mps > 0 else snapshot.platform.speed_mps


def _as_path(xy: np.ndarray) -> tuple[Vec2, ...]:
    return tuple((float(x), float(y)) for x, y in xy)


def _closest_approach_order(
    sol: OcpSolution, inst: OcpInstance, tracks: tuple[TrackEstimate, ...]
) -> tuple[int, ...]:
    """Track ids in the order the planned path passes closest to each (estimate moving by
    (4.5d)), sampled every second."""
    times = np.arange(0.0, inst.horizon_s + 1e-9, 1.0)
    xy = sol.trajectory.z_at(times)[:, :2]
    t_closest = []
    for i, _ in enumerate(tracks):
        est = inst.targets.xy0_m[i] + times[:, None] * inst.targets.v_mps[i]
        t_closest.append(times[int(np.argmin(np.hypot(*(xy - est).T)))])
    return tuple(tracks[i].target_id for i in np.argsort(t_closest, kind="stable"))
