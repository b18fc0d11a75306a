"""Exact TSP core (thesis §3.4): TSPLIB optima, brute force, formulations and solvers agree,
separation checked against enumeration of all node sets, heuristics, the TSPLIB reader."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest

from planners.routing.subtours import SupportGraph, separate_subtour_sets
from planners.routing.tsp.blossom import separate_blossoms
from planners.routing.tsp.bounds import one_tree_bound
from planners.routing.tsp.dfj import DfjRelaxation, candidate_edges, subtour_handle
from planners.routing.tsp.heuristics import (
    double_bridge,
    greedy_edge_tour,
    heuristic_tour,
    iterated_local_search,
    local_search,
    nearest_neighbour_tour,
    or_opt_move,
    patch_subtours,
    tour_length,
    two_opt_move,
)
from planners.routing.tsp.solve import Method, TspResult, distance_matrix, solve_tsp
from tests.support.tsplib import TsplibFormatError, euc2d_matrix, read_tour, read_tsp

SLOW_TSPLIB = {"pr76", "kroA100", "ch130"}


# --- helpers ---------------------------------------------------------------------------------
def brute_force(d: np.ndarray) -> float:
    """Shortest tour by enumerating every order of nodes 1..n−1 after node 0."""
    n = d.shape[0]
    perms = np.array(list(itertools.permutations(range(1, n))), dtype=np.int64)
    tours = np.concatenate([np.zeros((perms.shape[0], 1), dtype=np.int64), perms], axis=1)
    return float(d[tours, np.roll(tours, -1, axis=1)].sum(axis=1).min())


def check_tour(result: TspResult, d: np.ndarray) -> None:
    n = d.shape[0]
    assert result.tour[0] == 0
    assert sorted(result.tour) == list(range(n))
    assert result.length == pytest.approx(tour_length(d, np.array(result.tour)), rel=1e-12)
    assert result.bound <= result.length + 1e-9


def random_points(rng: np.random.Generator, n: int) -> np.ndarray:
    return rng.uniform(0.0, 1000.0, size=(n, 2))


def random_int_matrix(rng: np.random.Generator, n: int) -> np.ndarray:
    a = rng.integers(1, 100, size=(n, n))
    d = np.triu(a, 1)
    return (d + d.T).astype(float)


def tsplib_optima(root: Path) -> dict[str, int]:
    lines = (root / "tsplib" / "optimal_lengths.txt").read_text().splitlines()
    return {ln.split()[0]: int(ln.split()[1]) for ln in lines if ln.strip() and ln[0] != "#"}


TSPLIB_NAMES = [
    "eil51", "berlin52", "st70", "eil76", "pr76", "kroA100", "eil101", "lin105", "ch130",
]  # fmt: skip


# --- TSPLIB ----------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "name",
    [pytest.param(n, marks=pytest.mark.slow) if n in SLOW_TSPLIB else n for n in TSPLIB_NAMES],
)
def test_tsplib_optimum_is_found_and_proved(shared_data: Path, name: str) -> None:
    optima = tsplib_optima(shared_data)
    assert set(optima) == set(TSPLIB_NAMES)
    instance = read_tsp(shared_data / "tsplib" / "tsp" / f"{name}.tsp")
    d = instance.distance_matrix()
    official = optima[name]
    opt_tour = read_tour(shared_data / "tsplib" / "tour" / f"{name}.opt.tour")
    assert tour_length(d, opt_tour) == official  # the reader and nint() agree with TSPLIB
    result = solve_tsp(d)
    check_tour(result, d)
    assert result.optimal
    assert result.status == "optimal"
    assert result.length == official
    assert result.bound == official


# --- brute force, formulations, solvers --------------------------------------------------------
@pytest.mark.parametrize("kind", ["points", "int_matrix"])
def test_dfj_matches_brute_force(kind: str) -> None:
    rng = np.random.default_rng(7 if kind == "points" else 8)
    for trial in range(24):
        n = 4 + trial % 6  # 4..9
        data = random_points(rng, n) if kind == "points" else random_int_matrix(rng, n)
        d = distance_matrix(data, "points" if kind == "points" else "distances")
        result = solve_tsp(data, method="dfj")
        check_tour(result, d)
        assert result.optimal
        assert result.length == pytest.approx(brute_force(d), rel=1e-9)


def test_mtz_matches_dfj_and_brute_force() -> None:
    rng = np.random.default_rng(11)
    for n in (4, 5, 6, 7, 8, 9, 6, 9):
        points = random_points(rng, n)
        d = distance_matrix(points)
        mtz = solve_tsp(points, method="mtz")
        dfj = solve_tsp(points, method="dfj")
        check_tour(mtz, d)
        assert mtz.optimal and dfj.optimal
        assert mtz.length == pytest.approx(dfj.length, rel=1e-9)
        assert mtz.length == pytest.approx(brute_force(d), rel=1e-9)


@pytest.mark.parametrize("method", ["dfj", "mtz"])
def test_cbc_and_highs_agree(method: Method) -> None:
    rng = np.random.default_rng(5)
    for n in (5, 7, 9):
        points = random_points(rng, n)
        d = distance_matrix(points)
        highs = solve_tsp(points, method=method, solver="highs")
        cbc = solve_tsp(points, method=method, solver="cbc")
        check_tour(cbc, d)
        assert highs.optimal and cbc.optimal
        assert cbc.length == pytest.approx(highs.length, rel=1e-9)


def test_cbc_dfj_on_a_tsplib_instance(shared_data: Path) -> None:
    """Branch-and-cut with CBC as the LP solver (cuts and pricing through PuLP)."""
    d = read_tsp(shared_data / "tsplib" / "tsp" / "eil51.tsp").distance_matrix()
    result = solve_tsp(d, solver="cbc")
    assert result.optimal and result.length == 426


def test_mtz_and_dfj_agree_on_12_cities() -> None:
    """Beyond brute force; MTZ with HiGHS still proves 12 cities in seconds (its LP bound is
    weak: 20 cities can take minutes)."""
    rng = np.random.default_rng(40)
    for _ in range(2):
        points = random_points(rng, 12)
        dfj = solve_tsp(points)
        mtz = solve_tsp(points, method="mtz", time_limit_s=60)
        assert dfj.optimal and mtz.optimal
        assert mtz.length == pytest.approx(dfj.length, rel=1e-7)


@pytest.mark.slow
def test_random_60_cities_bound_and_tour() -> None:
    """Subtours, blossoms, pricing and branching at once; the bound from a time-limited MTZ run
    must stay below the DFJ optimum and its tour above it."""
    points = random_points(np.random.default_rng(60), 60)
    dfj = solve_tsp(points)
    mtz = solve_tsp(points, method="mtz", time_limit_s=3.0)
    assert dfj.optimal and dfj.cuts > 0 and dfj.rounds > 1
    assert mtz.bound <= dfj.length * (1 + 1e-7)
    assert mtz.length >= dfj.length * (1 - 1e-9)


def test_search_is_exact_with_few_cut_rounds(monkeypatch: pytest.MonkeyPatch) -> None:
    """With at most two LP solves per cut loop the search must still be exact: nodes branch
    or come back with their subtours cut, and pricing runs on an LP matching its rows."""
    import planners.routing.tsp.branch_cut as branch_cut

    points = random_points(np.random.default_rng(61), 50)
    reference = solve_tsp(points)
    monkeypatch.setattr(branch_cut, "_MAX_CUT_ROUNDS", 2)
    limited = solve_tsp(points)
    assert reference.optimal and limited.optimal
    assert limited.length == pytest.approx(reference.length, rel=1e-9)


# --- time limits ---------------------------------------------------------------------------


@pytest.mark.slow
@pytest.mark.parametrize("method", ["dfj", "mtz"])
def test_time_limit_never_claims_an_unproved_optimum(method: Method) -> None:
    n = 160 if method == "dfj" else 60
    points = random_points(np.random.default_rng(3), n)
    d = distance_matrix(points)
    result = solve_tsp(points, method=method, time_limit_s=0.3 if method == "dfj" else 2.0)
    check_tour(result, d)
    assert result.bound >= one_tree_bound(d) - 1e-6 or not math.isfinite(result.bound)
    if result.optimal:
        assert result.bound >= result.length * (1 - 1e-7)
    else:
        assert result.status == "time_limit"
        assert result.bound < result.length * (1 - 1e-7)
        assert result.gap > 0


def test_highs_time_limit_is_per_solve_not_per_object() -> None:
    """HiGHS's run clock adds up over every run() of one object; a later short limit must still
    let a quick re-solve finish (it once stopped long searches early)."""
    points = random_points(np.random.default_rng(13), 80)
    d = distance_matrix(points)
    relax = DfjRelaxation(d, candidate_edges(d, heuristic_tour(d)), "highs")
    highs = relax.model._h  # type: ignore[attr-defined]
    col = np.array([0])
    while highs.getRunTime() < 0.1:
        for value in (0.0, 1.0):
            relax.model.set_col_bounds(col, np.array([value]), np.array([1.0]))
            assert relax.model.solve_lp(10.0).status == "optimal"
    relax.model.set_col_bounds(col, np.array([0.0]), np.array([0.0]))
    assert relax.model.solve_lp(0.05).status == "optimal"


def test_time_limited_bound_is_below_the_true_optimum(shared_data: Path) -> None:
    d = read_tsp(shared_data / "tsplib" / "tsp" / "kroA100.tsp").distance_matrix()
    result = solve_tsp(d, time_limit_s=0.2)
    check_tour(result, d)
    assert result.bound <= 21282
    assert result.optimal == (result.length == 21282 and result.bound == 21282)


# --- small and degenerate inputs ------------------------------------------------------------------
@pytest.mark.parametrize("method", ["dfj", "mtz"])
def test_one_two_three_cities(method: Method) -> None:
    one = solve_tsp(np.array([[3.0, 4.0]]), method=method)
    assert one.tour == (0,) and one.length == 0 and one.optimal
    two = solve_tsp(np.array([[0.0, 0.0], [3.0, 4.0]]), method=method, input_kind="points")
    assert two.tour == (0, 1) and two.length == pytest.approx(10.0) and two.optimal
    three = solve_tsp(np.array([[0.0, 0.0], [3.0, 0.0], [0.0, 4.0]]), method=method)
    assert sorted(three.tour) == [0, 1, 2] and three.length == pytest.approx(12.0)
    assert three.bound == three.length and three.status == "optimal"


def test_input_kinds() -> None:
    square = np.array([[0.0, 5.0], [5.0, 0.0]])
    assert solve_tsp(square).length == 10.0  # symmetric with a zero diagonal: a matrix
    as_points = solve_tsp(square, input_kind="points")
    assert as_points.length == pytest.approx(2 * math.hypot(5.0, 5.0))
    with pytest.raises(ValueError, match="symmetric"):
        solve_tsp(np.array([[0.0, 1.0, 2.0], [3.0, 0.0, 1.0], [2.0, 1.0, 0.0]]))
    with pytest.raises(ValueError, match="shape"):
        solve_tsp(np.zeros((4, 3)))
    with pytest.raises(ValueError, match="method"):
        solve_tsp(np.zeros((4, 2)), method="dantzig")  # type: ignore[arg-type]


def test_coincident_points_and_zero_distances() -> None:
    points = np.array([[0, 0], [0, 0], [1, 0], [1, 0], [0, 1], [2, 2]], dtype=float)
    d = distance_matrix(points)
    methods: tuple[Method, ...] = ("dfj", "mtz")
    for method in methods:
        result = solve_tsp(points, method=method)
        assert result.optimal
        assert result.length == pytest.approx(brute_force(d), rel=1e-9)


def test_warm_start_is_used_and_checked() -> None:
    points = random_points(np.random.default_rng(2), 30)
    best = solve_tsp(points)
    again = solve_tsp(points, warm_start=list(reversed(best.tour)))
    assert again.optimal and again.length == pytest.approx(best.length, rel=1e-12)
    with pytest.raises(ValueError, match="permutation"):
        solve_tsp(points, warm_start=[0, 1, 2])


# --- separation ------------------------------------------------------------------------------
def _brute_cuts(graph: SupportGraph, root: int) -> tuple[float, float]:
    """(min cut value over S ∌ root, max GSEC violation 2 x_k − y(δ(S)) over S ∌ root, k ∈ S)."""
    n = graph.n_nodes
    others = [v for v in range(n) if v != root]
    best_cut, best_violation = math.inf, -math.inf
    for size in range(1, n):
        for subset in itertools.combinations(others, size):
            mask = np.zeros(n, dtype=bool)
            mask[list(subset)] = True
            cut = graph.cut_value(mask)
            best_cut = min(best_cut, cut)
            best_violation = max(best_violation, 2 * graph.node_values[list(subset)].max() - cut)
    return best_cut, best_violation


def _connected(graph: SupportGraph) -> bool:
    from scipy.sparse.csgraph import connected_components

    return connected_components(graph.adjacency(), directed=False)[0] == 1


@pytest.mark.parametrize("optional_nodes", [False, True], ids=["tsp", "prize-collecting"])
def test_separation_finds_exactly_the_violated_sets(optional_nodes: bool) -> None:
    rng = np.random.default_rng(17 + optional_nodes)
    for _ in range(150):
        n = int(rng.integers(3, 9))
        iu, ju = np.triu_indices(n, 1)
        keep = rng.random(iu.size) < rng.uniform(0.2, 0.9)
        edges = np.stack([iu[keep], ju[keep]], axis=1)
        values = rng.choice([0.25, 0.5, 0.75, 1.0], size=edges.shape[0])
        if rng.random() < 0.5:
            values = rng.random(edges.shape[0])
        node_values = None
        if optional_nodes:
            node_values = rng.choice([0.0, 0.3, 0.5, 1.0], size=n)
            node_values[0] = 1.0
        graph = SupportGraph.from_edges(n, edges, values, node_values)
        found = separate_subtour_sets(graph, root=0)
        min_cut, max_violation = _brute_cuts(graph, 0)
        for vs in found:  # every reported set is violated, with the values it states
            mask = np.isin(np.arange(n), vs.nodes)
            assert 0 not in vs.nodes
            assert vs.cut_value == pytest.approx(graph.cut_value(mask), abs=1e-12)
            assert vs.violation == pytest.approx(2 * graph.node_values[vs.key_node] - vs.cut_value)
            assert vs.violation > 1e-6
        assert bool(found) == (max_violation > 1e-6)  # none missed
        if found and _connected(graph):  # exact: the most violated set is found
            if optional_nodes:
                assert max(v.violation for v in found) == pytest.approx(max_violation, abs=1e-5)
            else:
                assert min(v.cut_value for v in found) == pytest.approx(min_cut, abs=1e-9)


def test_blossom_on_the_prism_point() -> None:
    """Two triangles at y = 1/2 joined by three 1-edges: all subtour constraints hold, the
    blossom with handle {0, 1, 2} and the three joining edges as teeth is violated by 1/2."""
    tri = [(0, 1), (1, 2), (0, 2), (3, 4), (4, 5), (3, 5)]
    joins = [(0, 3), (1, 4), (2, 5)]
    graph = SupportGraph.from_edges(6, np.array(tri + joins), np.array([0.5] * 6 + [1.0] * 3))
    assert separate_subtour_sets(graph) == []
    blossoms = separate_blossoms(graph)
    assert blossoms
    b = blossoms[0]
    assert b.violation == pytest.approx(0.5)
    assert b.teeth.shape[0] == 3
    assert set(b.handle.tolist()) in ({0, 1, 2}, {3, 4, 5})


def test_blossoms_are_valid_for_every_tour() -> None:
    """Every blossom candidate (violated or not, on random support graphs) holds for all 5040
    tours of 8 nodes: validity depends only on the handle and the odd set of teeth."""
    rng = np.random.default_rng(23)
    n = 8
    perms = np.array(list(itertools.permutations(range(1, n))))
    tours = np.concatenate([np.zeros((perms.shape[0], 1), dtype=np.int64), perms], axis=1)
    nxt = np.roll(tours, -1, axis=1)
    iu, ju = np.triu_indices(n, 1)
    checked = 0
    for _ in range(800):
        keep = rng.random(iu.size) < 0.4
        edges = np.stack([iu[keep], ju[keep]], axis=1)
        graph = SupportGraph.from_edges(n, edges, rng.choice([0.5, 1.0], size=edges.shape[0]))
        for b in separate_blossoms(graph, tol=-np.inf):
            checked += 1
            handle = np.isin(np.arange(n), b.handle)
            teeth = np.zeros((n, n), dtype=bool)
            teeth[b.teeth[:, 0], b.teeth[:, 1]] = teeth[b.teeth[:, 1], b.teeth[:, 0]] = True
            assert b.teeth.shape[0] % 2 == 1 and b.teeth.shape[0] >= 3
            assert np.all(handle[b.teeth].sum(axis=1) == 1)  # each tooth leaves the handle
            lhs = (handle[tours] & handle[nxt]).sum(axis=1) + teeth[tours, nxt].sum(axis=1)
            assert lhs.max() <= b.rhs
    assert checked > 5


def test_blocks_split_a_bowtie_and_its_bridge() -> None:
    from planners.routing.tsp.blossom import _blocks

    edges = np.array([(0, 1), (1, 2), (0, 2), (2, 3), (3, 4), (2, 4), (4, 5)])
    blocks = sorted(_blocks(6, edges))
    assert blocks == [[0, 1, 2], [2, 3, 4], [4, 5]]


def test_pricing_reduced_costs_match_the_solver() -> None:
    """rc_ij = d_ij − u_i − u_j − Σ_r π_r [i, j ∈ H_r] (module docstring of tsp_dfj) equals the
    solver's reduced cost on every column (no blossoms here), for HiGHS and CBC."""
    points = random_points(np.random.default_rng(31), 14)
    d = distance_matrix(points)
    tour = heuristic_tour(d)
    for solver in ("highs", "cbc"):
        relax = DfjRelaxation(d, candidate_edges(d, tour, k=4), solver)
        for _ in range(6):
            lp = relax.model.solve_lp(30.0)
            assert lp.x is not None
            graph = SupportGraph.from_edges(14, relax.cols, lp.x)
            sets = separate_subtour_sets(graph)
            if not sets:
                break
            relax.add_rows([subtour_handle(14, vs.nodes) for vs in sets])
        lp = relax.model.solve_lp(30.0)
        assert lp.row_duals is not None and lp.reduced_costs is not None
        rc = relax.reduced_costs(lp)
        u = lp.row_duals[:14]
        pi = lp.row_duals[14:]
        for col, (i, j) in enumerate(relax.cols.tolist()):
            in_rows = [r for r, row in enumerate(relax.rows) if i in row.handle and j in row.handle]
            formula = d[i, j] - u[i] - u[j] - sum(pi[r] for r in in_rows)
            tol = relax.dual_error  # CBC prints about eight digits, HiGHS keeps doubles
            assert formula == pytest.approx(lp.reduced_costs[col], abs=tol), solver
            assert rc[i, j] == pytest.approx(lp.reduced_costs[col], abs=tol)


# --- heuristics ----------------------------------------------------------------------------------
def test_local_search_reaches_a_two_opt_and_or_opt_optimum() -> None:
    rng = np.random.default_rng(4)
    for n in (6, 12, 40):
        d = distance_matrix(random_points(rng, n))
        start = rng.permutation(n)
        tour = local_search(d, start)
        assert sorted(tour.tolist()) == list(range(n))
        assert tour_length(d, tour) <= tour_length(d, start) + 1e-9
        assert two_opt_move(d, tour)[0] >= -1e-9
        assert or_opt_move(d, tour)[0] >= -1e-9
        # brute-force 2-opt check: no reversal of any segment shortens the tour
        length = tour_length(d, tour)
        for a in range(n - 1):
            for b in range(a + 1, n):
                other = tour.copy()
                other[a + 1 : b + 1] = other[a + 1 : b + 1][::-1]
                assert tour_length(d, other) >= length - 1e-9


def test_constructions_and_kicks_are_tours() -> None:
    rng = np.random.default_rng(6)
    d = distance_matrix(random_points(rng, 50))
    for tour in (greedy_edge_tour(d), nearest_neighbour_tour(d, 3), heuristic_tour(d, 20)):
        assert sorted(tour.tolist()) == list(range(50))
    kicked, ends = double_bridge(greedy_edge_tour(d), rng)
    assert sorted(kicked.tolist()) == list(range(50)) and ends.size == 6
    start = local_search(d, greedy_edge_tour(d))
    better = iterated_local_search(d, start, 30, rng)
    assert tour_length(d, better) <= tour_length(d, start) + 1e-9


def test_patch_subtours_joins_cycles_into_one_tour() -> None:
    rng = np.random.default_rng(9)
    d = distance_matrix(random_points(rng, 12))
    cycles = [np.array([0, 1, 2]), np.array([3]), np.array([4, 5, 6, 7]), np.array([8, 9, 10, 11])]
    tour = patch_subtours(d, cycles)
    assert sorted(tour.tolist()) == list(range(12))

    def edges(c: np.ndarray) -> set[frozenset[int]]:
        return {frozenset(e) for e in zip(c.tolist(), np.roll(c, -1).tolist(), strict=True)}

    cycle_edges = set().union(*(edges(c) for c in cycles if c.size > 2))
    tour_edges = edges(tour)
    assert len(cycle_edges - tour_edges) <= 2 * (len(cycles) - 1)  # two edges out per join


def test_one_tree_bound_is_below_the_optimum() -> None:
    rng = np.random.default_rng(12)
    for n in (4, 6, 8):
        d = distance_matrix(random_points(rng, n))
        assert one_tree_bound(d) <= brute_force(d) + 1e-9


# --- TSPLIB reader ---------------------------------------------------------------------------
def test_tsplib_reader_accepts_both_header_styles(tmp_path: Path) -> None:
    body = "NODE_COORD_SECTION\n1 0 0\n2 3 4\n3 3.5 0\nEOF\n"
    a = tmp_path / "a.tsp"
    a.write_text("NAME: a\nTYPE: TSP\nDIMENSION: 3\nEDGE_WEIGHT_TYPE: EUC_2D\n" + body)
    b = tmp_path / "b.tsp"
    b.write_text("NAME : b\nTYPE : TSP\nDIMENSION : 3\nEDGE_WEIGHT_TYPE : EUC_2D\n" + body)
    ia, ib = read_tsp(a), read_tsp(b)
    assert ia.name == "a" and ib.name == "b" and ia.dimension == 3
    np.testing.assert_array_equal(ia.points, ib.points)
    d = ia.distance_matrix()
    assert d.dtype == np.int64
    # nint(5) = 5, nint(3.5) = 4 (int(x + 0.5)), nint(sqrt(0.25 + 16) = 4.031) = 4
    assert d[0, 1] == 5 and d[0, 2] == 4 and d[1, 2] == 4
    np.testing.assert_array_equal(d, d.T)


def test_euc2d_rounds_halves_up() -> None:
    points = np.array([[0.0, 0.0], [2.5, 0.0], [1.49, 0.0]])
    d = euc2d_matrix(points)
    assert d[0, 1] == 3 and d[0, 2] == 1 and d[1, 2] == 1


def test_tsplib_reader_errors_name_the_file(tmp_path: Path) -> None:
    bad = tmp_path / "geo.tsp"
    bad.write_text("NAME: geo\nTYPE: TSP\nEDGE_WEIGHT_TYPE: GEO\nNODE_COORD_SECTION\n1 0 0\nEOF\n")
    with pytest.raises(TsplibFormatError, match=r"geo\.tsp.*only EUC_2D"):
        read_tsp(bad)
    tour = tmp_path / "x.tour"
    tour.write_text("NAME : x\nTYPE : TOUR\nDIMENSION : 3\nTOUR_SECTION\n1\n3\n3\n-1\nEOF\n")
    with pytest.raises(TsplibFormatError, match="permutation"):
        read_tour(tour)
    good = tmp_path / "y.tour"
    good.write_text("NAME : y\nTYPE : TOUR\nDIMENSION : 3\nTOUR_SECTION\n1\n3\n2\n-1\nEOF\n")
    np.testing.assert_array_equal(read_tour(good), [0, 2, 1])
