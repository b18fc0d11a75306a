"""An outside exact solver for the team prize-collecting problem
(:mod:`planners.routing.team.problem`): OR-Tools CP-SAT, and brute force for tiny instances.

CP-SAT: one ``AddCircuit`` per leg over its start, its end (or a zero-cost dummy that ends the
open leg) and its cells; a cell left out takes its self-loop. A fixed leg is closed by the
arc end -> start, the open one by the arcs cell -> dummy -> start (and start -> dummy when it
is empty). Each cell is visited by at most one leg; each cap is a linear row over the legs'
arcs. Lengths are integer millimetres (each arc rounded to the nearest), prizes integer
millionths, so the optimum agrees with the real one to within those roundings.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from planners.routing.team.problem import TeamProblem

MM = 1000.0
PRIZE_SCALE = 1e6
CAP_SLACK_MM = 50
"""The caps are widened by 5 cm, more than the arcs' rounding can add up to, so a route at a
cap stays feasible (a cap is often exactly the length of flying the objects alone)."""


def cpsat_team(problem: TeamProblem, time_limit_s: float = 60.0, workers: int = 1):
    """(optimal prize, status name, wall seconds) by CP-SAT."""
    from ortools.sat.python import cp_model

    model = cp_model.CpModel()
    visits: dict[int, list] = {}
    lengths = []
    objective = []
    for leg in problem.legs:
        real = [k for k in range(leg.n) if k != leg.dummy]
        index = {k: i for i, k in enumerate(real)}
        dummy = len(real) if leg.open_end else None
        arcs, length = [], []
        for a in real:
            for b in real:
                if a != b and math.isfinite(leg.cost[a, b]) and not (leg.open_end and b == 0):
                    if not leg.open_end and a == 1 and b == 0:
                        continue
                    lit = model.NewBoolVar("")
                    arcs.append((index[a], index[b], lit))
                    length.append((lit, round(leg.cost[a, b] * MM)))
        if leg.open_end:
            assert dummy is not None
            back = model.NewBoolVar("")
            arcs.append((dummy, index[0], back))
            model.Add(back == 1)
            for k in real:
                arcs.append((index[k], dummy, model.NewBoolVar("")))
        else:
            close = model.NewBoolVar("")
            arcs.append((index[1], index[0], close))
            model.Add(close == 1)
        for k in leg.cells.tolist():
            skip = model.NewBoolVar("")
            arcs.append((index[k], index[k], skip))
            node = int(leg.nodes[k])
            visits.setdefault(node, []).append(skip.Not())
            objective.append((skip.Not(), round(problem.prize[node] * PRIZE_SCALE)))
        model.AddCircuit(arcs)
        lengths.append(length)
    for lits in visits.values():
        model.Add(sum(lits) <= 1)
    for ids, cap in problem.caps():
        terms = [lit * c for i in ids for lit, c in lengths[i]]
        model.Add(sum(terms) <= math.floor(cap * MM) + CAP_SLACK_MM)
    model.Maximize(sum(lit * c for lit, c in objective))
    solver = cp_model.CpSolver()
    solver.parameters.max_time_in_seconds = time_limit_s
    solver.parameters.num_workers = workers
    status = solver.Solve(model)
    prize = solver.ObjectiveValue() / PRIZE_SCALE if status in (2, 4) else math.nan
    return prize, solver.StatusName(status), solver.WallTime()


def brute_team(problem: TeamProblem) -> float:
    """The optimal prize by trying every assignment of the cells to the legs (or none) and the
    shortest order of each leg's share; tiny instances only."""
    cells = list(range(problem.n_uavs + problem.n_objects, problem.n))
    legs = problem.legs
    allowed = [set(leg.nodes[leg.cells].tolist()) for leg in legs]
    shortest: dict[tuple[int, tuple[int, ...]], float] = {}

    def length(li: int, share: tuple[int, ...]) -> float:
        key = (li, share)
        if key not in shortest:
            leg = legs[li]
            start = int(leg.nodes[0])
            end = None if leg.open_end else int(leg.nodes[1])
            best = math.inf
            for perm in itertools.permutations(share):
                seq = [start, *perm] + ([end] if end is not None else [])
                best = min(best, float(sum(problem.d[a, b] for a, b in itertools.pairwise(seq))))
            shortest[key] = best
        return shortest[key]

    caps = problem.caps()
    best = 0.0
    for assign in itertools.product(range(len(legs) + 1), repeat=len(cells)):
        shares = [
            tuple(c for c, a in zip(cells, assign, strict=True) if a == li)
            for li in range(len(legs))
        ]
        if any(not set(s) <= allowed[li] for li, s in enumerate(shares)):
            continue
        lens = [length(li, s) for li, s in enumerate(shares)]
        if all(sum(lens[i] for i in ids) <= cap + 1e-6 for ids, cap in caps):
            best = max(best, float(sum(problem.prize[list(s)].sum() for s in shares if s)))
    return best


def random_team(seed: int, m: int, r: int, c: int, side_m: float = 1000.0) -> TeamProblem:
    """A random instance: ``m`` vehicles, ``r`` objects split among them, ``c`` cells."""
    from planners.routing.team.problem import Route, team_problem

    rng = np.random.default_rng(seed)
    uav = rng.uniform(0, side_m, (m, 2))
    obj = rng.uniform(0, side_m, (r, 2))
    cells = rng.uniform(0, side_m, (c, 2))
    owners = rng.integers(0, m, r)
    routes = []
    for k in range(m):
        objs = tuple(int(i) for i in np.flatnonzero(owners == k))
        stops = [uav[k]] + [obj[i] for i in objs]
        direct = np.cumsum(
            [0.0] + [float(np.hypot(*(b - a))) for a, b in itertools.pairwise(stops)]
        )
        caps = [direct[j + 1] + rng.uniform(0, 0.8 * side_m) for j in range(len(objs))]
        caps.append(direct[-1] + rng.uniform(0.2, 1.5) * side_m)
        routes.append(Route(k, objs, tuple(np.maximum.accumulate(caps).tolist())))
    return team_problem(uav, obj, list(range(r)), cells, rng.uniform(0.1, 1.0, c), routes)
