"""The target visitation MILP of 3.5: which UAV visits which iceberg, in which order.

Nodes 0..n_uav-1 are the UAVs, then the icebergs. Binary y(i, j) for every arc i -> j into an
iceberg (arcs into a UAV node are not allowed: paths are open and start at their UAV; (3.18) in
docs/thesis-notes.md), integer t(i) the position of node i in its UAV's sequence.

    (3.14)  sum_i y(i, j) <= 1,  sum_j y(i, j) <= 1
    (3.15)  sum_ij y(i, j) = N - n_uav
    (3.16)  1 <= t(i) <= N            for every node (not only the UAVs: thesis-notes)
    (3.17)  t(i) = 1                  for the UAVs
    (3.18)  t(j) >= t(i) + 1 - N (1 - y(i, j))   for all i != j   (MTZ)
    (3.19)  min -(1 - tau) F1 + tau F2,  F1 = sum_i sigma(i) (N - t(i)),  F2 = mu sum y d
    (3.20)  mu = F1_max / F2_avg

with d the Dubins distance (free final heading) from a UAV to an iceberg and Euclidean between
icebergs (3.5.4), sigma = tr(P_pos) (3.11), and sigma = 0 for the UAVs.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import pulp

from planners.geometry.dubins import dubins_distances_to_points
from planners.lp.pulp_solver import milp_solver
from sat_replay.errors import SatReplayError


@dataclass(frozen=True)
class VisitationProblem:
    uav_poses: np.ndarray  # (n_uav, 3): x, y, heading
    iceberg_xy: np.ndarray  # (n_ice, 2)
    sigma: np.ndarray  # (n_ice,) position uncertainty tr(P_pos) (3.11)
    turn_radius_m: float
    tau: float = 0.5

    @property
    def n_uav(self) -> int:
        return int(self.uav_poses.shape[0])

    @property
    def n_ice(self) -> int:
        return int(self.iceberg_xy.shape[0])


@dataclass(frozen=True)
class VisitationSolution:
    sequences: tuple[tuple[int, ...], ...]  # iceberg indices per UAV, in visiting order
    objective: float
    f1: float
    f2: float
    mu: float
    status: str
    wall_s: float


def distance_matrix(problem: VisitationProblem) -> np.ndarray:
    """d(i, j) over all N nodes: Dubins (free final heading) UAV -> iceberg, Euclidean between
    icebergs (3.5.4); arcs into UAV nodes are never used and left at 0."""
    n_uav, n = problem.n_uav, problem.n_uav + problem.n_ice
    d = np.zeros((n, n))
    for k in range(n_uav):
        d[k, n_uav:] = dubins_distances_to_points(
            problem.uav_poses[k], problem.iceberg_xy, problem.turn_radius_m
        )
    diff = problem.iceberg_xy[:, None, :] - problem.iceberg_xy[None, :, :]
    d[n_uav:, n_uav:] = np.hypot(diff[..., 0], diff[..., 1])
    return d


def scaling_mu(problem: VisitationProblem, d: np.ndarray) -> float:
    """(3.20): mu = F1_max / F2_avg, with F1_max the unconstrained maximum of F1 (every t = 1)
    and F2_avg = d_avg (N - n_uav), d_avg the mean over the arcs the problem can use."""
    n = problem.n_uav + problem.n_ice
    f1_max = float(np.sum(problem.sigma) * (n - 1))
    arcs = d[:, problem.n_uav :].copy()
    mask = np.ones_like(arcs, dtype=bool)
    mask[problem.n_uav :, :] &= ~np.eye(problem.n_ice, dtype=bool)
    d_avg = float(arcs[mask].mean()) if mask.any() else 0.0
    f2_avg = d_avg * (n - problem.n_uav)
    if f2_avg <= 0 or f1_max <= 0:
        return 1.0  # degenerate: nothing to weigh (all sigma 0 or all distances 0)
    return f1_max / f2_avg


def objective_terms(
    problem: VisitationProblem, d: np.ndarray, mu: float, sequences: tuple[tuple[int, ...], ...]
) -> tuple[float, float, float]:
    """(F, F1, F2) of (3.19) for given sequences (t = position in the sequence, UAV at 1)."""
    n = problem.n_uav + problem.n_ice
    f1 = 0.0
    length = 0.0
    for k, seq in enumerate(sequences):
        prev = k
        for pos, ice in enumerate(seq):
            node = problem.n_uav + ice
            f1 += float(problem.sigma[ice]) * (n - (pos + 2))  # t = 2 for the first iceberg
            length += d[prev, node]
            prev = node
    f2 = mu * length
    return -(1 - problem.tau) * f1 + problem.tau * f2, f1, f2


def solve_visitation(
    problem: VisitationProblem,
    time_limit_s: float | None = 5.0,
    solver: str = "highs",
    formulation: str = "position",
) -> VisitationSolution:
    """Solve (3.19) exactly with PuLP (HiGHS by default, or CBC).

    ``formulation="mtz"`` is the thesis's model (3.14)-(3.18) as printed. Its big-M LP
    relaxation is weak: HiGHS needs seconds for 3 UAVs and 10 icebergs. ``"position"`` (the
    default) states the same problem with arcs indexed by the position of their head in its
    UAV's sequence; t(i) is then a sum of binaries, the LP bound is tight, and the same instance
    solves in well under a second. Both give the same optimum (tests check it against each other
    and against exhaustive search).
    """
    started = time.perf_counter()
    n_uav, n_ice = problem.n_uav, problem.n_ice
    if n_ice == 0:
        return VisitationSolution(
            tuple(() for _ in range(n_uav)), 0.0, 0.0, 0.0, 1.0, "optimal", 0.0
        )
    if formulation not in _FORMULATIONS:
        raise ValueError(f"formulation must be one of {sorted(_FORMULATIONS)}, got {formulation!r}")
    d = distance_matrix(problem)
    mu = scaling_mu(problem, d)
    prob, succ_of = _FORMULATIONS[formulation](problem, d, mu)
    prob.solve(milp_solver(solver, time_limit_s))
    if prob.sol_status not in (pulp.LpSolutionOptimal, pulp.LpSolutionIntegerFeasible):
        raise VisitationInfeasible(f"visitation MILP ended {pulp.LpStatus[prob.status]}")
    status = "optimal" if prob.sol_status == pulp.LpSolutionOptimal else "time_limit"
    succ = succ_of()
    sequences = []
    for k in range(n_uav):
        seq: list[int] = []
        node = succ.get(k)
        while node is not None and len(seq) < n_ice:
            seq.append(node - n_uav)
            node = succ.get(node)
        sequences.append(tuple(seq))
    value, f1v, f2v = objective_terms(problem, d, mu, tuple(sequences))
    return VisitationSolution(
        tuple(sequences), value, f1v, f2v, mu, status, time.perf_counter() - started
    )


def _mtz_model(problem: VisitationProblem, d: np.ndarray, mu: float):
    """(3.14)-(3.19) as printed, with the readings of docs/thesis-notes.md."""
    n_uav, n_ice = problem.n_uav, problem.n_ice
    n = n_uav + n_ice
    tau = problem.tau
    nodes = range(n)
    ices = range(n_uav, n)
    arcs = [(i, j) for i in nodes for j in ices if i != j]
    prob = pulp.LpProblem("target_visitation_mtz", pulp.LpMinimize)
    y = {a: prob.add_variable(f"y_{a[0]}_{a[1]}", cat="Binary") for a in arcs}
    t = {
        i: prob.add_variable(f"t_{i}", lowBound=1, upBound=n, cat="Integer") for i in nodes
    }  # (3.16)
    sigma = np.concatenate([np.zeros(n_uav), problem.sigma])
    f1 = pulp.lpSum(float(sigma[i]) * (n - t[i]) for i in nodes)  # (3.19b)
    f2 = mu * pulp.lpSum(float(d[i, j]) * y[i, j] for (i, j) in arcs)  # (3.19c)
    prob += -(1 - tau) * f1 + tau * f2  # (3.19a)
    for j in ices:
        prob += pulp.lpSum(y[i, j] for i in nodes if i != j) <= 1  # (3.14a)
    for i in nodes:
        prob += pulp.lpSum(y[i, j] for j in ices if j != i) <= 1  # (3.14b)
    prob += pulp.lpSum(y.values()) == n - n_uav  # (3.15)
    for k in range(n_uav):
        prob += t[k] == 1  # (3.17)
    for i, j in arcs:
        prob += t[j] >= t[i] + 1 - n * (1 - y[i, j])  # (3.18)

    def successors() -> dict[int, int]:
        return {i: j for (i, j), var in y.items() if (var.value() or 0.0) > 0.5}

    return prob, successors


def _position_model(problem: VisitationProblem, d: np.ndarray, mu: float):
    """The same problem with z(i, j, p) = 1 when arc i -> j is used and j is at position p of
    its sequence (the UAV at p = 1, so t(j) = sum p z(., j, p)). Positions grow along every arc,
    which excludes subcycles without (3.18); each iceberg has one incoming arc as (3.15) and
    (3.14a) force together; leaving j at p + 1 needs arriving at p, which is (3.14b) and the
    connectivity MTZ gives."""
    n_uav, n_ice = problem.n_uav, problem.n_ice
    n = n_uav + n_ice
    tau = problem.tau
    ices = range(n_uav, n)
    prob = pulp.LpProblem("target_visitation_position", pulp.LpMinimize)
    z: dict[tuple[int, int, int], pulp.LpVariable] = {}
    for j in ices:
        for k in range(n_uav):
            z[k, j, 2] = prob.add_variable(f"z_{k}_{j}_2", cat="Binary")
        for i in ices:
            if i != j:
                for p in range(3, n_ice + 2):
                    z[i, j, p] = prob.add_variable(f"z_{i}_{j}_{p}", cat="Binary")
    into: dict[tuple[int, int], list[pulp.LpVariable]] = {}
    out_of: dict[tuple[int, int], list[pulp.LpVariable]] = {}
    for (i, j, p), var in z.items():
        into.setdefault((j, p), []).append(var)
        out_of.setdefault((i, p), []).append(var)  # leaving i towards position p
    position = {j: pulp.lpSum(p * var for (_, jj, p), var in z.items() if jj == j) for j in ices}
    f1 = pulp.lpSum(float(problem.sigma[j - n_uav]) * (n - position[j]) for j in ices)  # (3.19b)
    f2 = mu * pulp.lpSum(float(d[i, j]) * var for (i, j, _), var in z.items())  # (3.19c)
    prob += -(1 - tau) * f1 + tau * f2  # (3.19a)
    for j in ices:
        prob += pulp.lpSum(var for (_, jj, _), var in z.items() if jj == j) == 1  # (3.14a)+(3.15)
    for k in range(n_uav):
        prob += pulp.lpSum(out_of.get((k, 2), [])) <= 1  # (3.14b) for the UAVs
    for j in ices:
        for p in range(2, n_ice + 1):
            # leave j towards p + 1 only if j is at p ((3.14b) and connectivity)
            prob += pulp.lpSum(out_of.get((j, p + 1), [])) <= pulp.lpSum(into.get((j, p), []))

    def successors() -> dict[int, int]:
        return {i: j for (i, j, _), var in z.items() if (var.value() or 0.0) > 0.5}

    return prob, successors


_FORMULATIONS = {"mtz": _mtz_model, "position": _position_model}


class VisitationInfeasible(SatReplayError, RuntimeError):
    """The visitation MILP has no solution, or its solver gave none (the message says which)."""


def brute_force_visitation(problem: VisitationProblem) -> tuple[float, tuple[tuple[int, ...], ...]]:
    """Exhaustive search over every assignment of icebergs to UAVs and every order (small cases
    only): the independent check of :func:`solve_visitation`."""
    from itertools import permutations, product

    d = distance_matrix(problem)
    mu = scaling_mu(problem, d)
    best: tuple[float, tuple[tuple[int, ...], ...]] = (math.inf, ())
    for owners in product(range(problem.n_uav), repeat=problem.n_ice):
        groups = [[i for i, o in enumerate(owners) if o == k] for k in range(problem.n_uav)]
        for orders in product(*(permutations(g) for g in groups)):
            seqs = tuple(tuple(o) for o in orders)
            value = objective_terms(problem, d, mu, seqs)[0]
            if value < best[0] - 1e-9:
                best = (value, seqs)
    return best
