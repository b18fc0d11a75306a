"""Which UAV visits which object nodes, in which order: the ``sat`` 2 planner's cycle traversal.

The thesis's mPCTSP (5.24) returns a cycle and its cycle traversal (5.6.3) picks where to enter
it and which way round, so that the UAV meets each object close to its t_ideal (5.26c). The
``sat`` 2 planner routes paths from the UAVs instead, one per UAV, so it fixes the visiting
order first: every split of the due objects among the UAVs and every order of each share is
timed by the intercept (5.27) of straight flights from the UAV, and the choice is
lexicographic:

    A) sum_i max(0, t_visit(i) - t_ideal(i))^2      (lateness; 0 when every deadline holds)
    B) sum over the UAVs of the time of their last visit

Early arrival is not penalised, unlike (5.26c): the time a UAV would arrive early is what the
mPCTSP then spends on search cells before each object (its caps are the deadlines U t_ideal).
Exact by enumeration up to ``exact_max`` objects per UAV (each share) and
:func:`planners.sat.split.best_split` over the UAVs; beyond, a beam over the partial orders
(partial A and B are lower bounds of the final ones).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planners.sat.intercept import intercept_batch
from planners.sat.split import best_split
from sat_replay.types import Area


@dataclass(frozen=True, eq=False)
class ObjectSequence:
    """``order`` indices into the objects, visit ``times_s`` and meeting ``points_m`` (r, 2)
    of the straight flights, ``lateness_s2`` (A) and ``finish_s`` (B)."""

    order: tuple[int, ...]
    times_s: np.ndarray
    points_m: np.ndarray
    lateness_s2: float
    finish_s: float
    exact: bool = True

    @property
    def cost(self) -> tuple[float, float]:
        return (self.lateness_s2, self.finish_s)


NONE = ObjectSequence((), np.zeros(0), np.zeros((0, 2)), 0.0, 0.0)


def best_order(
    uav_xy_m: np.ndarray,
    s0_m: np.ndarray,
    v_mps: np.ndarray,
    deadline_s: np.ndarray,
    speed_mps: float,
    area: Area | None = None,
    eta_m: float = 0.0,
    exact_max: int = 7,
    beam_width: int = 5000,
) -> ObjectSequence:
    """The order of (A, B) (module docstring) for one UAV and objects moving as s0 + v t."""
    s0 = np.asarray(s0_m, dtype=float).reshape(-1, 2)
    v = np.asarray(v_mps, dtype=float).reshape(-1, 2)
    due = np.asarray(deadline_s, dtype=float).reshape(-1)
    n = s0.shape[0]
    if n == 0:
        return NONE
    exact = n <= exact_max
    width = math.factorial(n) if exact else int(beam_width)
    orders = np.zeros((1, 0), dtype=np.int64)
    p = np.asarray(uav_xy_m, dtype=float).reshape(1, 2)
    t, a = np.zeros(1), np.zeros(1)
    times, points = np.zeros((1, 0)), np.zeros((1, 0, 2))
    for _ in range(n):
        visited = np.zeros((orders.shape[0], n), dtype=bool)
        if orders.shape[1]:
            np.put_along_axis(visited, orders, True, axis=1)
        row, nxt = np.nonzero(~visited)
        tau, meet = intercept_batch(p[row], t[row], s0[nxt], v[nxt], speed_mps, area, eta_m)
        t_new = t[row] + tau  # (5.27)
        a_new = a[row] + np.maximum(0.0, t_new - due[nxt]) ** 2
        keep = np.lexsort((t_new, a_new))[:width]
        row, nxt = row[keep], nxt[keep]
        orders = np.concatenate([orders[row], nxt[:, None]], axis=1)
        times = np.concatenate([times[row], t_new[keep][:, None]], axis=1)
        points = np.concatenate([points[row], meet[keep][:, None, :]], axis=1)
        p, t, a = meet[keep], t_new[keep], a_new[keep]
    j = int(np.lexsort((t, a))[0])
    return ObjectSequence(
        tuple(int(i) for i in orders[j]), times[j], points[j], float(a[j]), float(t[j]), exact
    )


def best_sequences(
    uavs_xy_m: np.ndarray,
    s0_m: np.ndarray,
    v_mps: np.ndarray,
    deadline_s: np.ndarray,
    speed_mps: float,
    area: Area | None = None,
    eta_m: float = 0.0,
    split_max: int = 8,
) -> list[ObjectSequence]:
    """One sequence per UAV (indices into the objects), by the module's criterion; beyond
    ``split_max`` objects each goes to the UAV that meets it first."""
    uavs = np.asarray(uavs_xy_m, dtype=float).reshape(-1, 2)
    s0 = np.asarray(s0_m, dtype=float).reshape(-1, 2)
    v = np.asarray(v_mps, dtype=float).reshape(-1, 2)
    due = np.asarray(deadline_s, dtype=float).reshape(-1)
    m, n = uavs.shape[0], s0.shape[0]

    def order(u: int, members: list[int]) -> ObjectSequence:
        if not members:
            return NONE
        idx = np.array(members)
        seq = best_order(uavs[u], s0[idx], v[idx], due[idx], speed_mps, area, eta_m)
        return ObjectSequence(
            tuple(members[i] for i in seq.order),
            seq.times_s,
            seq.points_m,
            seq.lateness_s2,
            seq.finish_s,
            seq.exact,
        )

    if m == 1:
        return [order(0, list(range(n)))]
    if n > split_max:
        rows, objs = np.repeat(np.arange(m), n), np.tile(np.arange(n), m)
        tau, _ = intercept_batch(
            uavs[rows], np.zeros(rows.size), s0[objs], v[objs], speed_mps, area, eta_m
        )
        owner = np.argmin(tau.reshape(m, n), axis=0)
        return [order(u, [int(i) for i in np.flatnonzero(owner == u)]) for u in range(m)]
    return best_split(m, n, order, lambda s: s.cost)
