"""``lawnmower``: the straight-line patrol of base case 1 (5.7.2, Fig. 5.8).

Back and forth along parallel lanes two FOV radii apart, then back up the same lanes, so the
circuit closes. It ignores every estimate. The thesis smooths the turns with its OCP; here the
line-of-sight autopilot flies them (lanes 400 m apart leave room for the 212 m U-turn). Several
UAVs fly it one band of the area each (:mod:`planners.baselines.lanes`)."""

from __future__ import annotations

from typing import ClassVar

from planners.baselines.factories import LAWNMOWER
from planners.baselines.lanes import LanePatrolPlanner, lane_xs, lane_ys
from planners.baselines.params import LawnmowerParams
from sat_replay.types import Area, Waypoint


def lawnmower_circuit(area: Area, spacing_m: float, inset_m: float) -> list[Waypoint]:
    ys = lane_ys(area, spacing_m)
    x0, x1 = lane_xs(area, inset_m)
    down: list[Waypoint] = []
    for i, y in enumerate(ys):
        a, b = (x0, x1) if i % 2 == 0 else (x1, x0)
        down += [Waypoint(a, y), Waypoint(b, y)]
    # the way back up flies the lanes in the other direction, closing the circuit
    up: list[Waypoint] = []
    for i, y in reversed(list(enumerate(ys))):
        a, b = (x0, x1) if (i + len(ys)) % 2 == 1 else (x1, x0)
        up += [Waypoint(a, y), Waypoint(b, y)]
    return down + up


class LawnmowerPlanner(LanePatrolPlanner, factory=LAWNMOWER):
    Params: ClassVar[type[LawnmowerParams]] = LawnmowerParams
    circuit = staticmethod(lawnmower_circuit)
