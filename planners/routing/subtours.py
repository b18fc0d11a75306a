"""Exact separation of (generalized) subtour elimination constraints on a support graph, for the
TSP (:mod:`planners.routing.tsp`) and the prize-collecting TSP (:mod:`planners.routing.pctsp`).

The graph carries an LP (or integer) value y_e on each undirected edge and a value x_i on each node
(x_i = 1 for a node that must be visited, 0 ≤ x_i ≤ 1 for an optional one, as in the
prize-collecting TSP of (5.24)). With degree equations y(δ(i)) = 2 x_i, the generalized subtour
elimination constraint (GSEC) for a node set S not containing the root and a key node k ∈ S,

    Σ_{e∈E(S)} y_e ≤ Σ_{i∈S∖{k}} x_i,                 (the GSEC that replaces (5.24e))

is the same inequality as the cut form y(δ(S)) ≥ 2 x_k. For the plain TSP (every x_i = 1) it is
the subtour elimination constraint (3.13e), Σ_{e∈E(S)} y_e ≤ |S| − 1, i.e. y(δ(S)) ≥ 2.

:func:`separate_subtour_sets` finds violated sets:

1. connected components of the support graph (edges with y_e > 0): every component without the
   root violates the constraint for its largest-x node (cut value 0);
2. if the support is connected and every node is mandatory: a global minimum cut by Stoer–Wagner
   on the graph shrunk with the Padberg–Rinaldi rule (contract {u, v} when
   2 y_uv ≥ min(d(u), d(v)), which keeps a minimum cut), returning every cut-of-the-phase and
   every shrunk singleton whose value is below 2;
3. with optional nodes: minimum root–k cuts on the graph shrunk for them. Groups U, V (neither
   holding the root) are merged when 2 y(U, V) ≥ max(y(δ(U)), y(δ(V))): for any set S holding U
   but not V, S ∪ V has a cut no larger (y(δ(S ∪ V)) = y(δ(S)) + y(δ(V)) − 2 y(V, S) ≤ y(δ(S)))
   and a key no smaller, and likewise with U and V swapped, so a most violated set never
   separates them. Paths of y_e = 1 through x = 1 nodes, the bulk of an mPCTSP point, shrink
   to single nodes. Then for every group k (largest key first) a maximum root–k flow
   (Edmonds–Karp, pure Python on the small shrunk graph: a SciPy max-flow call costs more than
   that whole flow here); below 2 x_k, the sink side of the minimum cut (the groups not reachable
   from the root in the residual graph) is a violated set. With ``skip_covered``, groups inside
   a set already found are skipped in the same call (they rarely give another cut, and the
   caller separates again after re-solving); a call that finds nothing has still checked every
   group, so an empty answer means no GSEC is violated.

:func:`threshold_subtour_sets` is a cheap heuristic for the cut loop: the components of the
edges above a few thresholds.

References: M. Stoer and F. Wagner, "A simple min-cut algorithm", J. ACM 44 (1997);
M. Padberg and G. Rinaldi, "An efficient algorithm for the minimum capacity cut problem",
Math. Prog. 47 (1990); M. Fischetti, J. J. Salazar González and P. Toth, "Solving the orienteering
problem through branch-and-cut", INFORMS J. Computing 10 (1998) for the GSEC.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix, csr_matrix
from scipy.sparse.csgraph import connected_components

SUPPORT_EPS = 1e-9  # an edge with y_e at or below this is not in the support graph


@dataclass(frozen=True)
class SupportGraph:
    """Undirected graph with values: ``edges`` (m, 2) int node pairs, ``edge_values`` (m,) the
    y_e, ``node_values`` (n,) the x_i (all ones for a TSP)."""

    n_nodes: int
    edges: np.ndarray
    edge_values: np.ndarray
    node_values: np.ndarray

    @classmethod
    def from_edges(
        cls,
        n_nodes: int,
        edges: np.ndarray,
        edge_values: np.ndarray,
        node_values: np.ndarray | None = None,
    ) -> SupportGraph:
        """Keep only the edges with y_e > SUPPORT_EPS; ``node_values`` defaults to ones."""
        e = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
        v = np.asarray(edge_values, dtype=float).reshape(-1)
        if e.shape[0] != v.shape[0]:
            raise ValueError(f"{e.shape[0]} edges but {v.shape[0]} edge values")
        keep = v > SUPPORT_EPS
        nodes = np.ones(n_nodes) if node_values is None else np.asarray(node_values, dtype=float)
        if nodes.shape != (n_nodes,):
            raise ValueError(f"node_values must have shape ({n_nodes},), got {nodes.shape}")
        return cls(n_nodes, e[keep], v[keep], nodes)

    def adjacency(self) -> csr_matrix:
        """Symmetric (n, n) sparse matrix of edge values (parallel edges summed)."""
        n = self.n_nodes
        i, j = self.edges[:, 0], self.edges[:, 1]
        w = coo_matrix(
            (np.concatenate([self.edge_values, self.edge_values]), (np.r_[i, j], np.r_[j, i])),
            shape=(n, n),
        )
        return w.tocsr()

    def cut_value(self, in_set: np.ndarray) -> float:
        """y(δ(S)) for the boolean node mask ``in_set``."""
        crossing = in_set[self.edges[:, 0]] != in_set[self.edges[:, 1]]
        return float(self.edge_values[crossing].sum())


@dataclass(frozen=True)
class ViolatedSet:
    """A set S (sorted node indices, root not in S) whose GSEC for key node k is violated:
    ``cut_value`` = y(δ(S)) < 2 x_k, ``violation`` = 2 x_k − y(δ(S)) > 0."""

    nodes: np.ndarray
    key_node: int
    cut_value: float
    violation: float


def separate_subtour_sets(
    graph: SupportGraph,
    root: int = 0,
    tol: float = 1e-6,
    mandatory_tol: float = 1e-9,
    *,
    rooted: bool | None = None,
    max_sets: int | None = None,
    skip_covered: bool = False,
) -> list[ViolatedSet]:
    """Violated (generalized) subtour elimination sets, most violated first; empty when the
    point satisfies every one (up to ``tol``).

    Components are the fast first check; the min-cut stage runs only when they give nothing.
    ``rooted``: the root–k cuts of step 3 (for a problem with optional nodes, whatever the
    point), or the global minimum cut of step 2; None chooses step 2 when every x_i ≥
    1 − ``mandatory_tol``. In step 3, ``max_sets`` stops after that many sets and
    ``skip_covered`` skips the groups inside a set found (see the module docstring); without
    either, the most violated set is always among the answers. At most ``max_sets`` are
    returned.
    """
    found = _component_sets(graph, root, tol)
    if not found:
        if rooted is None:
            rooted = not bool(np.all(graph.node_values >= 1.0 - mandatory_tol))
        if rooted:
            found = _rooted_cut_sets(graph, root, tol, max_sets, skip_covered)
        else:
            found = _global_min_cut_sets(graph, root, tol)
    return _most_violated(found, max_sets)


def threshold_subtour_sets(
    graph: SupportGraph,
    root: int = 0,
    tol: float = 1e-6,
    thresholds: tuple[float, ...] = (0.0, 0.3, 0.6, 0.99),
    max_sets: int = 30,
) -> list[ViolatedSet]:
    """A cheap heuristic separation: the connected components of the edges with y_e above each
    threshold; a component without the root whose cut y(δ(C)) is below 2 max_C x_i is a
    violated set. At threshold 0 these are the support's components, so on an integral point
    this is exact: an integral point satisfies every GSEC iff its support is one cycle through
    the root (plus isolated unvisited nodes). ``graph`` may hold edges with y_e at or below
    SUPPORT_EPS: they count in the cut values, not in the components."""
    n, edges, y, x = graph.n_nodes, graph.edges, graph.edge_values, graph.node_values
    found: list[ViolatedSet] = []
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
            found.append(ViolatedSet(nodes, key, float(cut[c]), float(viol[c])))
    return _most_violated(found, max_sets)


def _most_violated(found: list[ViolatedSet], max_sets: int | None) -> list[ViolatedSet]:
    """Each node set once (its first report), most violated first, at most ``max_sets``."""
    unique: dict[bytes, ViolatedSet] = {}
    for vs in found:
        unique.setdefault(vs.nodes.tobytes(), vs)
    return sorted(unique.values(), key=lambda vs: -vs.violation)[:max_sets]


def _make_set(graph: SupportGraph, in_set: np.ndarray, root: int, tol: float) -> ViolatedSet | None:
    """The side of the cut without the root, if its GSEC is violated."""
    side = ~in_set if in_set[root] else in_set
    nodes = np.flatnonzero(side)
    if nodes.size == 0 or nodes.size == graph.n_nodes:
        return None
    key = int(nodes[np.argmax(graph.node_values[nodes])])
    value = graph.cut_value(side)
    violation = 2.0 * float(graph.node_values[key]) - value
    if violation <= tol:
        return None
    return ViolatedSet(nodes=nodes, key_node=key, cut_value=value, violation=violation)


def _component_sets(graph: SupportGraph, root: int, tol: float) -> list[ViolatedSet]:
    """Step 1: a component without the root has cut value 0, so it is violated for its
    largest x_k when 2 x_k > ``tol``."""
    n_comp, labels = connected_components(graph.adjacency(), directed=False)
    if n_comp == 1:
        return []
    x = graph.node_values
    best_x = np.full(n_comp, -np.inf)
    np.maximum.at(best_x, labels, x)
    found = []
    for c in np.flatnonzero(2.0 * best_x > tol).tolist():
        if c == labels[root]:
            continue
        nodes = np.flatnonzero(labels == c)
        key = int(nodes[np.argmax(x[nodes])])
        found.append(ViolatedSet(nodes, key, 0.0, 2.0 * float(x[key])))
    return found


def _union_find(n: int, edges: np.ndarray) -> tuple[np.ndarray, int]:
    """Component labels 0..c-1 of the graph on n nodes with ``edges`` (k, 2), and c (pure
    Python: on the few hundred edges of an mPCTSP point, cheaper than a sparse matrix for each
    threshold)."""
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


# --- mandatory nodes: global minimum cut ---------------------------------------------------


def _pr_shrink(
    graph: SupportGraph, threshold: float
) -> tuple[list[list[int]], np.ndarray, list[np.ndarray]]:
    """Padberg–Rinaldi shrinking: contract {u, v} when 2 y_uv ≥ min(d(u), d(v)).

    If 2 y_uv ≥ d(v), moving v to u's side of any cut does not increase it, unless that side
    would become everything, i.e. the cut is the singleton {v}. So every cut of value below
    ``threshold`` survives the contraction or is a shrunk singleton seen on the way, which is
    returned too. First each path of edges with y_e = 1 is contracted node by node from one end
    (vectorised: the prefix P_j = path[:j+1] has cut value Σ d − 2·y(E(P_j))), then a matching of
    qualifying edges at a time on the small graph left, each test using current degrees.
    Returns (members of each super-node, dense weights (k, k), node sets of small cuts seen).
    """
    n = graph.n_nodes
    e, y = graph.edges, graph.edge_values
    degree = np.bincount(e[:, 0], y, n) + np.bincount(e[:, 1], y, n)
    small: list[np.ndarray] = [np.array([v]) for v in np.flatnonzero(degree < threshold)]
    paths = _contractible_paths(graph, degree, _one_paths(graph, n))
    label = np.arange(n)
    groups: list[list[int]] = []
    in_path = np.zeros(n, dtype=bool)
    for path, cuts in paths:
        small.extend(path[: j + 1] for j in np.flatnonzero(cuts[1:] < threshold) + 1)
        label[path] = len(groups)
        groups.append(path.tolist())
        in_path[path] = True
    for v in np.flatnonzero(~in_path).tolist():
        label[v] = len(groups)
        groups.append([v])
    k = len(groups)
    w = np.zeros((k, k))
    np.add.at(w, (label[e[:, 0]], label[e[:, 1]]), y)
    w = w + w.T
    np.fill_diagonal(w, 0.0)
    return _shrink_dense(w, groups, threshold, small)


def _one_paths(graph: SupportGraph, n: int) -> list[np.ndarray]:
    """The paths formed by edges with y_e ≥ 1 (node orders); a cycle is opened at one node.
    At most two such edges per node are used (a TSP LP solution has no more)."""
    ones = graph.edges[graph.edge_values >= 1.0 - 1e-12]
    nb = np.full((n, 2), -1, dtype=np.int64)
    count = np.zeros(n, dtype=np.int64)
    for i, j in ones.tolist():
        if count[i] < 2 and count[j] < 2:
            nb[i, count[i]] = j
            nb[j, count[j]] = i
            count[i] += 1
            count[j] += 1
    nbl = nb.tolist()
    seen = [False] * n
    paths = []
    starts = np.r_[np.flatnonzero(count == 1), np.flatnonzero(count == 2)].tolist()
    for s in starts:
        if seen[s]:
            continue
        path, prev, cur = [s], -1, s
        seen[s] = True
        while True:
            a, b = nbl[cur]
            nxt = a if a != prev and a >= 0 and not seen[a] else b
            if nxt < 0 or seen[nxt]:
                break
            prev, cur = cur, nxt
            seen[cur] = True
            path.append(cur)
        paths.append(np.array(path, dtype=np.int64))
    return paths


def _contractible_paths(
    graph: SupportGraph, degree: np.ndarray, paths: list[np.ndarray]
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Split each path before the first node where the Padberg–Rinaldi test fails (rare) and
    return (path, prefix cut values) for the pieces of two or more nodes (all paths at once)."""
    n = graph.n_nodes
    e, y = graph.edges, graph.edge_values
    todo = [p for p in paths if p.size >= 2]
    while todo:
        sizes = np.array([p.size for p in todo])
        order = np.concatenate(todo)
        first = np.r_[0, np.cumsum(sizes)[:-1]]
        node_pid = np.full(n, -1, dtype=np.int64)
        node_pos = np.zeros(n, dtype=np.int64)
        node_pid[order] = np.repeat(np.arange(len(todo)), sizes)
        node_pos[order] = np.arange(order.size) - np.repeat(first, sizes)
        inside = (node_pid[e[:, 0]] >= 0) & (node_pid[e[:, 0]] == node_pid[e[:, 1]])
        ei = e[inside]
        later = np.where(node_pos[ei[:, 0]] > node_pos[ei[:, 1]], ei[:, 0], ei[:, 1])
        link = np.bincount(later, y[inside], n)[order]  # y between a node and its prefix
        deg = degree[order]
        c_deg, c_link = np.cumsum(deg), np.cumsum(link)
        base = np.repeat(first, sizes)
        cuts = (c_deg - (c_deg - deg)[base]) - 2.0 * (c_link - (c_link - link)[base])
        ok = np.ones(order.size, dtype=bool)
        step = np.arange(order.size) != base
        prev_cut = np.r_[0.0, cuts[:-1]]
        ok[step] = 2.0 * link[step] >= np.minimum(prev_cut[step], deg[step]) - 1e-12
        if ok.all():
            return [(p, cuts[f : f + p.size]) for p, f in zip(todo, first.tolist(), strict=True)]
        split: list[np.ndarray] = []
        for p, f in zip(todo, first.tolist(), strict=True):
            bad = np.flatnonzero(~ok[f : f + p.size])
            pieces = [p] if bad.size == 0 else [p[: bad[0]], p[bad[0] :]]
            split.extend(q for q in pieces if q.size >= 2)
        todo = split
    return []


def _shrink_dense(
    w: np.ndarray, groups: list[list[int]], threshold: float, small: list[np.ndarray]
) -> tuple[list[list[int]], np.ndarray, list[np.ndarray]]:
    """The matching-at-a-time Padberg–Rinaldi contraction on a dense graph."""
    alive = np.arange(w.shape[0])
    while alive.size > 2:
        sub = w[np.ix_(alive, alive)]
        degree = sub.sum(axis=1)
        iu, ju = np.nonzero(np.triu(sub, 1))
        contract = 2.0 * sub[iu, ju] >= np.minimum(degree[iu], degree[ju]) - 1e-12
        if not np.any(contract):
            break
        matched = np.zeros(alive.size, dtype=bool)
        dead = []
        for a, b in zip(iu[contract].tolist(), ju[contract].tolist(), strict=True):
            if matched[a] or matched[b]:
                continue
            matched[a] = matched[b] = True
            keep, gone = int(alive[a]), int(alive[b])
            w[keep] += w[gone]
            w[:, keep] += w[:, gone]
            w[keep, keep] = 0.0
            w[gone] = 0.0
            w[:, gone] = 0.0
            groups[keep] = groups[keep] + groups[gone]
            if w[keep].sum() < threshold:
                small.append(np.array(groups[keep], dtype=np.int64))
            dead.append(b)
        alive = np.delete(alive, dead)
    return [groups[a] for a in alive.tolist()], w[np.ix_(alive, alive)], small


def _global_min_cut_sets(graph: SupportGraph, root: int, tol: float) -> list[ViolatedSet]:
    groups, w, candidates = _pr_shrink(graph, 2.0 - tol)
    members = [np.array(g, dtype=np.int64) for g in groups]
    candidates.extend(_stoer_wagner_phase_sets(w, members, threshold=2.0 - tol))
    found = []
    for nodes in candidates:
        mask = np.zeros(graph.n_nodes, dtype=bool)
        mask[nodes] = True
        vs = _make_set(graph, mask, root, tol)
        if vs is not None:
            found.append(vs)
    return found


def _stoer_wagner_phase_sets(
    w: np.ndarray, members: list[np.ndarray], threshold: float
) -> list[np.ndarray]:
    """Stoer–Wagner on the dense symmetric weights ``w``; returns the original-node sets of every
    cut-of-the-phase with value below ``threshold`` (the minimum cut is among them)."""
    w = w.copy()
    k = w.shape[0]
    active = np.ones(k, dtype=bool)
    groups = [m.copy() for m in members]
    out: list[np.ndarray] = []
    for _ in range(k - 1):
        alive = np.flatnonzero(active)
        start = int(alive[0])
        key = w[start].copy()
        key[~active] = -np.inf
        key[start] = -np.inf
        prev, last = start, start
        for _ in range(alive.size - 1):
            nxt = int(np.argmax(key))
            cut_of_phase = float(key[nxt])
            prev, last = last, nxt
            key += w[nxt]
            key[nxt] = -np.inf
        if cut_of_phase < threshold:
            out.append(groups[last].copy())
        # merge `last` into `prev`
        w[prev] += w[last]
        w[:, prev] += w[:, last]
        w[prev, prev] = 0.0
        w[last] = 0.0
        w[:, last] = 0.0
        active[last] = False
        groups[prev] = np.concatenate([groups[prev], groups[last]])
    return out


# --- optional nodes: minimum root-k cuts ---------------------------------------------------


def _rooted_cut_sets(
    graph: SupportGraph, root: int, tol: float, max_sets: int | None, skip_covered: bool
) -> list[ViolatedSet]:
    """Step 3 of the module docstring."""
    n, e, w, x = graph.n_nodes, graph.edges, graph.edge_values, graph.node_values
    label, k = _rooted_shrink(n, e, w, root)
    weights = _group_weights(label, k, e, w)
    key_x = np.full(k, -1.0)
    order_nodes = np.argsort(-x, kind="stable")
    for i in order_nodes[::-1].tolist():  # so the largest x of each group wins
        key_x[label[i]] = x[i]
    cap = weights.tolist()
    adjacency = [np.flatnonzero(weights[a] > 0).tolist() for a in range(k)]
    source = int(label[root])
    found: list[ViolatedSet] = []
    covered = np.zeros(k, dtype=bool)
    for g in np.argsort(-key_x, kind="stable").tolist():
        if g == source or 2.0 * key_x[g] <= tol or covered[g]:
            continue
        flow, reach = _max_flow(cap, adjacency, source, g, 2.0 * key_x[g])
        if 2.0 * key_x[g] - flow <= tol:
            continue
        sink_groups = np.flatnonzero(~reach)
        if skip_covered:
            covered[sink_groups] = True
        nodes = np.flatnonzero(np.isin(label, sink_groups))
        key = int(nodes[np.argmax(x[nodes])])
        cut = float(weights[np.ix_(reach, ~reach)].sum())
        found.append(ViolatedSet(nodes, key, cut, 2.0 * float(x[key]) - cut))
        if max_sets is not None and len(found) >= max_sets:
            break
    return found


def _group_weights(label: np.ndarray, k: int, e: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Dense symmetric (k, k) weights between the groups ``label`` (zero diagonal)."""
    weights = np.zeros((k, k))
    np.add.at(weights, (label[e[:, 0]], label[e[:, 1]]), w)
    weights = weights + weights.T
    np.fill_diagonal(weights, 0.0)
    return weights


def _rooted_shrink(n: int, e: np.ndarray, w: np.ndarray, root: int) -> tuple[np.ndarray, int]:
    """Group label of every node after the shrinking of step 3, and the count of groups."""
    label = np.arange(n)
    while True:
        k = int(label.max()) + 1
        weights = _group_weights(label, k, e, w)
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


def _max_flow(
    cap: list[list[float]], adjacency: list[list[int]], s: int, t: int, enough: float
) -> tuple[float, np.ndarray]:
    """Edmonds–Karp from s to t on the symmetric capacities ``cap``; stops once the flow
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
