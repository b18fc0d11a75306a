"""A plan as a mission, for ArduPilot (home at item 0) and PX4: the items, their order, loiters
and the final hold, and the path of a plan without waypoints."""

from __future__ import annotations

import pytest

from sat_replay.geodesy import LocalProjection
from sat_replay.live.guidance import (
    ARDUPILOT,
    MAV_CMD_NAV_LOITER_TIME,
    MAV_CMD_NAV_LOITER_UNLIM,
    MAV_CMD_NAV_WAYPOINT,
    MAX_WAYPOINTS,
    PX4,
    Flavour,
    build_mission,
    plan_waypoints,
)
from sat_replay.types import GeoOrigin, UavPlan, Waypoint

PROJECTION = LocalProjection(GeoOrigin(78.9235, 11.909))
WAYPOINTS = (Waypoint(628.0, -16.0, 30.0, 1), Waypoint(2000.0, 50.0, 0.0, 3))


@pytest.mark.parametrize("flavour", [ARDUPILOT, PX4], ids=["ardupilot", "px4"])
def test_items_of_a_plan(flavour: Flavour) -> None:
    items = build_mission(WAYPOINTS, PROJECTION, 100.0, 126.0, flavour)
    kinds = [(i.kind, i.command) for i in items]
    plan_items = [
        ("waypoint", MAV_CMD_NAV_WAYPOINT),
        ("loiter", MAV_CMD_NAV_LOITER_TIME),
        ("waypoint", MAV_CMD_NAV_WAYPOINT),
        ("hold", MAV_CMD_NAV_LOITER_UNLIM),
    ]
    assert kinds == ([("home", MAV_CMD_NAV_WAYPOINT)] if flavour is ARDUPILOT else []) + plan_items
    assert [i.seq for i in items] == list(range(len(items)))
    assert items[flavour.first_seq].kind == "waypoint"
    loiter = next(i for i in items if i.kind == "loiter")
    assert loiter.params[0] == 30.0 and loiter.params[2] == -126.0  # counter-clockwise
    assert (loiter.latitude_e7, loiter.longitude_e7) == (
        items[flavour.first_seq].latitude_e7,
        items[flavour.first_seq].longitude_e7,
    )
    assert all(i.alt_m == 100.0 for i in items if i.kind != "home")
    x, y = PROJECTION.to_local(items[-1].latitude_e7 * 1e-7, items[-1].longitude_e7 * 1e-7)
    assert (float(x), float(y)) == pytest.approx((2000.0, 50.0), abs=0.02)  # 1e-7 deg: ~1 cm


def test_a_path_without_waypoints_is_flown_point_by_point() -> None:
    path = tuple((float(k), 0.0) for k in range(MAX_WAYPOINTS + 20))
    waypoints = plan_waypoints(UavPlan(1, (), path))
    assert len(waypoints) == MAX_WAYPOINTS and waypoints[3] == Waypoint(3.0, 0.0)
    assert plan_waypoints(UavPlan(1, WAYPOINTS, path)) == WAYPOINTS
