"""``loop``: the looping patrol of base case 2 (5.7.2, Fig. 5.9).

Choice (the figure is lost in the text): the lanes of the straight-line patrol are paired into
racetrack loops, lane i flown east and lane i + n/2 flown west, loop after loop. Every turn then
spans half the area's height instead of one lane, so the UAV never needs a tight U-turn and keeps
its sensor on new ground; the thesis reports this pattern does slightly better than base case 1.
Several UAVs fly it one band of the area each (:mod:`planners.baselines.lanes`).
"""

from __future__ import annotations

import math
from typing import ClassVar

from planners.baselines.factories import LOOP
from planners.baselines.lanes import LanePatrolPlanner, lane_xs, lane_ys
from planners.baselines.params import LoopParams
from sat_replay.types import Area, Waypoint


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


class LoopPlanner(LanePatrolPlanner, factory=LOOP):
    Params: ClassVar[type[LoopParams]] = LoopParams
    circuit = staticmethod(loop_circuit)
