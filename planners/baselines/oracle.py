"""``oracle``: the perfect-information case of 5.7.3, declared as seeing the truth.

With the true positions and velocities of every object, for each object

    t_last(i) = the time at which its estimate's error first exceeds the FOV radius

(0 if it has no estimate or is already outside). The estimate and the truth are both carried
forward at constant velocity from now, so with e0 = truth - estimate (shortest across the edges
of a periodic area) and e_v the velocity difference, t_last solves |e0 + e_v t| = FOV_radius.
The object visiting order is then chosen over the permutations of all objects, each timed by
the intercept (5.27) of the *true* motion from the UAV (:mod:`planners.sat.intercept`),
lexicographically (5.36):

    A) min_j sum_i (t_last(i) - trail_t^j(i))^2,  then  B) min tour length.      (5.36a-b)

The search runs level by level over the visiting sequences, all partial sequences of a level
evaluated at once (vectorised intercepts). Up to ``exact_max`` objects (8 by default: 8! =
40320 sequences) every sequence is kept, so the answer is exact; beyond, only the
``beam_width`` best partial sequences by (partial A, partial B) survive each level: a beam
search, a heuristic (partial A is a lower bound on the final A, so the beam keeps the sequences
that are best so far). The UAV flies straight to the meeting points (waypoints, the autopilot
turns), which is why the thesis calls it not optimal: it ignores the turn-rate limit.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from planners.baselines.factories import ORACLE
from planners.baselines.params import OracleParams
from planners.sat.intercept import intercept_batch
from sat_replay.observers.wrap import periodic_delta
from sat_replay.types import (
    Area,
    Plan,
    PlanStage,
    SolverStats,
    TargetTruth,
    TrackEstimate,
    UavPlan,
    Waypoint,
    WorldSnapshot,
)

TIE_REL = 1e-9


def time_last(
    truth: TargetTruth,
    track: TrackEstimate | None,
    fov_radius_m: float,
    area: Area | None,
    t_max_s: float,
) -> float:
    """t_last of 5.7.3 (module docstring), seconds from now, capped at ``t_max_s``."""
    if track is None:
        return 0.0
    e0 = periodic_delta(np.array([truth.x_m - track.mean[0], truth.y_m - track.mean[1]]), area)
    ev = np.array([truth.vx_mps - track.mean[2], truth.vy_mps - track.mean[3]])
    a = float(ev @ ev)
    b = 2.0 * float(e0 @ ev)
    c = float(e0 @ e0) - fov_radius_m**2
    if c >= 0.0:
        return 0.0  # already outside the FOV
    if a == 0.0:
        return t_max_s
    root = (-b + math.sqrt(b * b - 4.0 * a * c)) / (2.0 * a)  # the positive root (c < 0)
    return float(min(root, t_max_s))


@dataclass(frozen=True)
class VisitSequence:
    """The chosen visiting order (indices into the objects), its visit times, meeting points,
    the costs A and B of (5.36), and whether it is exact."""

    order: tuple[int, ...]
    times_s: np.ndarray
    points_m: np.ndarray
    cost_a: float
    cost_b_m: float
    exact: bool
    evaluated: int


def best_sequence(
    uav_xy_m: np.ndarray,
    s0_m: np.ndarray,
    v_mps: np.ndarray,
    t_last_s: np.ndarray,
    speed_mps: float,
    area: Area | None = None,
    eta_m: float = 0.0,
    exact_max: int = 8,
    beam_width: int = 5000,
) -> VisitSequence:
    """The visiting order of (5.36) (module docstring) for objects moving as s0 + v t."""
    s0 = np.asarray(s0_m, dtype=float).reshape(-1, 2)
    v = np.asarray(v_mps, dtype=float).reshape(-1, 2)
    t_last = np.asarray(t_last_s, dtype=float).reshape(-1)
    n = s0.shape[0]
    exact = n <= exact_max
    width = math.factorial(n) if exact else int(beam_width)
    orders = np.zeros((1, 0), dtype=np.int64)
    p = np.asarray(uav_xy_m, dtype=float).reshape(1, 2)
    t = np.zeros(1)
    cost_a = np.zeros(1)
    cost_b = np.zeros(1)
    times = np.zeros((1, 0))
    points = np.zeros((1, 0, 2))
    evaluated = 0
    for _ in range(n):
        visited = np.zeros((orders.shape[0], n), dtype=bool)
        if orders.shape[1]:
            np.put_along_axis(visited, orders, True, axis=1)
        row, nxt = np.nonzero(~visited)
        evaluated += row.size
        tau, meet = intercept_batch(p[row], t[row], s0[nxt], v[nxt], speed_mps, area, eta_m)
        t_new = t[row] + tau  # (5.27)
        cost_a_new = cost_a[row] + (t_last[nxt] - t_new) ** 2  # (5.36a)
        cost_b_new = cost_b[row] + speed_mps * tau  # (5.36b): the distance flown
        keep = np.lexsort((cost_b_new, cost_a_new))[:width]
        row, nxt = row[keep], nxt[keep]
        orders = np.concatenate([orders[row], nxt[:, None]], axis=1)
        times = np.concatenate([times[row], t_new[keep][:, None]], axis=1)
        points = np.concatenate([points[row], meet[keep][:, None, :]], axis=1)
        p, t = meet[keep], t_new[keep]
        cost_a, cost_b = cost_a_new[keep], cost_b_new[keep]
    best_a = float(cost_a.min()) if cost_a.size else 0.0
    ties = np.flatnonzero(cost_a <= best_a + TIE_REL * max(1.0, best_a))
    j = int(ties[np.argmin(cost_b[ties])]) if ties.size else 0
    return VisitSequence(
        order=tuple(int(i) for i in orders[j]) if orders.size else (),
        times_s=times[j] if orders.size else np.zeros(0),
        points_m=points[j] if orders.size else np.zeros((0, 2)),
        cost_a=float(cost_a[j]) if cost_a.size else 0.0,
        cost_b_m=float(cost_b[j]) if cost_b.size else 0.0,
        exact=exact,
        evaluated=evaluated,
    )


class OraclePlanner:
    name = ORACLE.name
    version = ORACLE.version
    description = ORACLE.description
    oracle = ORACLE.oracle
    Params: ClassVar[type[OracleParams]] = OracleParams

    def __init__(self, params: OracleParams, rng: np.random.Generator) -> None:
        self.params = params
        self.replan_period_s = params.dt_sim_s
        self.replan_on: frozenset[str] = frozenset()

    def plan(self, snapshot: WorldSnapshot) -> Plan:
        started = time.perf_counter()
        truth = snapshot.truth
        if truth is None:
            stats = SolverStats(
                "fallback",
                wall_s=time.perf_counter() - started,
                message="the oracle needs the truth: run it where the source has it (simulation)",
            )
            return Plan(snapshot.t_s, self.name, self.version, (), stats)
        if not truth:
            stats = SolverStats(
                "optimal", wall_s=time.perf_counter() - started, message="no objects"
            )
            return Plan(snapshot.t_s, self.name, self.version, (), stats)
        fov = snapshot.sensor.fov_radius_m
        by_id = {t.target_id: t for t in snapshot.tracks}
        t_max = self.params.t_last_max_s
        t_last = np.array(
            [time_last(o, by_id.get(o.target_id), fov, snapshot.area, t_max) for o in truth]
        )
        uav_plans, stages, terms = (
            [],
            [],
            [("t_last." + str(o.target_id), float(t)) for o, t in zip(truth, t_last, strict=True)],
        )
        sequences = self._sequences(snapshot, truth, t_last)
        for uav, result in zip(snapshot.uavs, sequences, strict=True):
            ids = [truth[i].target_id for i in result.order]
            waypoints = tuple(
                Waypoint(float(x), float(y), 0.0, tid)
                for (x, y), tid in zip(result.points_m, ids, strict=True)
            )
            if not waypoints:  # a UAV of a team left without an object holds its place
                waypoints = (Waypoint(uav.x_m, uav.y_m, self.params.dt_sim_s),)
            path = ((uav.x_m, uav.y_m), *((float(x), float(y)) for x, y in result.points_m))
            uav_plans.append(UavPlan(uav.uav_id, waypoints, path, tuple(ids)))
            stages.append(
                PlanStage(
                    "permutations",
                    path,
                    tuple(ids),
                    SolverStats(
                        "optimal" if result.exact else "heuristic",
                        objective=result.cost_a,
                        wall_s=time.perf_counter() - started,
                        iterations=result.evaluated,
                        message=(
                            f"A {result.cost_a:.4g} s^2, B {result.cost_b_m:.0f} m; "
                            + (
                                "every order"
                                if result.exact
                                else f"beam search, width {self.params.beam_width}"
                            )
                        ),
                    ),
                )
            )
            terms += [(f"t_visit.{i}", float(t)) for i, t in zip(ids, result.times_s, strict=True)]
            terms += [("A_s2", result.cost_a), ("B_m", result.cost_b_m)]
        result = _total(sequences)
        stats = SolverStats(
            "optimal" if result.exact else "heuristic",
            objective=result.cost_a,
            wall_s=time.perf_counter() - started,
            iterations=result.evaluated,
        )
        return Plan(
            snapshot.t_s,
            self.name,
            self.version,
            tuple(uav_plans),
            stats,
            tuple(stages),
            tuple(terms),
        )

    def _sequences(
        self,
        snapshot: WorldSnapshot,
        truth: tuple[TargetTruth, ...],
        t_last: np.ndarray,
    ) -> list[VisitSequence]:
        """One sequence per UAV of the snapshot (several: :mod:`planners.baselines.oracle_team`)."""
        from planners.baselines.oracle_team import best_team

        s0 = np.array([[o.x_m, o.y_m] for o in truth])
        v = np.array([[o.vx_mps, o.vy_mps] for o in truth])
        speed = snapshot.uavs[0].speed_mps or snapshot.platform.speed_mps
        return best_team(
            np.array([u.position for u in snapshot.uavs]).reshape(-1, 2),
            s0,
            v,
            t_last,
            speed,
            snapshot.area,
            self.params.eta_m,
            self.params.exact_max,
            self.params.beam_width,
        )


def _total(sequences: list[VisitSequence]) -> VisitSequence:
    """The team's figures in one sequence: the only one for one UAV, else the sums."""
    if len(sequences) == 1:
        return sequences[0]
    return VisitSequence(
        (),
        np.zeros(0),
        np.zeros((0, 2)),
        float(sum(s.cost_a for s in sequences)),
        float(sum(s.cost_b_m for s in sequences)),
        all(s.exact for s in sequences),
        int(sum(s.evaluated for s in sequences)),
    )
