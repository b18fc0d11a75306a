"""The cycle traversal of 5.6.3: which node to fly to first, and in which direction.

A traversal starts at one node of the mPCTSP cycle and follows it in one direction; the cycle of
n_cycle nodes has 2 n_cycle of them. Each is timed by the intercept recursion (5.27)
(:mod:`planners.sat.intercept`): the UAV flies straight at speed U from its position to each element
in turn, meeting a moving object node where its estimate will be (t_0 = 0, p_0 the UAV position).
The traversal is chosen lexicographically (docs/thesis-notes.md: minimise c1, among ties c2, among
ties c3):

    c1 = max(0, |dpsi_1| - pi/2)^2                                             (5.26a)
    c2 = max(0, |dpsi_2| - pi/2)^2                                             (5.26b)
    c3 = sum_i (t_ideal(i) - t_k)^2,  node(k) = object i                        (5.26c)

dpsi_1, dpsi_2: the UAV's heading minus the bearing from the UAV to the first and to the
second element (their meeting points), wrapped to [-pi, pi). The printed (5.26a-b) square
inside the max, max(0, (|dpsi| - pi/2)^2), which is always the square; the max only makes sense
outside it: no cost while the element is within 90 degrees of the heading. Ties are equal
values up to a relative 1e-9.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from planners.sat.intercept import intercept, intercept_batch
from sat_replay.angles import wrap_pi
from sat_replay.types import Area

TIE_REL = 1e-9


@dataclass(frozen=True, eq=False)
class MovingNode:
    """A node for the traversal: its position ``s0_m`` (2,) at the planning time, its velocity
    ``v_mps`` (2,) (0 for a cell), and t_ideal in seconds (nan for a cell)."""

    key: tuple[str, int]
    s0_m: np.ndarray
    v_mps: np.ndarray
    t_ideal_s: float = math.nan

    @property
    def is_object(self) -> bool:
        return not math.isnan(self.t_ideal_s)


@dataclass(frozen=True, eq=False)
class Traversal:
    """One timed traversal: ``order`` indices into the cycle's nodes in visiting order, the
    visit times ``times_s`` (s from now), the meeting points ``points_m`` (n, 2) and the costs
    (c1, c2, c3) of (5.26)."""

    order: tuple[int, ...]
    times_s: np.ndarray
    points_m: np.ndarray
    costs: tuple[float, float, float]
    start: int
    forward: bool


def time_sequence(
    uav_xy_m: np.ndarray,
    nodes: Sequence[MovingNode],
    speed_mps: float,
    area: Area | None = None,
    eta_m: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Visit times (s) and meeting points (m) of ``nodes`` flown in order from ``uav_xy_m``
    by the intercept recursion (5.27)."""
    p = np.asarray(uav_xy_m, dtype=float)
    t = 0.0  # (5.27c) t_0 = 0, p_0 = UAV position
    times = np.empty(len(nodes))
    points = np.empty((len(nodes), 2))
    for k, node in enumerate(nodes):
        if node.is_object:
            hit = intercept(p, t, node.s0_m, node.v_mps, speed_mps, area, eta_m)
            tau, p = hit.tau_s, hit.point_m
        else:  # a cell node does not move: straight flight
            tau = float(np.hypot(*(node.s0_m - p))) / speed_mps
            p = node.s0_m
        t += tau
        times[k] = t
        points[k] = p
    return times, points


def traversal_costs(
    uav_pose: tuple[float, float, float],
    nodes: Sequence[MovingNode],
    times_s: np.ndarray,
    points_m: np.ndarray,
) -> tuple[float, float, float]:
    """(c1, c2, c3) of (5.26) for one timed traversal."""
    x, y, psi = uav_pose
    costs = []
    for k in (0, 1):
        if k >= len(nodes):
            costs.append(0.0)
            continue
        bearing = math.atan2(points_m[k, 1] - y, points_m[k, 0] - x)
        dpsi = wrap_pi(psi - bearing)
        costs.append(max(0.0, abs(dpsi) - math.pi / 2.0) ** 2)  # (5.26a), (5.26b)
    c3 = sum(
        (node.t_ideal_s - float(t)) ** 2  # (5.26c)
        for node, t in zip(nodes, times_s, strict=True)
        if node.is_object
    )
    return costs[0], costs[1], float(c3)


def time_sequences(
    uav_xy_m: np.ndarray,
    nodes: Sequence[MovingNode],
    orders: np.ndarray,
    speed_mps: float,
    area: Area | None = None,
    eta_m: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`time_sequence` for many visiting orders at once: ``orders`` (r, L) indices into
    ``nodes`` -> times (r, L) and meeting points (r, L, 2)."""
    orders = np.asarray(orders, dtype=np.int64)
    r, L = orders.shape
    s0 = np.array([nd.s0_m for nd in nodes], dtype=float).reshape(-1, 2)
    v = np.array([nd.v_mps for nd in nodes], dtype=float).reshape(-1, 2)
    moving = np.array([nd.is_object for nd in nodes], dtype=bool)
    p = np.broadcast_to(np.asarray(uav_xy_m, dtype=float), (r, 2)).copy()
    t = np.zeros(r)  # (5.27c)
    times = np.empty((r, L))
    points = np.empty((r, L, 2))
    for k in range(L):
        idx = orders[:, k]
        target = s0[idx].copy()
        tau = np.hypot(*(target - p).T) / speed_mps  # a cell node: straight flight
        obj = moving[idx]
        if obj.any():  # (5.27a-b) for object nodes
            tau_o, point_o = intercept_batch(
                p[obj], t[obj], s0[idx[obj]], v[idx[obj]], speed_mps, area, eta_m
            )
            tau[obj] = tau_o
            target[obj] = point_o
        t = t + tau
        p = target
        times[:, k] = t
        points[:, k] = p
    return times, points


def all_traversals(
    uav_pose: tuple[float, float, float],
    cycle: Sequence[MovingNode],
    speed_mps: float,
    area: Area | None = None,
    eta_m: float = 0.0,
) -> list[Traversal]:
    """Every one of the 2 n_cycle traversals of ``cycle``, timed, with its costs."""
    n = len(cycle)
    xy = np.array(uav_pose[:2])
    starts = np.repeat(np.arange(n), 2)
    forward = np.tile([True, False], n)
    steps = np.where(forward, 1, -1)
    orders = (starts[:, None] + steps[:, None] * np.arange(n)[None, :]) % n
    times, points = time_sequences(xy, cycle, orders, speed_mps, area, eta_m)
    out = []
    for j in range(orders.shape[0]):
        nodes = [cycle[i] for i in orders[j]]
        costs = traversal_costs(uav_pose, nodes, times[j], points[j])
        out.append(
            Traversal(
                tuple(int(i) for i in orders[j]),
                times[j],
                points[j],
                costs,
                int(starts[j]),
                bool(forward[j]),
            )
        )
    return out


def _lexicographic_best(candidates: list[Traversal]) -> Traversal:
    pool = candidates
    for layer in range(3):  # (5.26a), then (5.26b), then (5.26c)
        best = min(t.costs[layer] for t in pool)
        tol = TIE_REL * max(1.0, abs(best))
        pool = [t for t in pool if t.costs[layer] <= best + tol]
    return pool[0]


def best_traversal(
    uav_pose: tuple[float, float, float],
    cycle: Sequence[MovingNode],
    speed_mps: float,
    area: Area | None = None,
    eta_m: float = 0.0,
) -> Traversal:
    """The traversal of ``cycle`` chosen by (5.26), lexicographically (module docstring)."""
    if not cycle:
        raise ValueError("a traversal needs at least one node")
    return _lexicographic_best(all_traversals(uav_pose, cycle, speed_mps, area, eta_m))


def path_traversal(
    uav_pose: tuple[float, float, float],
    path: Sequence[MovingNode],
    speed_mps: float,
    area: Area | None = None,
    eta_m: float = 0.0,
) -> Traversal:
    """The single traversal of a path from the UAV (one object or none: 5.6.2 skips the
    traversal optimisation), timed by (5.27)."""
    times, points = time_sequence(np.array(uav_pose[:2]), path, speed_mps, area, eta_m)
    costs = traversal_costs(uav_pose, path, times, points)
    return Traversal(tuple(range(len(path))), times, points, costs, 0, True)
