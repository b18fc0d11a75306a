"""The modified prize-collecting TSP (mPCTSP) of 5.6.2: the problem and its builders.

Undirected, one binary y_e per edge e = {i, j} ((5.24), read as in docs/thesis-notes.md):

    max  sum_i p_i x_i                                      over the cell nodes   (5.24a)
    s.t. sum_e d_e y_e <= d_max                                                   (5.24b)
         y(delta(i)) = 2          for every object node                           (5.24c)
         y(delta(i)) = 2 x_i      for every cell node                             (5.24d)
         sum_{e in E(S)} y_e <= sum_{i in S \\ {k}} x_i   for S, k in S            (GSEC)

The GSEC (generalized subtour elimination, object nodes counting x = 1) replaces the printed
(5.24e), which is not valid with optional nodes; they are separated lazily by
:mod:`planners.routing.pctsp.branch_cut`.

Three shapes, one formulation. Every shape is a cycle through the *mandatory* nodes (x = 1
fixed) with optional cell nodes, some edges possibly *locked* (y_e = 1 fixed):

* ``cycle_problem`` (two or more objects, (5.24)): the cycle through the object nodes. With
  exactly two objects the edge between them may be used twice (y <= 2): the cycle "there and
  back", which (5.33)'s d_max = d_tsp presumes is feasible.
* ``path_problem`` with an end node (one object, (5.25), docs/thesis-notes.md: a path from the UAV,
  node 1, to the object, node n): a zero-cost dummy node D with the edges {UAV, D} and {D, object}
  locked closes the path into a cycle, so the degree and subtour constraints are those of (5.24).
* ``path_problem`` without an end (no object tracked, pure search; the thesis does not treat
  it): an open path from the UAV ending anywhere, d_max set by the caller (the planner uses the
  UAV's speed times a search horizon). D is joined to every cell at zero cost and {UAV, D} is
  locked, so the path UAV -> ... -> last cell is closed through D for free.

Nodes and edges that no feasible solution can use are left out before solving. With Euclidean
distances, dropping nodes from a cycle never lengthens it, so a cell i can be in a feasible
cycle only if the shortest cycle through the mandatory nodes and i alone fits the budget, and an
edge {i, j} only if the shortest such cycle using the edge does. For a path these are
d(UAV, i) + d(i, end) and d(UAV, i) + d(i, j) + d(j, end) (either way round). For a cycle
through up to ``EXACT_MANDATORY_MAX`` objects they are computed exactly by Held-Karp dynamic
programming over the objects (:func:`insertion_lengths`); beyond that the weaker triangle bound
2 max_m d(m, i) is used.
"""

from __future__ import annotations

import math
from collections.abc import Hashable, Sequence
from dataclasses import dataclass, field

import numpy as np

EXACT_MANDATORY_MAX = 12
"""Held-Karp over at most this many mandatory nodes (2^11 subsets)."""

NodeKey = tuple[str, int]
"""("object", target_id), ("cell", cell index), ("uav", 0) or ("end", 0) for the dummy D."""


@dataclass(frozen=True, eq=False)
class PrizeCycleProblem:
    """A prize-collecting cycle problem in the one shape every mPCTSP takes (module docs).

    ``cost`` (n, n) symmetric edge lengths in metres, ``inf`` where there is no edge;
    ``prize`` (n,) (0 for mandatory nodes); ``mandatory`` (n,) bool; ``budget_m`` the d_max of
    (5.24b); ``locked`` edges fixed to 1; ``double`` an edge allowed twice (or None); ``keys``
    names each node. Node 0 is mandatory (the root of the subtour separation).
    """

    cost: np.ndarray
    prize: np.ndarray
    mandatory: np.ndarray
    budget_m: float
    keys: tuple[NodeKey, ...]
    locked: tuple[tuple[int, int], ...] = ()
    double: tuple[int, int] | None = None
    edges: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        n = self.cost.shape[0]
        if self.cost.shape != (n, n) or self.prize.shape != (n,) or self.mandatory.shape != (n,):
            raise ValueError("cost must be (n, n) and prize, mandatory (n,)")
        if len(self.keys) != n:
            raise ValueError(f"{n} nodes but {len(self.keys)} keys")
        if n == 0 or not self.mandatory[0]:
            raise ValueError("node 0 must be mandatory (it is the separation root)")
        iu, ju = np.triu_indices(n, 1)
        finite = np.isfinite(self.cost[iu, ju])
        object.__setattr__(self, "edges", np.stack([iu[finite], ju[finite]], axis=1))

    @property
    def n(self) -> int:
        return int(self.prize.shape[0])

    def edge_upper(self) -> np.ndarray:
        """(m,) upper bound of each edge variable: 2 for the double edge, else 1."""
        upper = np.ones(self.edges.shape[0])
        if self.double is not None:
            a, b = sorted(self.double)
            upper[(self.edges[:, 0] == a) & (self.edges[:, 1] == b)] = 2.0
        return upper

    def edge_lower(self) -> np.ndarray:
        """(m,) lower bound: 1 for locked edges, else 0."""
        lower = np.zeros(self.edges.shape[0])
        for a, b in self.locked:
            i, j = sorted((a, b))
            lower[(self.edges[:, 0] == i) & (self.edges[:, 1] == j)] = 1.0
        return lower

    def cycle_length(self, cycle: Sequence[int]) -> float:
        """Length of the closed cycle (a two-node cycle uses its edge twice)."""
        c = np.asarray(cycle, dtype=np.int64)
        if c.size < 2:
            return 0.0
        return float(self.cost[c, np.roll(c, -1)].sum())

    def cycle_prize(self, cycle: Sequence[int]) -> float:
        return float(self.prize[np.asarray(cycle, dtype=np.int64)].sum())

    def is_feasible(self, cycle: Sequence[int], tol_m: float = 1e-6) -> bool:
        """Whether ``cycle`` (each node once) satisfies every constraint of the problem."""
        c = list(cycle)
        if len(set(c)) != len(c) or not set(np.flatnonzero(self.mandatory).tolist()) <= set(c):
            return False
        if len(c) == 2 and self.double is None:
            return False
        pairs = {tuple(sorted((c[k], c[(k + 1) % len(c)]))) for k in range(len(c))}
        if any(tuple(sorted(e)) not in pairs for e in self.locked):
            return False
        length = self.cycle_length(c)
        return math.isfinite(length) and length <= self.budget_m + tol_m


@dataclass(frozen=True)
class PrizeCycle:
    """A solution: ``cycle`` (node indices from node 0, closing edge implied), its ``prize``
    and ``length_m``, the proven upper ``bound`` on the prize, ``status`` (optimal, time_limit,
    feasible, infeasible) and search statistics."""

    cycle: tuple[int, ...]
    prize: float
    length_m: float
    bound: float
    status: str
    wall_s: float = 0.0
    nodes: int = 0
    cuts: int = 0
    lp_solves: int = 0

    @property
    def gap(self) -> float:
        """(bound - prize) / bound, the proven relative gap (0 when optimal)."""
        if self.status == "optimal":
            return 0.0
        if not math.isfinite(self.bound):
            return math.nan
        if self.bound <= 0.0:
            return 0.0
        return max(0.0, (self.bound - self.prize) / self.bound)


def _distances(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    diff = a[:, None, :] - b[None, :, :]
    return np.sqrt(np.einsum("ijk,ijk->ij", diff, diff))


def _held_karp_paths(dm: np.ndarray) -> np.ndarray:
    """g[S, j]: the shortest path from node 0 through exactly the nodes of the bitmask S over
    nodes 1..m-1 (bit j-1 for node j), ending at j (inf where j is not in S); shape
    (2^(m-1), m-1). ``dm`` (m, m) is the distance matrix of the mandatory nodes."""
    m1 = dm.shape[0] - 1
    size = 1 << m1
    g = np.full((size, m1), np.inf)
    for j in range(m1):
        g[1 << j, j] = dm[0, j + 1]
    inner = dm[1:, 1:]
    for mask in range(1, size):
        row = g[mask]
        if not np.isfinite(row).any():
            continue
        for k in range(m1):
            if mask >> k & 1:
                continue
            nxt = mask | (1 << k)
            best = float(np.min(row + inner[:, k]))
            if best < g[nxt, k]:
                g[nxt, k] = best
    return g


def insertion_lengths(dm: np.ndarray) -> np.ndarray:
    """P[a, b] (m, m): the shortest cycle through the m mandatory nodes opened between a and b,
    i.e. the shortest path from b to a through all of them, so that the shortest cycle through
    the mandatory nodes and any extra block X = (x_1 .. x_r) is min_{a != b} P[a, b] +
    d(a, x_1) + len(X) + d(x_r, b) (both orientations appear as (a, b) and (b, a)).
    Exact (Held-Karp); m >= 2."""
    m = dm.shape[0]
    if m == 2:
        return np.array([[np.inf, dm[0, 1]], [dm[0, 1], np.inf]])
    g = _held_karp_paths(dm)
    m1 = m - 1
    full = (1 << m1) - 1
    P = np.full((m, m), np.inf)
    # block right after node 0 (a = 0) or right before it (b = 0): the whole path from 0
    P[0, 1:] = g[full]
    P[1:, 0] = g[full]
    # block between a and b, both != 0: 0 -> (S, ends at a) ... b -> (rest, back to 0)
    masks = np.arange(1, full)
    comp = full ^ masks
    pair = g[masks][:, :, None] + g[comp][:, None, :]  # [S, a, b]
    P[1:, 1:] = np.minimum(P[1:, 1:], pair.min(axis=0))
    np.fill_diagonal(P, np.inf)
    return P


def _cycle_prune(
    obj: np.ndarray, xy: np.ndarray, d: np.ndarray, d_max_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """(keep (k,) for the k cells in ``xy[m:]``, cost (n, n) with inf for ruled-out edges):
    the exact single-cell and single-edge tests of the module docstring."""
    m = obj.shape[0]
    xy.shape[0]
    tol = 1e-9 * max(1.0, d_max_m)
    dm = _distances(xy, obj)  # (n, m)
    if m <= EXACT_MANDATORY_MAX:
        P = insertion_lengths(_distances(obj, obj))
        # one node i between a and b: P[a, b] + d(a, i) + d(i, b)
        single = (P[None, :, :] + dm[:, :, None] + dm[:, None, :]).min(axis=(1, 2))
        keep = single[m:] <= d_max_m + tol
        # edge {i, j}: the block (i, j) between a and b, either orientation
        via = P[None, None, :, :] + dm[:, None, :, None] + dm[None, :, None, :]
        pair = via.min(axis=(2, 3)) + d
        pair = np.minimum(pair, pair.T)
        # an edge at a mandatory node a: the node after (or before) a in the cycle
        for a in range(m):
            at_a = (P[a][None, :] + dm).min(axis=1) + d[a]  # d(a, i) + d(i, b) + P[a, b]
            pair[a, :] = pair[:, a] = at_a
        allowed = pair <= d_max_m + tol
        allowed[:m, :m] = True  # edges between mandatory nodes: kept
    else:
        keep = 2.0 * dm[m:].max(axis=1) <= d_max_m + tol
        through = (dm[:, None, :] + dm[None, :, :]).max(axis=2) + d
        allowed = through <= d_max_m + tol
    cost = np.where(allowed, d, np.inf)
    np.fill_diagonal(cost, np.inf)
    return keep, cost


def cycle_problem(
    object_xy_m: np.ndarray,
    object_ids: Sequence[int],
    cell_xy_m: np.ndarray,
    prizes: np.ndarray,
    d_max_m: float,
) -> PrizeCycleProblem:
    """(5.24) over two or more object nodes (mandatory) and the cell nodes (module docs)."""
    obj = np.asarray(object_xy_m, dtype=float).reshape(-1, 2)
    if obj.shape[0] < 2:
        raise ValueError("the mPCTSP cycle needs at least two object nodes; use path_problem")
    cells = np.asarray(cell_xy_m, dtype=float).reshape(-1, 2)
    all_xy = np.concatenate([obj, cells])
    keep, _ = _cycle_prune(obj, all_xy, _distances(all_xy, all_xy), d_max_m)
    xy = np.concatenate([obj, cells[keep]])
    n_obj = obj.shape[0]
    _, cost = _cycle_prune(obj, xy, _distances(xy, xy), d_max_m)
    keys = tuple([("object", int(i)) for i in object_ids]) + tuple(
        ("cell", int(i)) for i in np.flatnonzero(keep)
    )
    prize = np.concatenate([np.zeros(n_obj), np.asarray(prizes, dtype=float)[keep]])
    mandatory = np.arange(xy.shape[0]) < n_obj
    return PrizeCycleProblem(
        cost=cost,
        prize=prize,
        mandatory=mandatory,
        budget_m=float(d_max_m),
        keys=keys,
        double=(0, 1) if n_obj == 2 else None,
    )


def path_problem(
    uav_xy_m: np.ndarray,
    cell_xy_m: np.ndarray,
    prizes: np.ndarray,
    d_max_m: float,
    end_xy_m: np.ndarray | None = None,
    end_id: int = -1,
) -> PrizeCycleProblem:
    """(5.25): a path from the UAV to the object node at ``end_xy_m`` (one object), or, with
    ``end_xy_m`` None, an open path from the UAV (no object); see the module docs.

    Node order: UAV (0), the object (1, if any), the dummy D, then the kept cells.
    """
    uav = np.asarray(uav_xy_m, dtype=float).reshape(2)
    cells = np.asarray(cell_xy_m, dtype=float).reshape(-1, 2)
    has_end = end_xy_m is not None
    end = np.asarray(end_xy_m, dtype=float).reshape(2) if has_end else uav
    from_uav = np.hypot(*(cells - uav).T)
    to_end = np.hypot(*(cells - end).T) if has_end else np.zeros(cells.shape[0])
    keep = from_uav + to_end <= d_max_m
    real = [uav] + ([end] if has_end else [])
    xy = np.concatenate([np.array(real), cells[keep]])
    n_real = len(real)
    d = _distances(xy, xy)
    a = _distances(xy, uav[None, :])[:, 0]
    b = _distances(xy, end[None, :])[:, 0] if has_end else np.zeros(xy.shape[0])
    through = np.minimum(a[:, None] + b[None, :], a[None, :] + b[:, None]) + d
    real_cost = np.where(through <= d_max_m + 1e-9, d, np.inf)
    np.fill_diagonal(real_cost, np.inf)
    # insert the dummy D after the real nodes: index n_real
    n = xy.shape[0] + 1
    cost = np.full((n, n), np.inf)
    idx = np.r_[np.arange(n_real), np.arange(n_real + 1, n)]
    cost[np.ix_(idx, idx)] = real_cost
    dummy = n_real
    cost[0, dummy] = cost[dummy, 0] = 0.0  # locked {UAV, D}
    locked = [(0, dummy)]
    if has_end:
        cost[1, dummy] = cost[dummy, 1] = 0.0  # locked {object, D}
        locked.append((1, dummy))
    else:
        cost[dummy, n_real + 1 :] = 0.0  # the path may end at any cell
        cost[n_real + 1 :, dummy] = 0.0
    keys: list[NodeKey] = [("uav", 0)]
    if has_end:
        keys.append(("object", int(end_id)))
    keys.append(("end", 0))
    keys += [("cell", int(i)) for i in np.flatnonzero(keep)]
    prize = np.zeros(n)
    prize[n_real + 1 :] = np.asarray(prizes, dtype=float)[keep]
    mandatory = np.zeros(n, dtype=bool)
    mandatory[: n_real + 1] = True
    return PrizeCycleProblem(
        cost=cost,
        prize=prize,
        mandatory=mandatory,
        budget_m=float(d_max_m),
        keys=tuple(keys),
        locked=tuple(locked),
    )


def ordered_keys(problem: PrizeCycleProblem, cycle: Sequence[int]) -> list[NodeKey]:
    """The solution as node keys: for a path problem, from the UAV onwards with D removed (and
    the object last); for a cycle problem, the cycle as found."""
    keys = [problem.keys[i] for i in cycle]
    if ("end", 0) not in keys:
        return keys
    start = keys.index(("uav", 0))
    keys = keys[start:] + keys[:start]
    if keys[1] == ("end", 0):  # walk away from D
        keys = [keys[0], *keys[1:][::-1]]
    return [k for k in keys if k != ("end", 0)]


def map_warm_start(problem: PrizeCycleProblem, previous: Sequence[Hashable]) -> list[int]:
    """The previous solution's nodes (keys, in order) that still exist in ``problem``, as node
    indices. For a path problem the list is rebuilt as UAV, the kept cells, the object, D (so the
    locked edges hold); missing object nodes of a cycle problem are left for the heuristics'
    repair to insert."""
    index = {k: i for i, k in enumerate(problem.keys)}
    kept = [index[k] for k in previous if k in index]
    if ("end", 0) not in index:
        return kept
    cells = [i for i in kept if not problem.mandatory[i]]
    ends = [index[k] for k in problem.keys if k[0] == "object"]
    return [index[("uav", 0)], *cells, *ends, index[("end", 0)]]
