"""The mPCTSP (5.24)-(5.25) against exhaustive enumeration, and its building blocks.

The branch-and-cut is checked with and without its heuristics (without them every cycle it
returns came from an integral LP point, so the check is on the cut-and-branch machinery). The
brute force shares nothing with the solver: subsets of cells, and for each subset the shortest
cycle (Held-Karp over the subset) or path (every permutation).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from planners.routing.pctsp.branch_cut import solve_prize_cycle
from planners.routing.pctsp.heuristics import PrizeCycleHeuristics
from planners.routing.pctsp.problem import (
    cycle_problem,
    insertion_lengths,
    map_warm_start,
    ordered_keys,
    path_problem,
)
from planners.routing.subtours import (
    SupportGraph,
    ViolatedSet,
    separate_subtour_sets,
    threshold_subtour_sets,
)


def _dist(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.hypot(a[:, None, 0] - b[None, :, 0], a[:, None, 1] - b[None, :, 1])


def shortest_cycle(d: np.ndarray, nodes: list[int]) -> float:
    """Held-Karp: the shortest closed tour through ``nodes`` (two nodes: there and back)."""
    if len(nodes) == 1:
        return 0.0
    if len(nodes) == 2:
        return 2.0 * d[nodes[0], nodes[1]]
    root, rest = nodes[0], nodes[1:]
    best: dict[tuple[int, int], float] = {(1 << k, k): d[root, v] for k, v in enumerate(rest)}
    for size in range(2, len(rest) + 1):
        for combo in itertools.combinations(range(len(rest)), size):
            mask = sum(1 << k for k in combo)
            for last in combo:
                prev = mask ^ (1 << last)
                best[(mask, last)] = min(
                    best[(prev, k)] + d[rest[k], rest[last]] for k in combo if k != last
                )
    full = (1 << len(rest)) - 1
    return min(best[(full, k)] + d[rest[k], root] for k in range(len(rest)))


def brute_force_cycle(obj: np.ndarray, cells: np.ndarray, prizes: np.ndarray, d_max: float):
    pts = np.concatenate([obj, cells])
    d = _dist(pts, pts)
    m = obj.shape[0]
    best = -math.inf
    for r in range(cells.shape[0] + 1):
        for sub in itertools.combinations(range(cells.shape[0]), r):
            length = shortest_cycle(d, list(range(m)) + [m + i for i in sub])
            if length <= d_max + 1e-7:
                best = max(best, float(sum(prizes[list(sub)])))
    return best


def brute_force_path(uav, end, cells, prizes, d_max):
    best = -math.inf
    for r in range(cells.shape[0] + 1):
        for sub in itertools.combinations(range(cells.shape[0]), r):
            if not sub and end is None:
                continue  # the open path visits at least one cell
            shortest = math.inf
            for perm in itertools.permutations(sub):
                pts = [uav, *(cells[i] for i in perm)] + ([end] if end is not None else [])
                steps = np.diff(np.array(pts), axis=0)
                shortest = min(shortest, float(np.hypot(steps[:, 0], steps[:, 1]).sum()))
            if shortest <= d_max + 1e-7:
                best = max(best, float(sum(prizes[list(sub)])))
    return best


CYCLE_CASES = [
    (seed, m, k)
    for seed, (m, k) in enumerate(
        [(2, 3), (2, 5), (2, 8), (3, 4), (3, 6), (3, 8), (4, 5), (4, 7), (2, 6), (3, 7)]
    )
]


@pytest.mark.parametrize("heuristics", [True, False], ids=["with_heuristics", "lp_only"])
@pytest.mark.parametrize(
    ("seed", "m", "k"), CYCLE_CASES, ids=[f"s{s}_m{m}_k{k}" for s, m, k in CYCLE_CASES]
)
def test_cycle_matches_enumeration(seed: int, m: int, k: int, heuristics: bool) -> None:
    rng = np.random.default_rng(100 + seed)
    obj = rng.uniform(0, 1000, (m, 2))
    cells = rng.uniform(0, 1000, (k, 2))
    prizes = rng.uniform(0.01, 0.1, k)
    base = shortest_cycle(_dist(obj, obj), list(range(m)))
    d_max = base + rng.uniform(200, 1500)
    expected = brute_force_cycle(obj, cells, prizes, d_max)
    problem = cycle_problem(obj, range(m), cells, prizes, d_max)
    sol = solve_prize_cycle(problem, heuristics=heuristics)
    assert sol.status == "optimal"
    assert sol.prize == pytest.approx(expected, abs=1e-7)
    assert problem.is_feasible(sol.cycle)
    assert sol.length_m <= d_max + 1e-6
    assert sol.gap == 0.0


PATH_CASES = [
    (seed, k, has_end)
    for seed, (k, has_end) in enumerate(
        [(3, True), (5, True), (6, True), (3, False), (5, False), (6, False), (1, True), (1, False)]
    )
]


@pytest.mark.parametrize("heuristics", [True, False], ids=["with_heuristics", "lp_only"])
@pytest.mark.parametrize(
    ("seed", "k", "has_end"),
    PATH_CASES,
    ids=[f"s{s}_k{k}_{'end' if e else 'open'}" for s, k, e in PATH_CASES],
)
def test_path_matches_enumeration(seed: int, k: int, has_end: bool, heuristics: bool) -> None:
    """(5.25): one object, a path from the UAV to it; no object: an open path from the UAV."""
    rng = np.random.default_rng(200 + seed)
    uav = rng.uniform(0, 1000, 2)
    end = rng.uniform(0, 1000, 2) if has_end else None
    cells = rng.uniform(0, 1000, (k, 2))
    prizes = rng.uniform(0.01, 0.1, k)
    direct = float(np.hypot(*(end - uav))) if end is not None else 0.0
    d_max = direct + rng.uniform(300, 1800)
    expected = brute_force_path(uav, end, cells, prizes, d_max)
    problem = path_problem(uav, cells, prizes, d_max, end, 7)
    sol = solve_prize_cycle(problem, heuristics=heuristics)
    assert sol.status == "optimal"
    assert sol.prize == pytest.approx(expected, abs=1e-7)
    keys = ordered_keys(problem, sol.cycle)
    assert keys[0] == ("uav", 0)
    if has_end:
        assert keys[-1] == ("object", 7)
    assert ("end", 0) not in keys


def test_two_objects_may_go_there_and_back() -> None:
    """With d_max = d_tsp (no slack, (5.33)) the two-object cycle uses its edge twice."""
    obj = np.array([[0.0, 0.0], [1000.0, 0.0]])
    cells = np.array([[500.0, 400.0], [300.0, -500.0]])
    problem = cycle_problem(obj, [3, 4], cells, np.array([0.1, 0.1]), 2000.0)
    sol = solve_prize_cycle(problem)
    assert sol.status == "optimal" and sol.prize == 0.0
    assert sol.length_m == pytest.approx(2000.0)


def test_time_limit_returns_a_feasible_cycle_with_a_valid_bound() -> None:
    rng = np.random.default_rng(7)
    ix, iy = np.meshgrid(np.arange(10), np.arange(8))
    cells = np.column_stack([(ix.ravel() + 0.5) * 200, (iy.ravel() + 0.5) * 200])
    prizes = 0.06 * rng.uniform(0.2, 1.0, cells.shape[0])
    obj = rng.uniform(0, 1600, (4, 2))
    d_max = shortest_cycle(_dist(obj, obj), [0, 1, 2, 3]) + 2500.0
    problem = cycle_problem(obj, range(4), cells, prizes, d_max)
    sol = solve_prize_cycle(problem, time_limit_s=0.3)
    assert sol.cycle and problem.is_feasible(sol.cycle)
    assert sol.bound >= sol.prize - 1e-9
    assert sol.status in ("optimal", "time_limit", "feasible")
    assert sol.gap >= 0.0 or math.isnan(sol.gap)


def test_insertion_lengths_are_the_shortest_cycles_with_one_more_node() -> None:
    rng = np.random.default_rng(3)
    for m in (2, 3, 4, 5):
        obj = rng.uniform(0, 1000, (m, 2))
        P = insertion_lengths(_dist(obj, obj))
        for cell in rng.uniform(0, 1000, (3, 2)):
            pts = np.vstack([obj, cell])
            exact = shortest_cycle(_dist(pts, pts), list(range(m + 1)))
            dc = np.hypot(*(obj - cell).T)
            via = min(P[a, b] + dc[a] + dc[b] for a in range(m) for b in range(m) if a != b)
            assert via == pytest.approx(exact, rel=1e-12)


def test_pruning_keeps_every_cell_that_fits_alone() -> None:
    rng = np.random.default_rng(11)
    obj = rng.uniform(0, 1000, (3, 2))
    cells = rng.uniform(-300, 1300, (40, 2))
    base = shortest_cycle(_dist(obj, obj), [0, 1, 2])
    problem = cycle_problem(obj, range(3), cells, np.ones(40), base + 150.0)
    kept = {k[1] for k in problem.keys if k[0] == "cell"}
    for i, cell in enumerate(cells):
        pts = np.vstack([obj, cell])
        fits = shortest_cycle(_dist(pts, pts), [0, 1, 2, 3]) <= base + 150.0 + 1e-6
        assert (i in kept) == fits


def _random_point(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A random fractional point with degrees about 2 x_i (node 0 mandatory)."""
    iu, ju = np.triu_indices(n, 1)
    edges = np.stack([iu, ju], axis=1)
    y = np.where(
        rng.random(edges.shape[0]) < 0.12, rng.choice([0.25, 0.5, 1.0], edges.shape[0]), 0.0
    )
    degree = np.bincount(edges[:, 0], y, n) + np.bincount(edges[:, 1], y, n)
    x = np.clip(degree / 2.0, 0.0, 1.0)
    x[0] = 1.0
    return edges, y, x


def _max_flow_per_node(n: int, edges: np.ndarray, y: np.ndarray, x: np.ndarray) -> float:
    """The most violated GSEC that the separation should report, found independently of
    planners.routing.subtours: the components without node 0 (cut 0) if one is violated, else
    SciPy's max-flow from node 0 to every other node k, the sink side S of each minimum cut
    with its violation 2 max_S x - y(delta(S)) computed exactly; 0 when none exceeds 1e-6."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import breadth_first_order, connected_components, maximum_flow

    keep = y > 1e-9
    e, w = edges[keep], y[keep]
    scale = 1e8  # scipy's maximum_flow takes int32 capacities
    data = np.rint(np.minimum(np.r_[w, w], 20.0) * scale).astype(np.int32)
    cap = coo_matrix((data, (np.r_[e[:, 0], e[:, 1]], np.r_[e[:, 1], e[:, 0]])), (n, n)).tocsr()
    n_comp, labels = connected_components(cap, directed=False)
    best = 2.0 * x[labels != labels[0]].max() if n_comp > 1 else 0.0
    if best > 1e-6:
        return best
    for k in range(1, n):
        if x[k] <= 0:
            continue
        residual = cap - maximum_flow(cap, 0, k).flow
        residual.data[residual.data < 0] = 0
        residual.eliminate_zeros()
        sink = np.ones(n, dtype=bool)
        sink[breadth_first_order(residual, 0, directed=True, return_predecessors=False)] = False
        cut = w[sink[e[:, 0]] != sink[e[:, 1]]].sum()
        if sink.any():
            best = max(best, 2.0 * x[sink].max() - cut)
    return best if best > 1e-6 else 0.0


@pytest.mark.parametrize("seed", range(12))
def test_exact_separation_agrees_with_the_max_flow_per_node(seed: int) -> None:
    """Thorough, the most violated GSEC found equals the one of SciPy's max-flow for every
    node; with skipping, it finds one exactly when there is one."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(8, 25))
    edges, y, x = _random_point(rng, n)
    graph = SupportGraph.from_edges(n, edges, y, x)
    thorough = separate_subtour_sets(graph, 0, rooted=True, max_sets=10_000, skip_covered=False)
    ours = separate_subtour_sets(graph, 0, rooted=True, max_sets=30, skip_covered=True)
    best_ours = max((g.violation for g in thorough), default=0.0)
    best_theirs = _max_flow_per_node(n, edges, y, x)
    assert best_ours == pytest.approx(best_theirs, abs=1e-9)
    assert bool(ours) == (best_theirs > 0)
    for g in ours + thorough:  # every reported set really is violated by the stated amount
        _assert_violated_as_stated(g, edges, y, x)
    for g in threshold_subtour_sets(graph, 0):
        _assert_violated_as_stated(g, edges, y, x)


def _assert_violated_as_stated(
    g: ViolatedSet, edges: np.ndarray, y: np.ndarray, x: np.ndarray
) -> None:
    assert 0 not in g.nodes
    mask = np.zeros(x.size, dtype=bool)
    mask[g.nodes] = True
    cut = y[mask[edges[:, 0]] != mask[edges[:, 1]]].sum()
    assert g.violation == pytest.approx(2.0 * x[g.key_node] - cut, abs=1e-9)
    assert g.cut_value == pytest.approx(cut, abs=1e-9)
    assert g.violation > 0


def test_heuristics_repair_a_warm_start_to_feasibility() -> None:
    rng = np.random.default_rng(5)
    obj = rng.uniform(0, 1000, (3, 2))
    cells = rng.uniform(0, 1000, (8, 2))
    base = shortest_cycle(_dist(obj, obj), [0, 1, 2])
    prizes = rng.uniform(0.01, 0.1, 8)
    problem = cycle_problem(obj, [10, 11, 12], cells, prizes, base + 600)
    heur = PrizeCycleHeuristics(problem)
    # an over-long previous cycle through every cell, one object missing
    previous = [("object", 10)] + [("cell", i) for i in range(8)] + [("object", 12), ("cell", 99)]
    warm = map_warm_start(problem, previous)
    fixed = heur.repair(warm)
    assert fixed is not None and problem.is_feasible(fixed)
    assert {problem.keys[i] for i in fixed} >= {("object", 10), ("object", 11), ("object", 12)}
    sol = solve_prize_cycle(problem, warm=warm)
    assert sol.prize == pytest.approx(brute_force_cycle(obj, cells, prizes, base + 600), abs=1e-7)


def mtz_prize(obj: np.ndarray, cells: np.ndarray, prizes: np.ndarray, d_max: float) -> float:
    """A second, directed formulation solved by HiGHS's MILP: arcs a_ij, in- and out-degree
    x_i (1 for objects), the budget, and Miller-Tucker-Zemlin order variables from object 0."""
    import pulp

    from planners.lp.pulp_solver import milp_solver

    pts = np.concatenate([obj, cells])
    n, m = pts.shape[0], obj.shape[0]
    d = _dist(pts, pts)
    prob = pulp.LpProblem("pctsp_mtz", pulp.LpMaximize)
    a = {
        (i, j): prob.add_variable(f"a_{i}_{j}", 0, 1, pulp.LpBinary)
        for i in range(n)
        for j in range(n)
        if i != j
    }
    x = [1 if i < m else prob.add_variable(f"x_{i}", 0, 1, pulp.LpBinary) for i in range(n)]
    u = [None] + [prob.add_variable(f"u_{i}", 1, n - 1) for i in range(1, n)]
    prob += pulp.lpSum(float(prizes[i - m]) * x[i] for i in range(m, n))
    prob += pulp.lpSum(float(d[i, j]) * v for (i, j), v in a.items()) <= d_max
    for i in range(n):
        prob += pulp.lpSum(a[i, j] for j in range(n) if j != i) == x[i]
        prob += pulp.lpSum(a[j, i] for j in range(n) if j != i) == x[i]
    for (i, j), v in a.items():
        if i != 0 and j != 0:
            prob += u[i] - u[j] + (n - 1) * v <= n - 2
    prob.solve(milp_solver("highs", 120.0))
    return float(pulp.value(prob.objective) or 0.0)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(3))
def test_cycle_matches_a_directed_mtz_milp_at_medium_size(seed: int) -> None:
    """Beyond enumeration: 3 objects and 14 cells against an independent MILP (HiGHS)."""
    rng = np.random.default_rng(300 + seed)
    obj = rng.uniform(0, 1500, (3, 2))
    cells = rng.uniform(0, 1500, (14, 2))
    prizes = rng.uniform(0.01, 0.1, 14)
    d_max = shortest_cycle(_dist(obj, obj), [0, 1, 2]) + rng.uniform(800, 1600)
    sol = solve_prize_cycle(cycle_problem(obj, range(3), cells, prizes, d_max))
    assert sol.status == "optimal"
    assert sol.prize == pytest.approx(mtz_prize(obj, cells, prizes, d_max), abs=1e-6)
