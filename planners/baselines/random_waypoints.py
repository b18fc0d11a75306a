"""``random``: random waypoints, base case 3 (5.7.2).

The UAV flies to a waypoint drawn uniformly in the area and gets a new one when it arrives or
after 50 s of trying (the thesis found 50 s best). Draws come from the planner's own generator,
seeded from the mission, so the world never depends on them."""

from __future__ import annotations

import time
from typing import ClassVar

import numpy as np

from planners.baselines.factories import RANDOM
from planners.baselines.params import RandomParams
from sat_replay.types import Plan, SolverStats, UavPlan, Waypoint, WorldSnapshot


class RandomWaypointPlanner:
    name = RANDOM.name
    version = RANDOM.version
    description = RANDOM.description
    oracle = RANDOM.oracle
    Params: ClassVar[type[RandomParams]] = RandomParams

    def __init__(self, params: RandomParams, rng: np.random.Generator) -> None:
        self.params = params
        self.rng = rng
        self.replan_period_s = params.give_up_s
        self.replan_on = frozenset({"waypoint_reached"})

    def plan(self, snapshot: WorldSnapshot) -> Plan:
        started = time.perf_counter()
        area = snapshot.area
        uavs = []
        for uav in snapshot.uavs:
            x = float(self.rng.uniform(area.x_min_m, area.x_max_m))
            y = float(self.rng.uniform(area.y_min_m, area.y_max_m))
            uavs.append(UavPlan(uav.uav_id, (Waypoint(x, y),)))
        stats = SolverStats("heuristic", wall_s=time.perf_counter() - started)
        return Plan(snapshot.t_s, self.name, self.version, tuple(uavs), stats)
