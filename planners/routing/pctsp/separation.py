"""Exact separation of the generalized subtour elimination constraints on a fractional point.

For the support graph of an LP point (edge values y_e > 0, node values x_i, mandatory nodes 1)
find sets S (root not in S) and key nodes k in S with y(delta(S)) < 2 x_k, the cut form of

    sum_{e in E(S)} y_e <= sum_{i in S \\ {k}} x_i                  (ERRATA.md, GSEC for (5.24))

:func:`planners.routing.subtours.separate_subtour_sets` does the same with one SciPy max-flow
per node; SciPy's fixed cost per call (about 2 ms here) makes that 0.2 s a round for 90 nodes,
too slow to run at every branch-and-cut node. This version is exact too, and faster on the
points the mPCTSP produces:

1. connected components: a component without the root violates its GSEC for its largest-x
   node (cut value 0);
2. shrinking: groups U, V (neither holding the root) are merged when 2 y(U, V) >=
   max(y(delta(U)), y(delta(V))). Then for any set S holding U but not V, S + V has a cut no
   larger (y(delta(S + V)) = y(delta(S)) + y(delta(V)) - 2 y(V, S) <= y(delta(S))) and a key
   no smaller, and likewise with U and V swapped, so a most violated set never separates them.
   Paths of y_e = 1 through x = 1 nodes, the bulk of an mPCTSP point, shrink to single nodes;
3. for every group k (largest key first) a maximum root-k flow (Edmonds-Karp, pure Python on
   the small shrunk graph); if it is below 2 x_k the sink side of the minimum cut (the groups
   not reachable from the root in the residual graph) is a violated set. Groups inside a set
   already found are skipped in the same call (they rarely give another cut, and the caller
   separates again after re-solving), so a call that finds nothing has checked every group:
   an empty answer means no GSEC is violated.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SUPPORT_EPS = 1e-9


@dataclass(frozen=True)
class Gsec:
    """A violated GSEC: ``nodes`` S (sorted, root not in S), ``key`` k in S, ``violation`` =
    2 x_k - y(delta(S)) > 0."""

    nodes: np.ndarray
    key: int
    violation: float


def violated_gsecs(
    n: int,
    edges: np.ndarray,
    y: np.ndarray,
    x: np.ndarray,
    root: int = 0,
    tol: float = 1e-6,
    max_sets: int = 30,
    skip_covered: bool = True,
) -> list[Gsec]:
    """Violated GSECs of the point (``edges`` (m, 2), ``y`` (m,), ``x`` (n,)), most violated
    first, at most ``max_sets``; empty when the point satisfies every GSEC (up to ``tol``).
    ``skip_covered=False`` runs the flow for every group (then the most violated set of the
    min-cut stage is always among the answers)."""
    keep = y > SUPPORT_EPS
    e, w = edges[keep], y[keep]
    found = _components(n, e, x, root, tol)
    if not found:
        found = _min_cuts(n, e, w, x, root, tol, max_sets, skip_covered)
    unique: dict[bytes, Gsec] = {}
    for g in found:
        unique.setdefault(g.nodes.tobytes(), g)
    return sorted(unique.values(), key=lambda g: -g.violation)[:max_sets]


def threshold_gsecs(
    n: int,
    edges: np.ndarray,
    y: np.ndarray,
    x: np.ndarray,
    root: int = 0,
    tol: float = 1e-6,
    thresholds: tuple[float, ...] = (0.0, 0.3, 0.6, 0.99),
    max_sets: int = 30,
) -> list[Gsec]:
    """A cheap heuristic separation: the connected components of the edges with y_e above each
    threshold; a component without the root whose true cut y(delta(C)) is below 2 max_C x_i is
    a violated set. At threshold 0 these are the support's components, so on an integral point
    this is exact: an integral point satisfies every GSEC iff its support is one cycle through
    the root (plus isolated unvisited nodes)."""
    found: list[Gsec] = []
    order = np.argsort(-y, kind="stable")
    for t in thresholds:
        sel = order[y[order] > max(t, SUPPORT_EPS)]
        labels, n_comp = _union_find(n, edges[sel])
        if n_comp == 1:
            continue
        crossing = labels[edges[:, 0]] != labels[edges[:, 1]]
        cut = np.bincount(labels[edges[crossing, 0]], y[crossing], n_comp)
        cut += np.bincount(labels[edges[crossing, 1]], y[crossing], n_comp)
        best_x = np.full(n_comp, -1.0)
        np.maximum.at(best_x, labels, x)
        viol = 2.0 * best_x - cut
        for c in np.flatnonzero(viol > tol).tolist():
            if c == labels[root]:
                continue
            nodes = np.flatnonzero(labels == c)
            key = int(nodes[np.argmax(x[nodes])])
            found.append(Gsec(nodes, key, float(viol[c])))
    unique: dict[bytes, Gsec] = {}
    for g in found:
        unique.setdefault(g.nodes.tobytes(), g)
    return sorted(unique.values(), key=lambda g: -g.violation)[:max_sets]


def _union_find(n: int, edges: np.ndarray) -> tuple[np.ndarray, int]:
    """Component labels 0..c-1 of the graph on n nodes with ``edges`` (k, 2), and c."""
    parent = list(range(n))

    def find(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for i, j in edges.tolist():
        ri, rj = find(i), find(j)
        if ri != rj:
            parent[ri] = rj
    roots = np.array([find(i) for i in range(n)])
    _, labels = np.unique(roots, return_inverse=True)
    return labels, int(labels.max()) + 1


def _components(n: int, e: np.ndarray, x: np.ndarray, root: int, tol: float) -> list[Gsec]:
    labels, n_comp = _union_find(n, e)
    if n_comp == 1:
        return []
    found = []
    for c in range(n_comp):
        if c == labels[root]:
            continue
        nodes = np.flatnonzero(labels == c)
        key = int(nodes[np.argmax(x[nodes])])
        if 2.0 * x[key] > tol:
            found.append(Gsec(nodes, key, 2.0 * float(x[key])))
    return found


def _shrink(
    n: int, e: np.ndarray, w: np.ndarray, x: np.ndarray, root: int
) -> tuple[np.ndarray, int]:
    """Group label of every node after the shrinking of the module docstring, and the count."""
    label = np.arange(n)
    while True:
        k = int(label.max()) + 1
        weights = np.zeros((k, k))
        np.add.at(weights, (label[e[:, 0]], label[e[:, 1]]), w)
        weights = weights + weights.T
        np.fill_diagonal(weights, 0.0)
        cut = weights.sum(axis=1)
        iu, ju = np.nonzero(np.triu(weights, 1))
        ok = 2.0 * weights[iu, ju] >= np.maximum(cut[iu], cut[ju]) - 1e-9
        ok &= (iu != label[root]) & (ju != label[root])
        if not ok.any():
            return label, k
        merged = np.zeros(k, dtype=bool)
        target = np.arange(k)
        for a, b in zip(iu[ok].tolist(), ju[ok].tolist(), strict=True):
            if merged[a] or merged[b]:
                continue
            merged[a] = merged[b] = True
            target[b] = a
        _, label = np.unique(target[label], return_inverse=True)


def _min_cuts(
    n: int,
    e: np.ndarray,
    w: np.ndarray,
    x: np.ndarray,
    root: int,
    tol: float,
    max_sets: int,
    skip_covered: bool = True,
) -> list[Gsec]:
    label, k = _shrink(n, e, w, x, root)
    weights = np.zeros((k, k))
    np.add.at(weights, (label[e[:, 0]], label[e[:, 1]]), w)
    weights = weights + weights.T
    np.fill_diagonal(weights, 0.0)
    key_x = np.full(k, -1.0)
    key_node = np.zeros(k, dtype=np.int64)
    order_nodes = np.argsort(-x, kind="stable")
    for i in order_nodes[::-1].tolist():  # so the largest x of each group wins
        key_x[label[i]] = x[i]
        key_node[label[i]] = i
    cap = weights.tolist()
    adjacency = [np.flatnonzero(weights[a] > 0).tolist() for a in range(k)]
    source = int(label[root])
    found: list[Gsec] = []
    covered = np.zeros(k, dtype=bool)
    for g in np.argsort(-key_x, kind="stable").tolist():
        if g == source or 2.0 * key_x[g] <= tol or covered[g]:
            continue
        flow, reach = _max_flow(cap, adjacency, source, g, 2.0 * key_x[g])
        violation = 2.0 * key_x[g] - flow
        if violation <= tol:
            continue
        sink_groups = np.flatnonzero(~reach)
        if skip_covered:
            covered[sink_groups] = True
        nodes = np.flatnonzero(np.isin(label, sink_groups))
        key = int(nodes[np.argmax(x[nodes])])
        cut = float(weights[np.ix_(reach, ~reach)].sum())
        found.append(Gsec(nodes, key, 2.0 * float(x[key]) - cut))
        if len(found) >= max_sets:
            break
    return found


def _max_flow(
    cap: list[list[float]], adjacency: list[list[int]], s: int, t: int, enough: float
) -> tuple[float, np.ndarray]:
    """Edmonds-Karp from s to t on the symmetric capacities ``cap``; stops once the flow
    reaches ``enough`` (then no cut below it exists). Returns the flow and, when it is below
    ``enough``, the nodes reachable from s in the residual graph (the source side)."""
    k = len(cap)
    flow = [[0.0] * k for _ in range(k)]
    total = 0.0
    while True:
        parent = [-1] * k
        parent[s] = s
        queue = [s]
        for u in queue:
            cu, fu = cap[u], flow[u]
            for v in adjacency[u]:
                if parent[v] < 0 and cu[v] - fu[v] > 1e-12:
                    parent[v] = u
                    queue.append(v)
            if parent[t] >= 0:
                break
        if parent[t] < 0:
            reach = np.array([p >= 0 for p in parent], dtype=bool)
            return total, reach
        bottleneck = np.inf
        v = t
        while v != s:
            u = parent[v]
            bottleneck = min(bottleneck, cap[u][v] - flow[u][v])
            v = u
        v = t
        while v != s:
            u = parent[v]
            flow[u][v] += bottleneck
            flow[v][u] -= bottleneck
            v = u
        total += bottleneck
        if total >= enough - 1e-12:
            return total, np.ones(k, dtype=bool)
