"""The integer (MTZ) TSP formulation (3.13a)–(3.13d), directed, solved as one MILP.

    min Σ_i Σ_j y(i, j) d(i, j)                                   (3.13a)
    Σ_i y(i, j) = 1  for all j                                    (3.13b)
    Σ_j y(i, j) = 1  for all i                                    (3.13c)
    t(j) − (t(i) + 1) ≥ −N (1 − y(i, j))  for all i ≠ j, i ≠ 1     (3.13d)
    y(i, j) ∈ {0, 1}, t(i) ∈ Z, 1 ≤ t(i) ≤ N                      ((3.16) bounds every t(i))

As printed, (3.13d) exempts arcs *leaving* city 1 (node 0 here), where the textbook MTZ exempts
arcs *entering* it; both forbid every cycle that avoids city 1, and both admit a tour (set
t(a_k) = k along 0 → a_1 → … → a_{N−1} → 0 and t(0) = N), so the printed form is kept. The order
variables stay integer as in the thesis (continuous t would give the same optimum).
"""

from __future__ import annotations

import numpy as np
import pulp


def build_mtz_problem(d: np.ndarray) -> tuple[pulp.LpProblem, list[pulp.LpVariable], np.ndarray]:
    """The PuLP model; returns (problem, variables [y arcs..., t nodes...], arcs (n(n−1), 2))."""
    n = d.shape[0]
    ii, jj = np.nonzero(~np.eye(n, dtype=bool))
    prob = pulp.LpProblem("tsp_mtz", pulp.LpMinimize)
    y = [prob.add_variable(f"y_{i}_{j}", 0, 1, pulp.LpBinary) for i, j in zip(ii, jj, strict=True)]
    t = [prob.add_variable(f"t_{i}", 1, n, pulp.LpInteger) for i in range(n)]
    prob += pulp.LpAffineExpression(
        zip(y, d[ii, jj].astype(float).tolist(), strict=True)
    )  # (3.13a)
    into: list[list[pulp.LpVariable]] = [[] for _ in range(n)]
    out_of: list[list[pulp.LpVariable]] = [[] for _ in range(n)]
    for k, (i, j) in enumerate(zip(ii.tolist(), jj.tolist(), strict=True)):
        out_of[i].append(y[k])
        into[j].append(y[k])
    for j in range(n):
        prob += pulp.LpAffineExpression([(v, 1.0) for v in into[j]]) == 1, f"enter_{j}"  # (3.13b)
    for i in range(n):
        prob += pulp.LpAffineExpression([(v, 1.0) for v in out_of[i]]) == 1, f"leave_{i}"  # (3.13c)
    for k, (i, j) in enumerate(zip(ii.tolist(), jj.tolist(), strict=True)):
        if i == 0:
            continue
        # (3.13d): t(j) − t(i) − N·y(i, j) ≥ 1 − N
        expr = pulp.LpAffineExpression([(t[j], 1.0), (t[i], -1.0), (y[k], -float(n))])
        prob += expr >= 1 - n, f"mtz_{i}_{j}"
    return prob, y + t, np.stack([ii, jj], axis=1)


def mtz_start(tour: np.ndarray, arcs: np.ndarray) -> np.ndarray:
    """The column values [y..., t...] of a tour that starts at node 0."""
    n = tour.size
    arc_index = np.full((n, n), -1, dtype=np.int64)
    arc_index[arcs[:, 0], arcs[:, 1]] = np.arange(arcs.shape[0])
    y = np.zeros(arcs.shape[0])
    y[arc_index[tour, np.roll(tour, -1)]] = 1.0
    t = np.empty(n)
    t[tour[1:]] = np.arange(1, n)
    t[tour[0]] = n
    return np.concatenate([y, t])


def mtz_tour(x: np.ndarray, arcs: np.ndarray, n: int) -> np.ndarray | None:
    """Follow the chosen arcs from node 0; None if they do not form one tour."""
    chosen = arcs[x[: arcs.shape[0]] > 0.5]
    succ = np.full(n, -1, dtype=np.int64)
    succ[chosen[:, 0]] = chosen[:, 1]
    tour = [0]
    while len(tour) <= n:
        nxt = int(succ[tour[-1]])
        if nxt == 0 or nxt < 0:
            break
        tour.append(nxt)
    if len(tour) != n or len(set(tour)) != n:
        return None
    return np.array(tour, dtype=np.int64)
