"""Blossom (2-matching) inequalities for the TSP LP: a heuristic separation on the support graph.

Used by :mod:`planners.routing.tsp.branch_cut` after the subtour constraints (3.13e) hold; the
thesis's formulation does not need them, they only tighten the LP so the search is smaller.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from planners.routing.subtours import SupportGraph


@dataclass(frozen=True)
class Blossom:
    """A violated 2-matching (blossom) inequality x(E(H)) + x(F) ≤ |H| + (|F| − 1)/2 for an odd
    set F ⊆ δ(H) of at least three edges: ``handle`` H (sorted nodes), ``teeth`` F (|F|, 2).

    It is valid for every tour: half the sum of the degree equations over H plus x_e ≤ 1 on F
    gives x(E(H)) + x(F) + x(δ(H)∖F)/2 ≤ |H| + |F|/2, and rounding down (Chvátal–Gomory) drops
    the fractional part; F need not be disjoint for that.
    """

    handle: np.ndarray
    teeth: np.ndarray
    violation: float

    @property
    def rhs(self) -> float:
        return float(self.handle.size + (self.teeth.shape[0] - 1) // 2)


def separate_blossoms(graph: SupportGraph, tol: float = 1e-6, eps: float = 1e-6) -> list[Blossom]:
    """Heuristic blossom separation for the TSP (every x_i = 1).

    Candidate handles: the connected components and the blocks (2-connected pieces) of the graph
    of fractional edges (eps < y_e < 1 − eps), each also grown as in Padberg and Hong (1980): two
    1-edges that leave H and meet outside pull their common end into H. For each handle the most
    violated blossom is exact: with x(E(H)) = |H| − x(δ(H))/2 the violation is
    (1 − Σ_{e∈F} (1 − y_e) − Σ_{e∈δ(H)∖F} y_e)/2, so F takes the crossing edges with y_e > 1/2
    and, if that count is even, the edge nearest 1/2 changes side. Kept when |F| ≥ 3 and the
    violation exceeds ``tol``.

    References: M. W. Padberg and S. Hong, Math. Prog. Study 12 (1980); M. Grötschel and
    O. Holland, Math. Prog. 51 (1991).
    """
    n = graph.n_nodes
    values = graph.edge_values
    fractional = graph.edges[(values > eps) & (values < 1.0 - eps)]
    ones = graph.edges[values >= 1.0 - eps]
    if fractional.shape[0] == 0:
        return []
    adjacency = coo_matrix(
        (np.ones(fractional.shape[0]), (fractional[:, 0], fractional[:, 1])), shape=(n, n)
    )
    n_comp, labels = connected_components(adjacency, directed=False)
    pieces = [labels == c for c in range(n_comp)]
    for block in _blocks(n, fractional):
        mask = np.zeros(n, dtype=bool)
        mask[block] = True
        pieces.append(mask)
    candidates: dict[bytes, np.ndarray] = {}
    for piece in pieces:
        if piece.sum() < 3:
            continue
        candidates.setdefault(np.flatnonzero(piece).tobytes(), piece)
        grown = piece.copy()
        if _grow_handle(grown, ones):
            candidates.setdefault(np.flatnonzero(grown).tobytes(), grown)
    found = [b for b in (_best_blossom(graph, h, tol) for h in candidates.values()) if b]
    return sorted(found, key=lambda b: -b.violation)


def _best_blossom(graph: SupportGraph, handle: np.ndarray, tol: float) -> Blossom | None:
    """The most violated blossom with this handle, if violated by more than ``tol``."""
    if handle.sum() < 3 or handle.sum() > graph.n_nodes - 3:
        return None
    crossing = np.flatnonzero(handle[graph.edges[:, 0]] != handle[graph.edges[:, 1]])
    if crossing.size < 3:
        return None
    y = graph.edge_values[crossing]
    teeth = y > 0.5
    cost = float(np.where(teeth, 1.0 - y, y).sum())
    if teeth.sum() % 2 == 0:
        k = int(np.argmin(np.abs(2.0 * y - 1.0)))
        teeth[k] = not teeth[k]
        cost += abs(2.0 * float(y[k]) - 1.0)
    violation = 0.5 * (1.0 - cost)
    if teeth.sum() < 3 or violation <= tol:
        return None
    return Blossom(np.flatnonzero(handle), graph.edges[crossing[teeth]], violation)


def _grow_handle(handle: np.ndarray, ones: np.ndarray) -> bool:
    """Padberg–Hong growth in place: while two 1-edges leaving the handle share their outer
    end, pull it in. Returns whether the handle grew."""
    grew = False
    for _ in range(handle.size):
        crossing = ones[handle[ones[:, 0]] != handle[ones[:, 1]]]
        outside = np.where(handle[crossing[:, 0]], crossing[:, 1], crossing[:, 0])
        ends, counts = np.unique(outside, return_counts=True)
        if not np.any(counts > 1):
            return grew
        handle[ends[counts > 1]] = True
        grew = True
    return grew


def _blocks(n: int, edges: np.ndarray) -> list[list[int]]:
    """Node sets of the biconnected components (Tarjan, iterative) of a simple graph."""
    adjacency: list[list[tuple[int, int]]] = [[] for _ in range(n)]
    for k, (i, j) in enumerate(edges.tolist()):
        adjacency[i].append((j, k))
        adjacency[j].append((i, k))
    disc = [-1] * n
    low = [0] * n
    clock = 0
    edge_stack: list[int] = []
    out: list[list[int]] = []
    for s in range(n):
        if disc[s] >= 0 or not adjacency[s]:
            continue
        disc[s] = low[s] = clock
        clock += 1
        stack = [(s, -1, iter(adjacency[s]))]
        while stack:
            v, parent_edge, it = stack[-1]
            descended = False
            for w, k in it:
                if k == parent_edge:
                    continue
                if disc[w] < 0:
                    edge_stack.append(k)
                    disc[w] = low[w] = clock
                    clock += 1
                    stack.append((w, k, iter(adjacency[w])))
                    descended = True
                    break
                if disc[w] < disc[v]:
                    edge_stack.append(k)
                    low[v] = min(low[v], disc[w])
            if descended:
                continue
            stack.pop()
            if stack:
                u = stack[-1][0]
                low[u] = min(low[u], low[v])
                if low[v] >= disc[u]:  # u separates v's subtree: pop one block
                    block: set[int] = set()
                    while True:
                        k = edge_stack.pop()
                        block.update(edges[k].tolist())
                        if k == parent_edge:
                            break
                    out.append(sorted(block))
    return out
