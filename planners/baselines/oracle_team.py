"""The perfect-information case (5.7.3) for several UAVs: which UAV visits which objects, and in
which order.

Not in the thesis (one UAV). The criterion of (5.36) is kept over the whole team: every object
is visited by exactly one UAV, each UAV's visits are timed by the intercept (5.27) from its own
position, and the team minimises lexicographically

    A) sum over all objects of (t_last(i) - t_visit(i))^2,  then  B) the total distance flown.

Exact for up to ``TEAM_EXACT_MAX`` objects: for every UAV and every subset of the objects the
best visiting order of that subset (:func:`planners.baselines.oracle.best_sequence`, itself
exact up to its ``exact_max``), then the best split of the objects among the UAVs by dynamic
programming over subsets (3^n pairs per UAV). Beyond, each object goes to the UAV that meets it
first and each UAV orders its own (a heuristic, reported as such). A UAV may be left without
an object; one UAV is exactly the single-UAV case.
"""

from __future__ import annotations

import numpy as np

from planners.baselines.oracle import TIE_REL, VisitSequence, best_sequence
from planners.sat.intercept import intercept_batch
from sat_replay.types import Area

TEAM_EXACT_MAX = 8
"""Up to this many objects the split among the UAVs is exact."""

EMPTY = VisitSequence((), np.zeros(0), np.zeros((0, 2)), 0.0, 0.0, True, 0)


def _better(a: tuple[float, float], b: tuple[float, float]) -> bool:
    """(A, B) lexicographically smaller, A's ties to a relative TIE_REL."""
    tol = TIE_REL * max(1.0, abs(b[0]))
    return a[0] < b[0] - tol or (a[0] <= b[0] + tol and a[1] < b[1])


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
    full = (1 << n) - 1
    members = [[i for i in range(n) if mask >> i & 1] for mask in range(full + 1)]
    best = [[order(u, members[mask]) for mask in range(full + 1)] for u in range(m)]
    # cost[mask]: the best (A, B) covering exactly ``mask`` with the UAVs so far
    cost = [(s.cost_a, s.cost_b_m) for s in best[0]]
    choice = [[mask] for mask in range(full + 1)]
    for u in range(1, m):
        new_cost, new_choice = list(cost), [[*c, 0] for c in choice]
        for mask in range(full + 1):
            sub = mask
            while sub:
                rest = mask ^ sub
                cand = (cost[rest][0] + best[u][sub].cost_a, cost[rest][1] + best[u][sub].cost_b_m)
                if _better(cand, new_cost[mask]):
                    new_cost[mask], new_choice[mask] = cand, [*choice[rest], sub]
                sub = (sub - 1) & mask
        cost, choice = new_cost, new_choice
    return [best[u][sub] for u, sub in enumerate(choice[full])]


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
