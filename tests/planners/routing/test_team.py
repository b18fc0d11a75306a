"""The team prize-collecting problem (several vehicles, legs through their objects, shared
cells, caps) solved by branch-and-cut, against brute force and OR-Tools CP-SAT."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from planners.routing.team.branch_cut import solve_team
from planners.routing.team.problem import Route, is_feasible, route_lengths, team_problem
from planners.sat.blocks import Blocks
from sat_replay.types import Area
from tests.support.cpsat_team import brute_team, cpsat_team, random_team

TINY = [(seed, 1 + seed % 2, seed % 3, 3 + seed % 3) for seed in range(12)]


@pytest.mark.parametrize(("seed", "m", "r", "c"), TINY, ids=[f"s{t[0]}" for t in TINY])
def test_tiny_instances_match_brute_force(seed: int, m: int, r: int, c: int) -> None:
    problem = random_team(seed, m, r, c)
    best = brute_team(problem)
    for heuristics in (True, False):
        got = solve_team(problem, heuristics=heuristics)
        assert got.status == "optimal"
        assert got.prize == pytest.approx(best, abs=1e-9)
        assert is_feasible(problem, got.paths)


MEDIUM = [(seed, 1 + seed % 3, seed % 4, 10 + 2 * (seed % 4)) for seed in range(8)]


@pytest.mark.parametrize(("seed", "m", "r", "c"), MEDIUM, ids=[f"s{t[0]}" for t in MEDIUM])
def test_medium_instances_match_cp_sat(seed: int, m: int, r: int, c: int) -> None:
    pytest.importorskip("ortools")
    problem = random_team(100 + seed, m, r, c, side_m=2000.0)
    prize, status, _ = cpsat_team(problem, time_limit_s=120.0)
    assert status == "OPTIMAL"
    got = solve_team(problem)
    assert got.status == "optimal"
    assert got.prize == pytest.approx(prize, abs=1e-5)  # CP-SAT's integer millionths


def test_caps_are_kept_and_each_cell_is_used_once() -> None:
    problem = random_team(7, 3, 4, 14, side_m=2000.0)
    got = solve_team(problem)
    lengths = route_lengths(problem, got.paths)
    for ids, cap in problem.caps():
        assert sum(lengths[i] for i in ids) <= cap + 1e-6
    inner = [n for leg, p in zip(problem.legs, got.paths, strict=True) for n in p[1:] if n >= 7]
    assert len(inner) == len(set(inner))
    # every object is reached by its own vehicle, in the given order
    for route in problem.routes:
        legs = [i for i, leg in enumerate(problem.legs) if leg.vehicle == route.vehicle]
        ends = [got.paths[i][-1] for i in legs[:-1]]
        assert ends == [problem.n_uavs + o for o in route.objects]


def test_node_limit_stops_deterministically_with_a_valid_answer() -> None:
    problem = random_team(3, 2, 2, 18, side_m=2000.0)
    a = solve_team(problem, max_nodes=2)
    b = solve_team(problem, max_nodes=2)
    assert a.paths == b.paths and a.status == b.status
    assert a.status in ("optimal", "node_limit") and is_feasible(problem, a.paths)
    assert a.prize <= a.bound + 1e-9


@pytest.mark.slow
@pytest.mark.parametrize("uavs", [1, 3])
def test_table_5_1_size_is_solved_exactly(uavs: int) -> None:
    """88 map cells (2200 x 1600 m, cells of one FOV radius), 5 objects, 200 s routes."""
    area = Area(0.0, 0.0, 2200.0, 1600.0, wrap=True)
    cells = Blocks.for_area(area, 100.0, 1).centres_m  # 11 x 8 cells of 200 m
    rng = np.random.default_rng(5)
    uav = rng.uniform(0, 1600, (uavs, 2))
    obj = rng.uniform(0, 1600, (5, 2))
    owners = np.arange(5) % uavs
    routes = []
    for k in range(uavs):
        objs = tuple(int(i) for i in np.flatnonzero(owners == k))
        stops = [uav[k], *obj[list(objs)]]
        straight = np.cumsum([np.hypot(*(b - a)) for a, b in itertools.pairwise(stops)])
        caps = [*(22.0 * (100.0 + 20.0 * j) for j in range(len(objs))), 4400.0]
        caps = np.maximum(caps, np.r_[straight, straight[-1] if objs else 0.0])
        routes.append(Route(k, objs, tuple(np.maximum.accumulate(caps).tolist())))
    problem = team_problem(uav, obj, list(range(5)), cells, rng.uniform(0.01, 0.06, 88), routes)
    got = solve_team(problem, time_limit_s=600.0)
    assert got.status == "optimal" and is_feasible(problem, got.paths)
