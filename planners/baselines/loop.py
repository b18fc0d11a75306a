"""``loop``: the looping patrol of base case 2 (5.7.2, Fig. 5.9).

Choice (the figure is lost in the text): the lanes of the straight-line patrol are paired into
racetrack loops, lane i flown east and lane i + n/2 flown west, loop after loop. Every turn then
spans half the area's height instead of one lane, so the UAV never needs a tight U-turn and keeps
its sensor on new ground; the thesis reports this pattern does slightly better than base case 1.
Several UAVs fly it one band of the area each (:mod:`planners.baselines.lanes`).
"""

from __future__ import annotations

import math
import time
from typing import ClassVar

import numpy as np

from planners.baselines.factories import LOOP
from planners.baselines.lanes import circuit_plan, lane_xs, lane_ys
from planners.baselines.params import LoopParams
from sat_replay.types import Area, Plan, Waypoint, WorldSnapshot


def loop_circuit(area: Area, spacing_m: float, inset_m: float) -> list[Waypoint]:
    ys = lane_ys(area, spacing_m)
    x0, x1 = lane_xs(area, inset_m)
    half = math.ceil(len(ys) / 2)
    circuit: list[Waypoint] = []
    for i in range(half):
        east = ys[i]
        west = ys[i + half] if i + half < len(ys) else ys[-1 - i]
        circuit += [Waypoint(x0, east), Waypoint(x1, east), Waypoint(x1, west), Waypoint(x0, west)]
    return circuit


class LoopPlanner:
    name = LOOP.name
    version = LOOP.version
    description = LOOP.description
    oracle = LOOP.oracle
    Params: ClassVar[type[LoopParams]] = LoopParams

    def __init__(self, params: LoopParams, rng: np.random.Generator) -> None:
        self.params = params
        self.replan_period_s = math.inf
        self.replan_on: frozenset[str] = frozenset()

    def plan(self, snapshot: WorldSnapshot) -> Plan:
        started = time.perf_counter()
        fov = snapshot.sensor.fov_radius_m
        spacing = self.params.lane_spacing_m or 2 * fov
        inset = self.params.inset_m or fov
        return circuit_plan(
            snapshot,
            self.name,
            self.version,
            lambda band: loop_circuit(band, spacing, inset),
            started,
        )
