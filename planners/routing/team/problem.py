"""The team prize-collecting problem: several vehicles, each on a path from its own start
through its own objects in a given order, sharing the optional cell nodes, each with its own
distance budgets.

Vehicle k starts at its UAV node s_k and visits its objects o_k1, ..., o_kr in that order (the
assignment of objects to vehicles and their order are inputs); its route is cut into *legs*:
s_k -> o_k1, o_k1 -> o_k2, ..., o_kr -> (anywhere). Every optional node (a cell) is visited by
at most one leg of one vehicle. Each vehicle has cumulative distance caps, one per object and
one for the whole route:

    max  sum_l sum_i p_i x^l_i                                         (5.24a) over every leg
    s.t. sum_{l <= j} sum_e d_e y^l_e <= cap_kj   for each vehicle k and each of its legs j
                                                                        (5.24b), per vehicle
         sum_l x^l_i <= 1                          for every cell i      (one vehicle, one leg)
         each leg: a path from its start to its end through the cells it visits

Each leg is stated as the cycle of :mod:`planners.routing.pctsp.problem`'s path problems: a
zero-cost dummy node Z closes it, with {end, Z} and {Z, start} locked for a leg with an end;
for the last, open leg, Z is joined to every cell at zero cost and {start, Z} is locked (used
twice when the leg is empty). So each leg has the degree rows and the generalized subtour
elimination constraints (GSEC) of (5.24), rooted at its start, and the legs are coupled only by
the cell rows and the caps. The cap of an object is the latest distance at which it may be
reached (U times its t_ideal); the planner makes every cap at least the distance of flying the
objects alone, so the problem is always feasible.

Cells and edges no feasible solution can use are left out of a leg before solving: a cell i
fits leg j of vehicle k only if the detour it adds to the straight route through the objects
(d(a, i) + d(i, b) - d(a, b), or d(a, i) on the open leg) fits every cap from j on; an edge {i,
i'} only if the detour of the pair does, either way round.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

NodeKey = tuple[str, int]
"""("uav", k), ("object", target id) or ("cell", cell index)."""


@dataclass(frozen=True)
class Route:
    """Vehicle ``vehicle``'s objects in visiting order (indices into the problem's objects)
    and its caps in metres: ``caps_m[j]`` for reaching object j, the last for the whole route
    (so ``len(caps_m) == len(objects) + 1``)."""

    vehicle: int
    objects: tuple[int, ...]
    caps_m: tuple[float, ...]

    def __post_init__(self) -> None:
        if len(self.caps_m) != len(self.objects) + 1:
            raise ValueError(
                f"vehicle {self.vehicle}: {len(self.objects)} objects need "
                f"{len(self.objects) + 1} caps, got {len(self.caps_m)}"
            )


@dataclass(frozen=True, eq=False)
class Leg:
    """One leg as its own small cycle problem. Local nodes: 0 the start (root), then the end
    (if any), then the dummy Z, then the leg's cells; ``nodes`` maps a local node to its
    problem node (-1 for Z). ``cost`` (n, n) local edge lengths (inf: no edge; the dummy's
    edges cost 0 and count in no cap); ``edges`` (m, 2) the local edges, i < j; ``lower`` and
    ``upper`` their bounds (locked: lower 1; the open leg's {start, Z}: upper 2)."""

    vehicle: int
    index: int
    """The leg's place in its vehicle's route (0 from the UAV)."""
    nodes: np.ndarray
    mandatory: np.ndarray
    cost: np.ndarray
    edges: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    open_end: bool

    @property
    def n(self) -> int:
        return int(self.nodes.shape[0])

    @property
    def dummy(self) -> int:
        return 1 if self.open_end else 2

    @property
    def cells(self) -> np.ndarray:
        """Local indices of the leg's cells."""
        return np.flatnonzero(~self.mandatory)

    def length(self, path: Sequence[int]) -> float:
        """Length of a path of local nodes (the dummy's edges cost 0)."""
        p = np.asarray(path, dtype=np.int64)
        return float(self.cost[p[:-1], p[1:]].sum()) if p.size > 1 else 0.0


@dataclass(frozen=True, eq=False)
class TeamProblem:
    """The problem of the module docstring: ``xy_m`` (n, 2) node positions (UAVs, then
    objects, then cells), ``prize`` (n,), ``keys``, the vehicles' ``routes`` and their
    ``legs``; ``d`` (n, n) the Euclidean distances."""

    xy_m: np.ndarray
    prize: np.ndarray
    keys: tuple[NodeKey, ...]
    n_uavs: int
    n_objects: int
    routes: tuple[Route, ...]
    legs: tuple[Leg, ...]
    d: np.ndarray = field(repr=False)

    @property
    def n(self) -> int:
        return int(self.prize.shape[0])

    def cell_node(self, i: int) -> int:
        return self.n_uavs + self.n_objects + i

    def legs_of(self, vehicle: int) -> list[Leg]:
        return [leg for leg in self.legs if leg.vehicle == vehicle]

    def caps(self) -> list[tuple[list[int], float]]:
        """Every cap as (the global indices of the legs it sums, cap in metres)."""
        out = []
        for route in self.routes:
            ids = [i for i, leg in enumerate(self.legs) if leg.vehicle == route.vehicle]
            for j, cap in enumerate(route.caps_m):
                out.append((ids[: j + 1], float(cap)))
        return out


@dataclass(frozen=True)
class TeamSolution:
    """Each leg's path as problem nodes from its start to its end (open leg: to its last cell),
    the prize, the proven upper ``bound``, ``status`` (optimal, time_limit, feasible,
    infeasible) and search statistics."""

    paths: tuple[tuple[int, ...], ...]
    prize: float
    bound: float
    status: str
    lengths_m: tuple[float, ...] = ()
    wall_s: float = 0.0
    nodes: int = 0
    cuts: int = 0
    lp_solves: int = 0

    @property
    def gap(self) -> float:
        if self.status == "optimal":
            return 0.0
        if not math.isfinite(self.bound) or not math.isfinite(self.prize):
            return math.nan
        return max(0.0, (self.bound - self.prize) / self.bound) if self.bound > 0 else 0.0


def _distances(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    diff = a[:, None, :] - b[None, :, :]
    return np.sqrt(np.einsum("ijk,ijk->ij", diff, diff))


def team_problem(
    uav_xy_m: np.ndarray,
    object_xy_m: np.ndarray,
    object_ids: Sequence[int],
    cell_xy_m: np.ndarray,
    prizes: np.ndarray,
    routes: Sequence[Route],
    start_m: np.ndarray | None = None,
) -> TeamProblem:
    """The problem for the given vehicles, objects, cells and routes (module docstring); every
    object must be on exactly one route. ``start_m`` (m, r + c), if given, replaces the
    straight distances from each vehicle to the objects and cells (e.g. the Dubins length from
    its pose, heading free): the edges at a vehicle are only flown away from it."""
    uav = np.asarray(uav_xy_m, dtype=float).reshape(-1, 2)
    obj = np.asarray(object_xy_m, dtype=float).reshape(-1, 2)
    cells = np.asarray(cell_xy_m, dtype=float).reshape(-1, 2)
    m, r, c = uav.shape[0], obj.shape[0], cells.shape[0]
    on_routes = sorted(o for route in routes for o in route.objects)
    if on_routes != list(range(r)):
        raise ValueError("every object must be on exactly one route")
    if sorted(route.vehicle for route in routes) != list(range(m)):
        raise ValueError("every vehicle needs exactly one route")
    xy = np.concatenate([uav, obj, cells])
    d = _distances(xy, xy)
    if start_m is not None:
        first = np.asarray(start_m, dtype=float).reshape(m, r + c)
        d[:m, m:] = first
        d[m:, :m] = first.T
    prize = np.concatenate([np.zeros(m + r), np.asarray(prizes, dtype=float).reshape(c)])
    keys = (
        tuple(("uav", k) for k in range(m))
        + tuple(("object", int(i)) for i in object_ids)
        + tuple(("cell", i) for i in range(c))
    )
    legs: list[Leg] = []
    for route in sorted(routes, key=lambda rt: rt.vehicle):
        legs += _route_legs(route, m, r, c, d)
    return TeamProblem(xy, prize, keys, m, r, tuple(routes), tuple(legs), d)


def _route_legs(route: Route, m: int, r: int, c: int, d: np.ndarray) -> list[Leg]:
    stops = [route.vehicle] + [m + o for o in route.objects]
    direct = [float(d[a, b]) for a, b in itertools.pairwise(stops)]
    before = np.concatenate([[0.0], np.cumsum(direct)])  # straight distance to each stop
    caps = np.asarray(route.caps_m, dtype=float)
    cell_nodes = np.arange(m + r, m + r + c)
    legs = []
    for j, start in enumerate(stops):
        end = stops[j + 1] if j + 1 < len(stops) else None
        # room for a detour in leg j: the smallest slack of the caps from j on
        slack = min(
            float(caps[jj] - (before[jj + 1] if jj + 1 < len(before) else before[-1]))
            for jj in range(j, len(caps))
        )
        legs.append(_leg(route.vehicle, j, start, end, cell_nodes, slack, d))
    return legs


def _leg(
    vehicle: int,
    index: int,
    start: int,
    end: int | None,
    cell_nodes: np.ndarray,
    slack_m: float,
    d: np.ndarray,
) -> Leg:
    tol = 1e-9 * max(1.0, abs(slack_m))
    base = float(d[start, end]) if end is not None else 0.0
    to_end = d[cell_nodes, end] if end is not None else np.zeros(cell_nodes.size)
    detour = d[start, cell_nodes] + to_end - base
    keep = detour <= slack_m + tol
    cells = cell_nodes[keep]
    real = [start] + ([end] if end is not None else [])
    nodes = np.array([*real, -1, *cells.tolist()], dtype=np.int64)
    n = nodes.size
    dummy = len(real)
    mandatory = np.zeros(n, dtype=bool)
    mandatory[: dummy + 1] = True
    cost = np.full((n, n), np.inf)
    idx = np.r_[np.arange(dummy), np.arange(dummy + 1, n)]
    g = nodes[idx]
    sub = d[np.ix_(g, g)]
    # an edge fits if the pair's detour does, either way round
    a = d[start, g]
    b = d[g, end] if end is not None else np.zeros(g.size)
    through = np.minimum(a[:, None] + b[None, :], a[None, :] + b[:, None]) + sub - base
    if end is None:  # open leg: the path ends at the later node of the edge
        through = np.minimum(a[:, None], a[None, :]) + sub
    ok = through <= slack_m + tol
    block = np.where(ok, sub, np.inf)
    cost[np.ix_(idx, idx)] = block
    if end is not None:
        cost[0, 1] = cost[1, 0] = float(d[start, end])  # the straight leg is always allowed
    np.fill_diagonal(cost, np.inf)
    locked: list[tuple[int, int]] = []
    if end is not None:
        cost[0, dummy] = cost[dummy, 0] = 0.0
        cost[1, dummy] = cost[dummy, 1] = 0.0
        locked = [(0, dummy), (1, dummy)]
    else:
        cost[0, dummy] = cost[dummy, 0] = 0.0
        cost[dummy, dummy + 1 :] = cost[dummy + 1 :, dummy] = 0.0
        locked = [(0, dummy)]
    iu, ju = np.triu_indices(n, 1)
    finite = np.isfinite(cost[iu, ju])
    edges = np.stack([iu[finite], ju[finite]], axis=1)
    lower = np.zeros(edges.shape[0])
    upper = np.ones(edges.shape[0])
    for p, q in locked:
        hit = (edges[:, 0] == min(p, q)) & (edges[:, 1] == max(p, q))
        lower[hit] = 1.0
        if end is None:
            upper[hit] = 2.0  # the empty open leg: start - Z - start
    return Leg(vehicle, index, nodes, mandatory, cost, edges, lower, upper, end is None)


def route_lengths(problem: TeamProblem, paths: Sequence[Sequence[int]]) -> list[float]:
    """The length of each leg's path (problem nodes), metres."""
    return [float(sum(problem.d[a, b] for a, b in itertools.pairwise(p))) for p in paths]


def is_feasible(problem: TeamProblem, paths: Sequence[Sequence[int]], tol_m: float = 1e-6) -> bool:
    """Whether ``paths`` (one per leg, problem nodes) is a solution: each leg from its start
    to its end through cells it may use, every cell at most once, every cap kept."""
    if len(paths) != len(problem.legs):
        return False
    seen: set[int] = set()
    for leg, path in zip(problem.legs, paths, strict=True):
        if not path or path[0] != leg.nodes[0]:
            return False
        if not leg.open_end and path[-1] != leg.nodes[1]:
            return False
        inner = list(path[1:]) if leg.open_end else list(path[1:-1])
        allowed = set(leg.nodes[leg.cells].tolist())
        if any(i not in allowed or i in seen for i in inner) or len(set(inner)) != len(inner):
            return False
        seen.update(inner)
        local = {int(g): k for k, g in enumerate(leg.nodes)}
        steps = [local[int(i)] for i in path]
        if any(not math.isfinite(leg.cost[a, b]) for a, b in itertools.pairwise(steps)):
            return False
    lengths = route_lengths(problem, paths)
    return all(sum(lengths[i] for i in ids) <= cap + tol_m for ids, cap in problem.caps())


def solution_prize(problem: TeamProblem, paths: Sequence[Sequence[int]]) -> float:
    return float(sum(problem.prize[list(p)].sum() for p in paths))
