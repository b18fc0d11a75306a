"""The ``sat`` 2 planner's mPCTSP: (5.24) for several UAVs, on paths from the UAVs.

Each UAV's route starts at its position, meets its due object nodes in the order
:mod:`planners.sat.sequence` chose, and may pass through search blocks (:mod:`planners.sat.
blocks`, prize: the belief's mass) before, between and after them; every block at most once
over all UAVs. Each UAV has one distance budget per object, U t_ideal (reach it by its
deadline, the object node sitting where its estimate will be then, 5.6.1), and one for the
route, U times the routing horizon; a budget shorter than flying straight to the objects is
raised to that (the thesis's (5.33) does the same for one object: max(U t_ideal, distance)),
so the problem is always feasible. Solved exactly by branch-and-cut
(:mod:`planners.routing.team`), warm-started from the previous replan's routes.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from planners.geometry.dubins import dubins_distances_to_points
from planners.routing.team.branch_cut import solve_team
from planners.routing.team.problem import NodeKey, Route, TeamProblem, TeamSolution, team_problem
from planners.sat.nodes import ObjectNode
from planners.sat.sequence import ObjectSequence


@dataclass(frozen=True, eq=False)
class RoutePlan:
    """Per UAV (in the order given) its route as node keys after the UAV, the problem and the
    solver's answer."""

    keys: tuple[tuple[NodeKey, ...], ...]
    problem: TeamProblem
    solution: TeamSolution


def route_problem(
    uav_poses: np.ndarray,
    objects: Sequence[ObjectNode],
    sequences: Sequence[ObjectSequence],
    block_xy_m: np.ndarray,
    prizes: np.ndarray,
    speed_mps: float,
    horizon_s: float,
    turn_radius_m: float = 0.0,
) -> TeamProblem:
    """The problem of the module docstring; ``sequences[k]`` orders UAV k's objects (indices
    into ``objects``); ``uav_poses`` (m, 3). With ``turn_radius_m`` > 0 a UAV's first hop is
    the Dubins length from its pose (heading free, as chapter 3 times a UAV's first visit), so
    a route that starts behind the UAV pays for turning round."""
    poses = np.asarray(uav_poses, dtype=float).reshape(-1, 3)
    uavs = poses[:, :2]
    obj_xy = np.array([o.ideal_m for o in objects]).reshape(-1, 2)
    targets = np.concatenate([obj_xy, np.asarray(block_xy_m, dtype=float).reshape(-1, 2)])
    first = None
    if turn_radius_m > 0.0:
        first = np.array([dubins_distances_to_points(p, targets, turn_radius_m) for p in poses])
    routes = []
    for k, seq in enumerate(sequences):
        stops = [uavs[k]] + [obj_xy[i] for i in seq.order]
        hops = [float(np.hypot(*(b - a))) for a, b in itertools.pairwise(stops)]
        if first is not None and seq.order:
            hops[0] = float(first[k, seq.order[0]])
        straight = np.cumsum([0.0, *hops])
        caps = [
            max(speed_mps * objects[i].t_ideal_s, straight[j + 1]) for j, i in enumerate(seq.order)
        ]
        caps.append(max(speed_mps * horizon_s, straight[-1]))
        routes.append(Route(k, tuple(seq.order), tuple(np.maximum.accumulate(caps).tolist())))
    ids = [o.target_id for o in objects]
    return team_problem(uavs, obj_xy, ids, block_xy_m, prizes, routes, first)


def solve_routes(
    problem: TeamProblem,
    time_limit_s: float,
    warm: Sequence[Sequence[NodeKey]] | None = None,
    rel_gap: float = 0.0,
    max_nodes: int | None = None,
) -> RoutePlan:
    """Solve, then read each UAV's route back as keys (the warm start is given as keys too)."""
    index = {k: i for i, k in enumerate(problem.keys)}
    seed = [[index[k] for k in keys if k in index] for keys in warm] if warm else None
    solution = solve_team(problem, time_limit_s, seed, rel_gap=rel_gap, max_nodes=max_nodes)
    per_uav: list[list[NodeKey]] = [[] for _ in range(problem.n_uavs)]
    for leg, path in zip(problem.legs, solution.paths, strict=False):
        per_uav[leg.vehicle] += [problem.keys[i] for i in path[1:]]
    return RoutePlan(tuple(tuple(k) for k in per_uav), problem, solution)
