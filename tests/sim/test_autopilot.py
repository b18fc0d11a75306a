"""The line-of-sight autopilot flies waypoints and loiters, within the turn-rate limit."""

from __future__ import annotations

import math

import numpy as np

from sat_replay.models.uav import DubinsUav
from sat_replay.sim.autopilot import LosAutopilot
from sat_replay.types import UavPlan, Waypoint


def fly(plan: UavPlan, seconds: float, dt: float = 0.1):
    uav = DubinsUav(0, 0.0, 0.0, 0.0, 22.0, 22.0 / 105.8)
    pilot = LosAutopilot(
        0, lookahead_m=160.0, acceptance_m=50.0, loiter_radius_m=130.0, speed_mps=22.0
    )
    pilot.set_plan(plan, uav.x_m, uav.y_m)
    track, events = [], []
    for k in range(round(seconds / dt)):
        u, ev = pilot.command(k * dt, uav.x_m, uav.y_m, uav.heading_rad)
        events += [(k * dt, e) for e in ev]
        uav.step(dt, u)
        track.append((uav.x_m, uav.y_m, uav.turn_rate_rps))
    return np.array(track), events, pilot


def test_square_of_waypoints_is_flown_in_order() -> None:
    wps = (Waypoint(1000, 0), Waypoint(1000, 1000), Waypoint(0, 1000), Waypoint(0, 0))
    track, events, pilot = fly(UavPlan(0, wps), 400.0)
    reached = [e.index for _, e in events if e.name == "waypoint_reached"]
    assert reached == [0, 1, 2, 3]
    assert any(e.name == "plan_exhausted" for _, e in events)
    assert pilot.idle
    assert np.abs(track[:, 2]).max() <= 22.0 / 105.8 + 1e-12
    # each waypoint was passed close by (acceptance or overshoot within a turn radius)
    for wp in wps:
        d = np.hypot(track[:, 0] - wp.x_m, track[:, 1] - wp.y_m).min()
        assert d < 120.0


def test_straight_leg_converges_onto_the_line() -> None:
    track, _, _ = fly(UavPlan(0, (Waypoint(3000, 300),)), 100.0)
    # after converging, the cross-track error to the line from (0,0) to (3000,300) is small
    x, y = track[-200:, 0], track[-200:, 1]
    e = np.abs(-x * math.sin(math.atan2(300, 3000)) + y * math.cos(math.atan2(300, 3000)))
    assert e.max() < 5.0


def test_loiter_circles_the_point_for_the_given_time() -> None:
    track, events, _ = fly(UavPlan(0, (Waypoint(800, 0, loiter_s=60.0, target_id=3),)), 200.0)
    names = [(round(t, 1), e.name, e.target_id) for t, e in events]
    started = next(t for t, n, _ in names if n == "loiter_started")
    finished = next(t for t, n, _ in names if n == "loiter_finished")
    assert finished - started == 60.0 or abs(finished - started - 60.0) < 0.15
    assert all(tid == 3 for _, n, tid in names if n.startswith("loiter"))
    # in the second half of the loiter the UAV is on the 130 m circle
    k0, k1 = round((started + 30) / 0.1), round(finished / 0.1)
    r = np.hypot(track[k0:k1, 0] - 800, track[k0:k1, 1])
    assert np.abs(r - 130.0).max() < 5.0
