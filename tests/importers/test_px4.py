"""PX4 ULog importer against the ULogs in ../shared/data/flights, read raw with pyulog."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from pyproj import Geod
from pyulog import ULog
from scipy.spatial.transform import Rotation

from sat_replay.angles import wrap_pi
from sat_replay.geodesy import LocalProjection
from sat_replay.importers import read_flight
from sat_replay.importers.errors import NoPositionError, UnreadableFlightLogError
from sat_replay.importers.px4 import quaternion_yaw_rad
from sat_replay.importers.to_mission import build_track, default_origin

EVENTS_ULG = "flights/sample_px4_events.ulg"


def test_ulog_fixes_are_the_raw_3d_fixes(shared_data: Path) -> None:
    path = shared_data / EVENTS_ULG
    gps = ULog(str(path), ["vehicle_gps_position"]).get_dataset("vehicle_gps_position").data
    valid = gps["fix_type"] >= 3
    flight = read_flight("px4", path)
    assert len(flight.fixes) == int(valid.sum()) == 423
    assert flight.dropped["no_3d_fix"] == int((~valid).sum())
    assert np.array_equal(flight.fixes.latitude_deg, gps["latitude_deg"][valid])
    assert np.array_equal(flight.fixes.boot_s, gps["timestamp"][valid] * 1e-6)
    track = build_track(flight, LocalProjection(default_origin(flight)))
    step = np.hypot(np.diff(track.x_m), np.diff(track.y_m))
    lat, lon = gps["latitude_deg"][valid], gps["longitude_deg"][valid]
    _, _, geodesic = Geod(ellps="WGS84").inv(lon[:-1], lat[:-1], lon[1:], lat[1:])
    assert np.allclose(step, geodesic, rtol=1e-6, atol=1e-6)
    assert track.t_s[0] == 0.0
    # GPS UTC of the first valid fix from time_utc_usec
    assert flight.fixes.gps_unix_s[0] == pytest.approx(gps["time_utc_usec"][valid][0] * 1e-6)


def test_ulog_modes_and_texts(shared_data: Path) -> None:
    flight = read_flight("px4", shared_data / EVENTS_ULG)
    assert [m.name for m in flight.modes] == [
        "AUTO_LOITER",
        "AUTO_TAKEOFF",
        "AUTO_LOITER",
        "AUTO_RTL",
        "AUTO_LOITER",
    ]
    assert any("Takeoff detected" in t.text for t in flight.texts)
    assert flight.attitude is not None and len(flight.attitude) == 622


def test_ulog_navigation_source(shared_data: Path) -> None:
    flight = read_flight("px4", shared_data / EVENTS_ULG, position_source="nav")
    assert flight.fixes.message == "vehicle_global_position" and len(flight.fixes) == 109


def test_quaternion_yaw_matches_scipy() -> None:
    q = Rotation.random(200, random_state=3).as_quat()  # x, y, z, w
    yaw = quaternion_yaw_rad(q[:, 3], q[:, 0], q[:, 1], q[:, 2])
    expected = Rotation.from_quat(q).as_euler("ZYX")[:, 0]
    assert np.allclose(wrap_pi(yaw - expected), 0.0, atol=1e-9)


def test_a_ulog_without_gps_is_a_clear_error(shared_data: Path, tmp_path: Path) -> None:
    with pytest.raises(NoPositionError, match="no GPS in the log"):
        read_flight("px4", shared_data / "flights" / "sample.ulg")
    not_ulog = tmp_path / "x.ulg"
    not_ulog.write_bytes(b"hello")
    with pytest.raises(UnreadableFlightLogError, match="not a ULog"):
        read_flight("px4", not_ulog)


def test_truncated_ulog_imports_what_it_can(shared_data: Path, tmp_path: Path) -> None:
    data = (shared_data / EVENTS_ULG).read_bytes()
    path = tmp_path / "cut.ulg"
    path.write_bytes(data[: int(len(data) * 0.7) + 3])
    flight = read_flight("px4", path)
    full = read_flight("px4", shared_data / EVENTS_ULG)
    assert 0 < len(flight.fixes) < len(full.fixes)
    assert any("ends inside a ULog message" in line for line in flight.skipped)
    assert not full.skipped
    assert np.array_equal(flight.fixes.boot_s, full.fixes.boot_s[: len(flight.fixes)])
