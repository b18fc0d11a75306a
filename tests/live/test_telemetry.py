"""MAVLink telemetry -> states, fixes and events, on packets built and parsed by pymavlink: the
heading's sources, the online fix checks, the events of heartbeats and texts."""

from __future__ import annotations

import math
import os
from typing import Any

import pytest

from sat_replay.geodesy import LocalProjection
from sat_replay.live.telemetry import FixFilter, PositionFix, Telemetry, good_first_fix
from sat_replay.types import GeoOrigin

os.environ.setdefault("MAVLINK20", "1")
from pymavlink.dialects.v20 import ardupilotmega as mavlink

ORIGIN = GeoOrigin(63.43, 10.39, 0.0)


def packet(system_id: int, kind: str, *fields: Any) -> Any:
    """A packet as a vehicle sends it, parsed back as a ground station receives it."""
    sender = mavlink.MAVLink(None, srcSystem=system_id, srcComponent=1)
    data = getattr(sender, f"{kind}_encode")(*fields).pack(sender)
    (message,) = mavlink.MAVLink(None).parse_buffer(data)
    return message


def heartbeat(system_id: int = 1, mode: int = 5, armed: bool = True) -> Any:
    return packet(system_id, "heartbeat", 1, 3, 1 | (128 if armed else 0), mode, 4, 3)


def position(boot_ms: int, lat: float, lon: float, hdg_cdeg: int = 9000, north_cms: int = 0,
             east_cms: int = 2200, system_id: int = 1) -> Any:  # fmt: skip
    return packet(
        system_id, "global_position_int", boot_ms, round(lat * 1e7), round(lon * 1e7),
        100_000, 100_000, north_cms, east_cms, 0, hdg_cdeg,
    )  # fmt: skip


def fix(boot_s: float, lat: float, lon: float) -> PositionFix:
    return PositionFix(0.0, boot_s, lat, lon, 0.0, 20.0, 0.0, 0.0, 20.0)


@pytest.fixture
def telemetry() -> Telemetry:
    t = Telemetry(LocalProjection(ORIGIN))
    t.handle(0.0, heartbeat())
    return t


def test_a_position_becomes_a_state_and_its_own_fix(telemetry: Telemetry) -> None:
    telemetry.handle(0.1, position(1000, ORIGIN.latitude_deg, ORIGIN.longitude_deg + 0.001))
    step = telemetry.take()
    (state,) = step.states
    (geo,) = step.fixes
    assert state.uav_id == 1 and state.t_s == 0.1
    assert state.x_m == pytest.approx(0.001 * 111_320 * math.cos(math.radians(63.43)), rel=3e-3)
    assert abs(state.y_m) < 1.0 and state.speed_mps == pytest.approx(22.0)
    assert geo.longitude_deg == pytest.approx(ORIGIN.longitude_deg + 0.001, abs=1e-9)
    assert geo.altitude_m == 100.0
    assert state.heading_rad == pytest.approx(0.0, abs=0.01)  # hdg 90 deg: grid east


def test_attitude_gives_heading_and_turn_rate_while_fresh(telemetry: Telemetry) -> None:
    telemetry.handle(1.0, packet(1, "attitude", 1000, 0.0, 0.0, math.pi, 0.0, 0.0, 0.2))
    telemetry.handle(1.1, position(1100, ORIGIN.latitude_deg, ORIGIN.longitude_deg))
    telemetry.handle(2.5, position(2500, ORIGIN.latitude_deg, ORIGIN.longitude_deg + 1e-4))
    fresh, stale = telemetry.take().states
    assert abs(abs(fresh.heading_rad) - math.pi / 2) < 0.01  # yaw south: heading -pi/2
    assert fresh.turn_rate_rps == pytest.approx(-0.2)  # a clockwise bearing rate
    assert stale.heading_rad == pytest.approx(0.0, abs=0.01) and stale.turn_rate_rps == 0.0


def test_events_of_modes_arming_texts_and_other_systems(telemetry: Telemetry) -> None:
    telemetry.handle(1.0, heartbeat(mode=10))
    telemetry.handle(2.0, heartbeat(mode=10, armed=False))
    telemetry.handle(3.0, packet(1, "statustext", 2, b"EKF failsafe"))
    telemetry.handle(4.0, packet(255, "heartbeat", 6, 8, 0, 0, 4, 3))  # a ground station
    telemetry.handle(4.1, position(1000, 60.0, 10.0, system_id=255))
    step = telemetry.take()
    names = [(e.name, e.message, e.level) for e in step.events]
    assert names[0][0] == "vehicle" and "mode FBWA" in names[0][1]
    assert ("flight_mode", "uav 1: AUTO (mode 10)", "info") in names
    assert ("arming", "uav 1 disarmed", "info") in names
    assert ("autopilot_text", "uav 1: EKF failsafe", "error") in names
    assert not step.states and set(telemetry.vehicles) == {1}


def test_fix_checks_drop_repeats_late_packets_and_jumps() -> None:
    f = FixFilter(max_speed_mps=100.0)
    lat = 63.43
    assert f.check(fix(10.0, lat, 10.39))[0]
    assert f.check(fix(10.0, lat, 10.39)) == ([], "duplicate_time")
    assert f.check(fix(9.5, lat, 10.39)) == ([], "time_backwards")
    far = 10.39 + 0.1  # ~5 km east
    held = [f.check(fix(10.0 + 0.2 * k, lat, far + 1e-6 * k)) for k in range(1, 5)]
    assert all(kept == [] and why == "" for kept, why in held)  # held back: a glitch?
    kept, _ = f.check(fix(11.0, lat, far + 5e-6))  # the fifth agrees: the receiver is there
    assert len(kept) == 5
    assert f.check(fix(11.2, lat, 10.39))[0] == []  # and a step back is a jump now
    assert f.check(fix(0.5, lat, far))[0], "a clock far back is a reboot: kept"
    assert f.dropped["duplicate_time"] == 1 and f.dropped["time_backwards"] == 1


def test_only_a_good_fix_of_the_chosen_source_anchors_the_frame() -> None:
    no_fix = packet(1, "gps_raw_int", 0, 1, 634300000, 103900000, 0, 100, 100, 0, 0, 5)
    good = packet(1, "gps_raw_int", 0, 3, 634300000, 103900000, 5000, 100, 100, 0, 0, 9)
    zero = position(0, 0.0, 0.0)
    assert good_first_fix(no_fix, "gps") is None
    origin = good_first_fix(good, "gps")
    assert origin is not None and origin.altitude_m == 5.0
    assert (origin.latitude_deg, origin.longitude_deg) == pytest.approx((63.43, 10.39))
    assert good_first_fix(good, "nav") is None and good_first_fix(zero, "nav") is None


def test_nav_fixes_wait_for_the_receivers_3d_fix(telemetry: Telemetry) -> None:
    telemetry.take()
    telemetry.handle(0.5, packet(1, "gps_raw_int", 0, 2, 0, 0, 0, 100, 100, 0, 0, 4))
    telemetry.handle(0.6, position(600, 63.43, 10.39))
    step = telemetry.take()
    assert not step.states and [e.name for e in step.events] == ["fix_dropped"]
    assert telemetry.dropped()["no_3d_fix"] == 1
