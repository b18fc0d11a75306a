"""Tour construction and local search for the symmetric TSP (numpy-vectorised).

Used for the incumbent (upper bound) of the exact solvers in :mod:`planners.routing.tsp.solve`:
greedy-edge and nearest-neighbour construction, best-improvement 2-opt and Or-opt, a local
double-bridge iterated local search, and the patching of a set of subtours into one tour.

All functions take a dense symmetric (n, n) distance matrix ``d`` (any consistent length unit) and
tours as int64 arrays of node indices, each node once, the closing edge implied.

References: D. S. Johnson and L. A. McGeoch, "The traveling salesman problem: a case study in local
optimization" (1997); I. Or, PhD thesis, Northwestern University (1976); O. Martin, S. W. Otto and
E. W. Felten, "Large-step Markov chains for the TSP" (1991) for the double-bridge kick.
"""

from __future__ import annotations

import numpy as np

_IMPROVE_EPS = 1e-10  # a move counts as improving only below -eps·scale (no cycling on round-off)


def tour_length(d: np.ndarray, tour: np.ndarray) -> float:
    """Length of the closed tour."""
    return float(d[tour, np.roll(tour, -1)].sum())


def rotate_to_start(tour: np.ndarray, start: int = 0) -> np.ndarray:
    """The same cyclic tour, listed from ``start``."""
    pos = int(np.flatnonzero(tour == start)[0])
    return np.roll(tour, -pos)


def nearest_neighbour_tour(d: np.ndarray, start: int = 0) -> np.ndarray:
    """Nearest-neighbour construction from ``start``."""
    n = d.shape[0]
    tour = np.empty(n, dtype=np.int64)
    visited = np.zeros(n, dtype=bool)
    current = start
    for k in range(n):
        tour[k] = current
        visited[current] = True
        if k < n - 1:
            row = np.where(visited, np.inf, d[current])
            current = int(np.argmin(row))
    return tour


def greedy_edge_tour(
    d: np.ndarray, preferred: np.ndarray | None = None, pool: np.ndarray | None = None
) -> np.ndarray:
    """Greedy-edge construction: take edges in order if both ends have degree < 2 and no cycle
    closes early, then close the Hamiltonian path. The order is the rows of ``preferred``
    ((k, 2) node pairs, e.g. an LP solution's support by decreasing value), then the edges of
    ``pool`` by increasing length (default: every edge), then, if fragments remain, every edge
    by increasing length."""
    n = d.shape[0]
    if n < 3:
        return np.arange(n, dtype=np.int64)
    degree = [0] * n
    parent = list(range(n))
    adjacency: list[list[int]] = [[] for _ in range(n)]

    def find(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    taken = 0

    def take(pairs: np.ndarray) -> None:
        nonlocal taken
        for i, j in pairs.tolist():
            if i == j or degree[i] >= 2 or degree[j] >= 2:
                continue
            ri, rj = find(i), find(j)
            if ri == rj:
                continue
            parent[ri] = rj
            degree[i] += 1
            degree[j] += 1
            adjacency[i].append(j)
            adjacency[j].append(i)
            taken += 1
            if taken == n - 1:
                return

    if preferred is not None and len(preferred):
        take(np.asarray(preferred, dtype=np.int64).reshape(-1, 2))
    if pool is not None and taken < n - 1:
        p = np.asarray(pool, dtype=np.int64).reshape(-1, 2)
        take(p[np.argsort(d[p[:, 0], p[:, 1]], kind="stable")])
    if taken < n - 1:
        iu, ju = np.triu_indices(n, 1)
        open_end = np.array(degree) < 2
        both = open_end[iu] & open_end[ju]
        iu, ju = iu[both], ju[both]
        by_length = np.argsort(d[iu, ju], kind="stable")
        take(np.stack([iu[by_length], ju[by_length]], axis=1))
    return _walk_path(adjacency, int(np.flatnonzero(np.array(degree) < 2)[0]))


def _walk_path(adjacency: list[list[int]], start: int) -> np.ndarray:
    n = len(adjacency)
    tour = np.empty(n, dtype=np.int64)
    prev, current = -1, start
    for k in range(n):
        tour[k] = current
        nxt = [v for v in adjacency[current] if v != prev]
        prev, current = current, (nxt[0] if nxt else -1)
    return tour


def two_opt_move(
    d: np.ndarray, tour: np.ndarray, rows: np.ndarray | None = None
) -> tuple[float, int, int]:
    """The best 2-opt move that removes edge (t_i, t_i+1) for i in ``rows`` (default: all) and
    another edge (t_j, t_j+1), reconnecting as (t_i, t_j), (t_i+1, t_j+1) by reversing the path
    between them. Returns (delta, a, b) with a < b: reverse t[a+1 .. b]; delta ≥ 0 if none."""
    n = tour.size
    flat = d.ravel()
    nxt = np.roll(tour, -1)
    edge = flat[tour * n + nxt]
    i = np.arange(n) if rows is None else rows
    delta = (
        flat[tour[i, None] * n + tour[None, :]]
        + flat[nxt[i, None] * n + nxt[None, :]]
        - edge[i, None]
        - edge[None, :]
    )
    delta[np.arange(i.size), i] = np.inf  # j = i is no move
    r, j = divmod(int(np.argmin(delta)), n)
    a, b = sorted((int(i[r]), j))
    return float(delta[r, j]), a, b


def or_opt_move(
    d: np.ndarray, tour: np.ndarray, max_segment: int = 3, active: np.ndarray | None = None
) -> tuple[float, int, int, int, bool]:
    """The best Or-opt move: cut the segment of ``length`` ≤ ``max_segment`` nodes starting at
    position i, insert it between t_j and t_j+1 (reversed if ``reverse``). With ``active``
    (positions), only moves whose segment or insertion edge touches an active position are
    tried. Returns (delta, i, length, j, reverse); delta ≥ 0 if none improves."""
    n = tour.size
    flat = d.ravel()
    nxt = np.roll(tour, -1)
    edge = flat[tour * n + nxt]
    best: tuple[float, int, int, int, bool] = (np.inf, 0, 0, 0, False)
    everything = np.arange(n)
    for length in range(1, min(max_segment, n - 3) + 1):
        if active is None:
            blocks = [(everything, everything)]
        else:
            near = np.unique((active[:, None] - np.arange(-1, length + 1)[None, :]) % n)
            blocks = [(near, everything), (everything, np.unique(np.r_[active, active - 1] % n))]
        for seg, ins in blocks:
            first = tour[seg]
            last = tour[(seg + length - 1) % n]
            before = tour[(seg - 1) % n]
            after = tour[(seg + length) % n]
            gain = flat[before * n + first] + flat[last * n + after] - flat[before * n + after]
            base = edge[ins][None, :] + gain[:, None]
            t_in, t_out = tour[ins][None, :], nxt[ins][None, :]
            forward = flat[first[:, None] * n + t_in] + flat[last[:, None] * n + t_out]
            backward = flat[last[:, None] * n + t_in] + flat[first[:, None] * n + t_out]
            reverse = backward < forward
            cost = np.where(reverse, backward, forward) - base
            offset = (ins[None, :] - seg[:, None]) % n
            cost[(offset >= n - 1) | (offset <= length - 1)] = np.inf
            r, c = divmod(int(np.argmin(cost)), ins.size)
            if cost[r, c] < best[0]:
                best = (float(cost[r, c]), int(seg[r]), length, int(ins[c]), bool(reverse[r, c]))
    return best


def _apply_or_opt(tour: np.ndarray, i: int, length: int, j: int, reverse: bool) -> np.ndarray:
    n = tour.size
    rolled = np.roll(tour, -i)
    segment, rest = rolled[:length], rolled[length:]
    if reverse:
        segment = segment[::-1]
    k = (j - i) % n - length  # edge (rest[k], rest[k + 1])
    return np.concatenate([rest[: k + 1], segment, rest[k + 1 :]])


def local_search(
    d: np.ndarray, tour: np.ndarray, max_segment: int = 3, active_nodes: np.ndarray | None = None
) -> np.ndarray:
    """Best-improvement 2-opt, and Or-opt when 2-opt is stuck, until neither improves.

    With ``active_nodes`` only moves touching an active node are searched; the ends of every
    changed edge become active, the set is emptied when no move touching it improves (the
    "don't look bits" of Bentley (1992), kept as one set). Without it the whole tour is active
    at first and the final tour is a true 2-opt/Or-opt local optimum.
    """
    tour = np.asarray(tour, dtype=np.int64).copy()
    n = tour.size
    if n < 4:
        return tour
    eps = _IMPROVE_EPS * max(1.0, float(np.max(d)))
    full = active_nodes is None
    active = np.ones(n, dtype=bool) if full else np.zeros(n, dtype=bool)
    if not full:
        active[np.asarray(active_nodes, dtype=np.int64)] = True
    while active.any():
        pos = np.empty(n, dtype=np.int64)
        pos[tour] = np.arange(n)
        act = np.flatnonzero(active[tour])  # active positions
        rows = None if act.size == n else np.unique(np.r_[act, act - 1] % n)
        delta, a, b = two_opt_move(d, tour, rows)
        if delta < -eps:
            active[tour[[a, (a + 1) % n, b, (b + 1) % n]]] = True
            tour[a + 1 : b + 1] = tour[a + 1 : b + 1][::-1]
            continue
        if n >= 5:
            delta, i, length, j, reverse = or_opt_move(
                d, tour, max_segment, None if act.size == n else act
            )
            if delta < -eps:
                touched = np.r_[np.arange(i - 1, i + length + 1), j, j + 1] % n
                active[tour[touched]] = True
                tour = _apply_or_opt(tour, i, length, j, reverse)
                continue
        active[:] = False
    return tour


def double_bridge(
    tour: np.ndarray, rng: np.random.Generator, max_segment: int = 30
) -> tuple[np.ndarray, np.ndarray]:
    """A local double-bridge kick A B C D -> A C B D with B and C short segments at a random
    spot. Returns (new tour, the ends of the three new edges)."""
    n = tour.size
    rolled = np.roll(tour, -int(rng.integers(n)))
    top = max(1, min(max_segment, (n - 2) // 3))
    len_b, len_c = (int(v) for v in rng.integers(1, top + 1, size=2))
    a = rolled[:1]
    b = rolled[1 : 1 + len_b]
    c = rolled[1 + len_b : 1 + len_b + len_c]
    rest = rolled[1 + len_b + len_c :]
    ends = np.array([a[0], b[0], b[-1], c[0], c[-1], rest[0] if rest.size else a[0]])
    return np.concatenate([a, c, b, rest]), ends


def iterated_local_search(
    d: np.ndarray, tour: np.ndarray, n_kicks: int, rng: np.random.Generator
) -> np.ndarray:
    """Kick the best tour with a double bridge, re-optimise locally, keep it if shorter."""
    best = local_search(d, tour)
    n = best.size
    if n < 8:
        return best
    best_len = tour_length(d, best)
    eps = _IMPROVE_EPS * max(1.0, best_len)
    for _ in range(n_kicks):
        kicked, ends = double_bridge(best, rng)
        candidate = local_search(d, kicked, active_nodes=ends)
        cand_len = tour_length(d, candidate)
        if cand_len < best_len - eps:
            best, best_len = candidate, cand_len
    return best


def heuristic_tour(d: np.ndarray, n_kicks: int | None = None, seed: int = 0) -> np.ndarray:
    """A good tour starting at node 0: greedy-edge, 2-opt/Or-opt, then an iterated local search
    of ``n_kicks`` double-bridge kicks (default min(2n, 400); 0 for none)."""
    n = d.shape[0]
    if n <= 3:
        return np.arange(n, dtype=np.int64)
    best = local_search(d, greedy_edge_tour(d))
    kicks = min(2 * n, 400) if n_kicks is None else n_kicks
    if kicks > 0:
        best = iterated_local_search(d, best, kicks, np.random.default_rng(seed))
    return rotate_to_start(best, 0)


def patch_subtours(d: np.ndarray, cycles: list[np.ndarray]) -> np.ndarray:
    """Merge disjoint cycles into one tour: repeatedly join the two cycles whose cheapest
    exchange of one edge each (either orientation) costs least. Not optimised afterwards."""
    pieces = [np.asarray(c, dtype=np.int64) for c in cycles]
    while len(pieces) > 1:
        best: tuple[float, int, int, int, int, bool] = (np.inf, 0, 0, 0, 0, False)
        a = pieces[0]
        a_next = np.roll(a, -1)
        for idx in range(1, len(pieces)):
            b = pieces[idx]
            b_next = np.roll(b, -1)
            base = d[a, a_next][:, None] + d[b, b_next][None, :]
            # join a_i -> b_{j+1} ... b_j -> a_{i+1} (keep b's direction) or reversed.
            keep = d[np.ix_(a, b_next)] + d[np.ix_(b, a_next)].T - base
            flip = d[np.ix_(a, b)] + d[np.ix_(b_next, a_next)].T - base
            for cost, flipped in ((keep, False), (flip, True)):
                i, j = divmod(int(np.argmin(cost)), b.size)
                if cost[i, j] < best[0]:
                    best = (float(cost[i, j]), idx, i, j, 0, flipped)
        _, idx, i, j, _, flipped = best
        b = pieces.pop(idx)
        if flipped:
            # a_i -> b_j -> b_{j-1} ... -> b_{j+1} -> a_{i+1}
            insert = np.roll(b, -j)[::-1]
            insert = np.roll(insert, -(insert.size - 1))
        else:
            # a_i -> b_{j+1} -> ... -> b_j -> a_{i+1}
            insert = np.roll(b, -(j + 1))
        pieces[0] = np.concatenate([a[: i + 1], insert, a[i + 1 :]])
    return pieces[0]
