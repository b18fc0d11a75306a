"""The patrol base cases (5.7.2): one fixed circuit of lanes per UAV's band, flown from its nearest
point, named by its entry point."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest

from planners.base import LazyFactory, Planner
from planners.baselines.factories import LAWNMOWER, LOOP
from planners.baselines.lanes import LanePatrolPlanner, bands
from planners.baselines.lawnmower import LawnmowerPlanner, lawnmower_circuit
from planners.baselines.loop import LoopPlanner, loop_circuit
from sat_replay.types import Area, UavState, Waypoint, WorldSnapshot
from tests.support.snapshots import snapshot_models

AREA = Area(0.0, 0.0, 2200.0, 1600.0, wrap=True)
FOV_M = 200.0
Circuit = Callable[[Area, float, float], list[Waypoint]]
PATROLS = [(LawnmowerPlanner, LAWNMOWER, lawnmower_circuit), (LoopPlanner, LOOP, loop_circuit)]


def snapshot(*uavs: UavState) -> WorldSnapshot:
    return WorldSnapshot(10.0, uavs, (), (), None, AREA, **snapshot_models(fov_radius_m=FOV_M))


@pytest.mark.parametrize(
    ("planner_class", "factory", "circuit"), PATROLS, ids=["lawnmower", "loop"]
)
def test_patrol_flies_its_circuit_from_the_nearest_point(
    planner_class: type[LanePatrolPlanner], factory: LazyFactory, circuit: Circuit
) -> None:
    planner = planner_class(planner_class.Params(), np.random.default_rng(0))
    assert isinstance(planner, Planner)
    assert (planner.name, planner.version, planner.description, planner.oracle) == (
        factory.name,
        factory.version,
        factory.description,
        False,
    )
    assert planner.replan_period_s == math.inf and not planner.replan_on
    uavs = (UavState(0, 0.0, 150.0, 200.0, 0.0, 22.0), UavState(1, 0.0, 2000.0, 1400.0, 0.0, 22.0))
    plan = planner.plan(snapshot(*uavs))
    for uav, band, uav_plan in zip(uavs, bands(AREA, len(uavs)), plan.uavs, strict=True):
        lanes = planner_class.circuit(band, 2 * FOV_M, FOV_M)  # the defaults: 0 means from the FOV
        assert lanes == circuit(band, 2 * FOV_M, FOV_M)
        points = list(uav_plan.waypoints)
        start = lanes.index(points[0])
        assert points == lanes[start:] + lanes[:start]
        nearest = min(math.hypot(p.x_m - uav.x_m, p.y_m - uav.y_m) for p in lanes)
        assert math.hypot(points[0].x_m - uav.x_m, points[0].y_m - uav.y_m) == nearest
    assert (plan.planner, plan.version, plan.stats.status) == (
        factory.name,
        factory.version,
        "heuristic",
    )


def test_lawnmower_lanes_are_two_fov_radii_apart_and_inset_by_one() -> None:
    points = lawnmower_circuit(AREA, 2 * FOV_M, FOV_M)
    ys = sorted({p.y_m for p in points})
    assert np.allclose(np.diff(ys), 2 * FOV_M) and ys[0] == pytest.approx(FOV_M)
    assert {p.x_m for p in points} == {FOV_M, AREA.x_max_m - FOV_M}
