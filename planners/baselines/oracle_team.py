"""The perfect-information case (5.7.3) for several UAVs: which UAV visits which objects, and in
which order.

Not in the thesis (one UAV). The criterion of (5.36) is kept over the whole team: every object
is visited by exactly one UAV, each UAV's visits are timed by the intercept (5.27) from its own
position, and the team minimises lexicographically

    A) sum over all objects of (t_last(i) - t_visit(i))^2,  then  B) the total distance flown.

Exact for up to ``TEAM_EXACT_MAX`` objects: for every UAV and every subset of the objects the
best visiting order of that subset (:func:`planners.baselines.oracle.best_sequence`, itself
exact up to its ``exact_max``), then the best split of the objects among the UAVs
(:func:`planners.sat.split.best_split`). Beyond, each object goes to the UAV that meets it
first and each UAV orders its own (a heuristic, reported as such). A UAV may be left without
an object; one UAV is exactly the single-UAV case.
"""

from __future__ import annotations

import numpy as np

from planners.baselines.oracle import VisitSequence, best_sequence
from planners.sat.intercept import intercept_batch
from planners.sat.split import best_split
from sat_replay.types import Area

TEAM_EXACT_MAX = 8
"""Up to this many objects the split among the UAVs is exact."""

EMPTY = VisitSequence((), np.zeros(0), np.zeros((0, 2)), 0.0, 0.0, True, 0)


def _on_subset(seq: VisitSequence, members: list[int]) -> VisitSequence:
    """``seq`` (found on the objects ``members``) with its order in the full objects' indices."""
    return VisitSequence(
        tuple(members[i] for i in seq.order),
        seq.times_s,
        seq.points_m,
        seq.cost_a,
        seq.cost_b_m,
        seq.exact,
        seq.evaluated,
    )


def best_team(
    uavs_xy_m: np.ndarray,
    s0_m: np.ndarray,
    v_mps: np.ndarray,
    t_last_s: np.ndarray,
    speed_mps: float,
    area: Area | None = None,
    eta_m: float = 0.0,
    exact_max: int = 8,
    beam_width: int = 5000,
) -> list[VisitSequence]:
    """One visiting sequence per UAV (indices into the objects) by the module's criterion."""
    uavs = np.asarray(uavs_xy_m, dtype=float).reshape(-1, 2)
    s0 = np.asarray(s0_m, dtype=float).reshape(-1, 2)
    v = np.asarray(v_mps, dtype=float).reshape(-1, 2)
    t_last = np.asarray(t_last_s, dtype=float).reshape(-1)
    n, m = s0.shape[0], uavs.shape[0]

    def order(u: int, members: list[int]) -> VisitSequence:
        if not members:
            return EMPTY
        idx = np.array(members)
        seq = best_sequence(
            uavs[u], s0[idx], v[idx], t_last[idx], speed_mps, area, eta_m, exact_max, beam_width
        )
        return _on_subset(seq, members)

    if m == 1:
        return [order(0, list(range(n)))]
    if n > TEAM_EXACT_MAX:
        return _nearest_split(uavs, s0, v, speed_mps, area, eta_m, order)
    return best_split(m, n, order, lambda s: (s.cost_a, s.cost_b_m))


def _nearest_split(uavs, s0, v, speed_mps, area, eta_m, order) -> list[VisitSequence]:
    """Each object to the UAV that meets it first, then each UAV's own best order."""
    m, n = uavs.shape[0], s0.shape[0]
    rows = np.repeat(np.arange(m), n)
    objs = np.tile(np.arange(n), m)
    tau, _ = intercept_batch(
        uavs[rows], np.zeros(rows.size), s0[objs], v[objs], speed_mps, area, eta_m
    )
    owner = np.argmin(tau.reshape(m, n), axis=0)
    out = []
    for u in range(m):
        seq = order(u, [int(i) for i in np.flatnonzero(owner == u)])
        out.append(
            VisitSequence(
                seq.order, seq.times_s, seq.points_m, seq.cost_a, seq.cost_b_m, False, seq.evaluated
            )
        )
    return out
