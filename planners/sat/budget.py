"""The distance limit d_max of the mPCTSP (5.33).

    d_max = max(U t_ideal(1), |UAV_pos - xi_p(1)|)          if n_object = 1
    d_max = d_tsp + 1.5 U max(0, c3_avg(TSP))                 otherwise

xi_p(1) is object 1's position at t_ideal(1); d_tsp the length of the TSP cycle over the object
nodes at their t_ideal positions (solved exactly, :func:`planners.routing.tsp.solve.solve_tsp`).

Reading of c3_avg (the thesis's words: "the traverse cost from equation (5.26c) for the TSP
solution of the objects divided by the number of objects"): (5.26c) is a sum of *squared* time
errors, s^2, which neither needs the max(0, .) nor gives metres when multiplied by a speed. The
reading that fits both is the signed mean slack, c3_avg = (1/n) sum_i (t_ideal(i) - t_k), the
time by which the UAV arrives early on average when it flies the TSP cycle by the traversal
(5.26) picks: U times the slack is the distance it can spend on cells, 1.5 U slack with the
thesis's factor, and nothing when it arrives late. d_max >= d_tsp, so the cycle through the
objects alone is always feasible, as the thesis notes.

No object (pure search, not in the thesis): d_max = U t_search, the distance flown in the
planner's search horizon.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from planners.routing.tsp.solve import solve_tsp
from planners.sat.nodes import ObjectNode
from planners.sat.traversal import MovingNode, best_traversal
from sat_replay.types import Area

SLACK_FACTOR = 1.5
"""The 1.5 of (5.33)."""


@dataclass(frozen=True)
class Budget:
    """d_max in metres and what it came from: the TSP length ``d_tsp_m`` and order over the
    object nodes (empty for fewer than two objects), and the mean slack ``slack_s``."""

    d_max_m: float
    d_tsp_m: float = 0.0
    tsp_order: tuple[int, ...] = ()
    slack_s: float = 0.0


def moving_nodes(objects: Sequence[ObjectNode]) -> list[MovingNode]:
    return [
        MovingNode(("object", o.target_id), o.position_m, o.velocity_mps, o.t_ideal_s)
        for o in objects
    ]


def object_tsp(objects: Sequence[ObjectNode]) -> tuple[float, tuple[int, ...]]:
    """Length and order of the shortest cycle through the object nodes' t_ideal positions."""
    xy = np.array([o.ideal_m for o in objects])
    if xy.shape[0] == 2:
        return 2.0 * float(np.hypot(*(xy[1] - xy[0]))), (0, 1)
    result = solve_tsp(xy)
    return float(result.length), tuple(int(i) for i in result.tour)


def distance_limit(
    uav_pose: tuple[float, float, float],
    objects: Sequence[ObjectNode],
    speed_mps: float,
    search_horizon_s: float,
    area: Area | None = None,
    eta_m: float = 0.0,
) -> Budget:
    """d_max of (5.33) (module docstring), in metres."""
    if not objects:
        return Budget(speed_mps * search_horizon_s)
    if len(objects) == 1:
        o = objects[0]
        direct = float(np.hypot(*(o.ideal_m - np.asarray(uav_pose[:2]))))
        return Budget(max(speed_mps * o.t_ideal_s, direct))  # (5.33), n_object = 1
    d_tsp, order = object_tsp(objects)
    cycle = [moving_nodes(objects)[i] for i in order]
    trav = best_traversal(uav_pose, cycle, speed_mps, area, eta_m)
    slack = float(
        np.mean([cycle[i].t_ideal_s - t for i, t in zip(trav.order, trav.times_s, strict=True)])
    )
    d_max = d_tsp + SLACK_FACTOR * speed_mps * max(0.0, slack)  # (5.33), n_object > 1
    return Budget(d_max, d_tsp, order, slack)
