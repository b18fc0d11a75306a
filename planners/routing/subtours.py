"""Separation of (generalized) subtour elimination constraints on a support graph.

The graph carries an LP (or integer) value y_e on each undirected edge and a value x_i on each node
(x_i = 1 for a node that must be visited, 0 ≤ x_i ≤ 1 for an optional one, as in the
prize-collecting TSP of (5.24)). With degree equations y(δ(i)) = 2 x_i, the generalized subtour
elimination constraint (GSEC) for a node set S not containing the root and a key node k ∈ S,

    Σ_{e∈E(S)} y_e ≤ Σ_{i∈S∖{k}} x_i,                         (ERRATA, replaces (5.24e))

is the same inequality as the cut form y(δ(S)) ≥ 2 x_k. For the plain TSP (every x_i = 1) it is
the subtour elimination constraint (3.13e), Σ_{e∈E(S)} y_e ≤ |S| − 1, i.e. y(δ(S)) ≥ 2.

:func:`separate_subtour_sets` finds violated sets:

1. connected components of the support graph (edges with y_e > 0): every component without the
   root violates the constraint for its largest-x node (cut value 0);
2. if the support is connected and every node is mandatory: a global minimum cut by Stoer–Wagner
   on the graph shrunk with the Padberg–Rinaldi rule (contract {u, v} when
   2 y_uv ≥ min(d(u), d(v)), which keeps a minimum cut), returning every cut-of-the-phase and
   every shrunk singleton whose value is below 2;
3. with optional nodes: a minimum root–k cut (max-flow) for every k with x_k > 0.

References: M. Stoer and F. Wagner, "A simple min-cut algorithm", J. ACM 44 (1997);
M. Padberg and G. Rinaldi, "An efficient algorithm for the minimum capacity cut problem",
Math. Prog. 47 (1990); M. Fischetti, J. J. Salazar González and P. Toth, "Solving the orienteering
problem through branch-and-cut", INFORMS J. Computing 10 (1998) for the GSEC.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix, csr_matrix
from scipy.sparse.csgraph import breadth_first_order, connected_components, maximum_flow

SUPPORT_EPS = 1e-9  # an edge with y_e at or below this is not in the support graph
# scipy's maximum_flow takes int32 capacities (larger int64 values overflow silently): y_e·1e8
# keeps every capacity and every flow of interest (≤ 2 x_k ≤ 2) below 2³¹.
_FLOW_SCALE = 1e8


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
    graph: SupportGraph, root: int = 0, tol: float = 1e-6, mandatory_tol: float = 1e-9
) -> list[ViolatedSet]:
    """Violated (generalized) subtour elimination sets, most violated first.

    Components are the fast first check; the min-cut stage runs only when the support graph is
    connected (as far as nodes with x_i > 0 go). A set is reported only if its violation exceeds
    ``tol``. Nodes with x_i ≥ 1 − ``mandatory_tol`` count as mandatory.
    """
    found = _component_sets(graph, root, tol)
    if not found:
        if np.all(graph.node_values >= 1.0 - mandatory_tol):
            found = _global_min_cut_sets(graph, root, tol)
        else:
            found = _rooted_cut_sets(graph, root, tol)
    unique: dict[bytes, ViolatedSet] = {}
    for vs in found:
        unique.setdefault(vs.nodes.tobytes(), vs)
    return sorted(unique.values(), key=lambda vs: -vs.violation)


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
    n_comp, labels = connected_components(graph.adjacency(), directed=False)
    if n_comp == 1:
        return []
    found = []
    for c in range(n_comp):
        if c == labels[root]:
            continue
        vs = _make_set(graph, labels == c, root, tol)
        if vs is not None:
            found.append(vs)
    return found


def _shrink(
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
    groups, w, candidates = _shrink(graph, 2.0 - tol)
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


def _rooted_cut_sets(graph: SupportGraph, root: int, tol: float) -> list[ViolatedSet]:
    """For each k with x_k > tol/2 (largest first), a minimum root–k cut by max-flow; the sink side
    S violates its GSEC if y(δ(S)) < 2 x_k."""
    n = graph.n_nodes
    cap = graph.adjacency()
    cap.data = np.rint(np.minimum(cap.data, 20.0) * _FLOW_SCALE)  # a cut above 2 never matters
    cap = csr_matrix(cap.astype(np.int32))
    found = []
    order = np.argsort(-graph.node_values)
    for k in order.tolist():
        if k == root or graph.node_values[k] <= tol / 2:
            continue
        flow = maximum_flow(cap, root, k)
        if flow.flow_value / _FLOW_SCALE >= 2.0 * graph.node_values[k] - tol:
            continue
        residual = cap - flow.flow
        residual.data[residual.data < 0] = 0
        residual.eliminate_zeros()
        reach = breadth_first_order(residual, root, directed=True, return_predecessors=False)
        source_side = np.zeros(n, dtype=bool)
        source_side[reach] = True
        vs = _make_set(graph, source_side, root, tol)
        if vs is not None:
            found.append(vs)
    return found
