"""ArduPilot importers against the real flights in ../shared/data/flights: every imported track
must be the raw log's valid fixes (count, first and last fix, step lengths by geodesic)."""

from __future__ import annotations

import csv
import functools
import itertools
import math
import tempfile
from pathlib import Path

import numpy as np
import pytest
from pymavlink import DFReader, mavutil
from pyproj import Geod

from sat_replay.angles import wrap_pi
from sat_replay.importers import read_flight, write_mission
from sat_replay.importers.errors import NoPositionError, UnreadableFlightLogError
from sat_replay.log.reader import MissionReader

GEOD = Geod(ellps="WGS84")
CSV_GPS = "flights/arduplane_p23_csv/bin_parser_GPS.csv"
BIN = "flights/dronekit_la_log171.bin"
TLOG = "flights/uavlogviewer_vtol.tlog"
OUT = Path(tempfile.mkdtemp(prefix="sat_replay_import_"))


# --- raw fixes, read independently of the importer -----------------------------------------


def raw_csv_fixes(path: Path) -> np.ndarray:
    """(boot_s, lat, lon) of the dump's rows with a 3D fix, by the csv module."""
    rows = []
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            lat, lon = float(r["Lat"]), float(r["Lng"])
            if int(r["Status"]) >= 3 and not (lat == 0 and lon == 0):
                rows.append((int(r["TimeUS"]) * 1e-6, lat, lon))
    return np.array(rows)


def raw_bin_fixes(path: Path) -> np.ndarray:
    """(boot_s, lat, lon) of DataFlash GPS records with a 3D fix (Copter 3.3: boot ms in T)."""
    with open("/dev/null", "w") as sink, __import__("contextlib").redirect_stderr(sink):
        log = DFReader.DFReader_binary(str(path))
    rows = []
    while (m := log.recv_match(type="GPS")) is not None:
        if m.Status >= 3 and not (m.Lat == 0 and m.Lng == 0):
            rows.append((m.T * 1e-3, m.Lat, m.Lng))
    return np.array(rows)


def raw_tlog_fixes(path: Path) -> np.ndarray:
    """(boot_s, lat, lon) of GPS_RAW_INT with a 3D fix, one per fix time, in time order."""
    log = mavutil.mavlink_connection(str(path))
    by_time: dict[int, tuple[float, float, float]] = {}
    while (m := log.recv_match(type="GPS_RAW_INT")) is not None:
        if m.fix_type >= 3 and not (m.lat == 0 and m.lon == 0):
            by_time.setdefault(m.time_usec, (m.time_usec * 1e-6, m.lat * 1e-7, m.lon * 1e-7))
    return np.array([by_time[k] for k in sorted(by_time)])


RAW = {CSV_GPS: raw_csv_fixes, BIN: raw_bin_fixes, TLOG: raw_tlog_fixes}


@functools.cache
def imported(path: Path):
    """(flight, states, fixes read back from the written mission log)."""
    flight = read_flight("ardupilot", path)
    out = OUT / (path.name + ".mcap")
    write_mission(flight, out)
    with MissionReader(out) as reader:
        states = [o for _, _, o in reader.messages(topics=["/uav/0/state"])]
        fixes = [o for _, _, o in reader.messages(topics=["/uav/0/fix"])]
        config = reader.config
    return flight, states, fixes, config


@pytest.mark.parametrize("name", [CSV_GPS, BIN, TLOG], ids=["plane-csv", "copter-bin", "vtol-tlog"])
def test_imported_track_is_the_raw_valid_fixes(shared_data: Path, name: str) -> None:
    path = shared_data / name
    raw = RAW[name](path)
    flight, states, fixes, config = imported(path)
    assert len(states) == len(fixes) == len(raw) == len(flight.fixes)
    assert flight.records_read == len(flight.fixes) + flight.dropped_total
    # first and last fix, and every fix, as logged
    assert np.allclose([f.latitude_deg for f in fixes], raw[:, 1], atol=1e-12)
    assert np.allclose([f.longitude_deg for f in fixes], raw[:, 2], atol=1e-12)
    # mission time: t = 0 at the first valid fix, boot time differences kept
    t = np.array([s.t_s for s in states])
    assert t[0] == 0.0
    assert np.allclose(t, raw[:, 0] - raw[0, 0], atol=1e-9)
    # the origin is the first fix: it projects to (0, 0)
    assert (states[0].x_m, states[0].y_m) == pytest.approx((0.0, 0.0), abs=1e-9)
    assert config.origin.latitude_deg == raw[0, 1]
    # steps between consecutive fixes: projected against the ellipsoid's geodesic
    xy = np.array([(s.x_m, s.y_m) for s in states])
    step = np.hypot(*np.diff(xy, axis=0).T)
    _, _, geodesic = GEOD.inv(raw[:-1, 2], raw[:-1, 1], raw[1:, 2], raw[1:, 1])
    assert np.allclose(step, geodesic, rtol=1e-6, atol=1e-6)
    assert config.source == "import:ardupilot" and config.scenario == "import"


def test_counts_of_each_flight(shared_data: Path) -> None:
    """The README's facts: 681 s and about 9.5 km for the ArduPlane flight, 209 s of valid GPS
    on the Copter (161 records without a 3D fix before), 208 s on the QuadPlane."""
    plane, *_ = imported(shared_data / CSV_GPS)
    copter, *_ = imported(shared_data / BIN)
    vtol, *_ = imported(shared_data / TLOG)
    assert plane.duration_s == pytest.approx(681.0, abs=0.5)
    distance = np.sum(
        GEOD.inv(
            plane.fixes.longitude_deg[:-1],
            plane.fixes.latitude_deg[:-1],
            plane.fixes.longitude_deg[1:],
            plane.fixes.latitude_deg[1:],
        )[2]
    )
    assert 9000 < distance < 10000
    assert copter.dropped["no_3d_fix"] == 161 and copter.dropped_total == 161
    assert copter.duration_s == pytest.approx(209.0, abs=0.5)
    assert vtol.duration_s == pytest.approx(208.5, abs=0.5)
    assert copter.vehicle.startswith("APM:Copter") and vtol.vehicle.startswith("ArduPlane")


def test_heading_and_turn_rate(shared_data: Path) -> None:
    """Heading from the attitude where logged, else GPS course; turn rate = d(heading)/dt by
    the non-uniform central difference, written here with wrapped steps (no unwrap)."""
    for name, source in ((BIN, "yaw"), (CSV_GPS, "course")):
        flight, states, _, _ = imported(shared_data / name)
        assert (flight.attitude is not None) == (source == "yaw")
        h = np.array([s.heading_rad for s in states])
        t = np.array([s.t_s for s in states])
        w = np.array([s.turn_rate_rps for s in states])
        assert np.all((h > -math.pi) & (h <= math.pi))
        hs, hd = np.diff(t)[:-1], np.diff(t)[1:]
        step = wrap_pi(np.diff(h))
        expected = (hs**2 * step[1:] + hd**2 * step[:-1]) / (hs * hd * (hs + hd))
        assert np.allclose(w[1:-1], expected, atol=1e-9)
        speeds = np.array([s.speed_mps for s in states])
        assert np.allclose(speeds, flight.fixes.ground_speed_mps)
    flight, states, _, _ = imported(shared_data / BIN)
    # ATT.Yaw (degrees, true) at the fix: the heading is its grid direction
    att = flight.attitude
    i = len(states) // 2
    yaw = np.interp(flight.fixes.boot_s[i], att.boot_s, np.unwrap(att.yaw_rad))
    assert math.isclose(math.cos(states[i].heading_rad), math.sin(yaw), abs_tol=2e-3)


def test_modes_and_mission_items_become_events(shared_data: Path) -> None:
    out = OUT / "events.mcap"
    write_mission(read_flight("ardupilot", shared_data / TLOG), out)
    with MissionReader(out) as reader:
        events = [o for _, _, o in reader.messages(topics=["/events"])]
    modes = [e.message.split(" ")[0] for e in events if e.name == "flight_mode"]
    assert modes == ["QLOITER", "CIRCLE", "GUIDED", "QLAND"]
    items = [e for e in events if e.name == "mission_item"]
    assert any("NAV_WAYPOINT" in e.message for e in items)
    assert all(a.t_s <= b.t_s for a, b in itertools.pairwise(events))
    gps_time = next(e for e in events if e.name == "gps_time")
    assert "2018-08-08" in gps_time.message  # SYSTEM_TIME of the SITL run


def test_csv_and_tlog_navigation_source(shared_data: Path) -> None:
    """--position nav: the 25 Hz POS dump beside the GPS dump, GLOBAL_POSITION_INT in a tlog;
    speed and course come from the GPS fixes around each record."""
    nav = read_flight("ardupilot", shared_data / CSV_GPS, position_source="nav")
    assert nav.fixes.message == "POS" and len(nav.fixes) == 17026
    gps, *_ = imported(shared_data / CSV_GPS)
    inside = nav.fixes.boot_s <= gps.fixes.boot_s[-1]
    assert np.all(np.isfinite(nav.fixes.ground_speed_mps[inside]))
    assert np.allclose(
        nav.fixes.ground_speed_mps[inside],
        np.interp(nav.fixes.boot_s[inside], gps.fixes.boot_s, gps.fixes.ground_speed_mps),
    )
    tlog = read_flight("ardupilot", shared_data / TLOG, position_source="nav")
    assert tlog.fixes.message == "GLOBAL_POSITION_INT" and len(tlog.fixes) == 807


@pytest.mark.parametrize("fraction", [0.2, 0.5, 0.83])
def test_truncated_bin_imports_what_it_can(
    shared_data: Path, tmp_path: Path, fraction: float
) -> None:
    data = (shared_data / BIN).read_bytes()
    cut = int(len(data) * fraction) + 7  # mid-record
    path = tmp_path / "cut.bin"
    path.write_bytes(data[:cut])
    raw = raw_bin_fixes(path)
    if len(raw) < 2:
        with pytest.raises(NoPositionError):
            read_flight("ardupilot", path)
        return
    flight = read_flight("ardupilot", path)
    assert len(flight.fixes) == len(raw)
    assert np.allclose(flight.fixes.latitude_deg, raw[:, 1])
    assert any("ends inside" in line for line in flight.skipped)


@pytest.mark.parametrize("fraction", [0.3, 0.6, 0.9])
def test_truncated_tlog_imports_what_it_can(
    shared_data: Path, tmp_path: Path, fraction: float
) -> None:
    data = (shared_data / TLOG).read_bytes()
    cut = int(len(data) * fraction) + 5
    path = tmp_path / "cut.tlog"
    path.write_bytes(data[:cut])
    raw = raw_tlog_fixes(path)
    flight = read_flight("ardupilot", path)
    assert len(flight.fixes) == len(raw)
    assert flight.fixes.boot_s[-1] == pytest.approx(raw[-1, 0])
    assert flight.skipped  # the cut-off packet is reported


def test_corrupt_bytes_are_reported(shared_data: Path, tmp_path: Path) -> None:
    data = bytearray((shared_data / BIN).read_bytes())
    data[1_200_000:1_200_400] = bytes(400)
    path = tmp_path / "zeros.bin"
    path.write_bytes(bytes(data))
    flight = read_flight("ardupilot", path)
    assert any("bytes that are no DataFlash record" in line for line in flight.skipped)
    assert len(flight.fixes) >= 1030  # the zeroed 400 bytes hold at most a few GPS records
    data = bytearray((shared_data / TLOG).read_bytes())
    data[300_000:300_300] = np.random.default_rng(0).integers(0, 256, 300, dtype=np.uint8).tobytes()
    path = tmp_path / "noise.tlog"
    path.write_bytes(bytes(data))
    flight = read_flight("ardupilot", path)
    assert flight.skipped and len(flight.fixes) >= 790


def test_files_that_are_not_ardupilot_logs(shared_data: Path, tmp_path: Path) -> None:
    with pytest.raises(UnreadableFlightLogError, match="not an ArduPilot log"):
        read_flight("ardupilot", shared_data / "flights" / "LICENSE.pyulog.md")
    bad_csv = tmp_path / "x_GPS.csv"
    bad_csv.write_text("TimeUS,Lat\n1,2\n")
    with pytest.raises(UnreadableFlightLogError, match="no column"):
        read_flight("ardupilot", bad_csv)
    only_pos = tmp_path / "a_POS.csv"
    only_pos.write_text(
        (shared_data / "flights/arduplane_p23_csv/bin_parser_POS.csv").read_text()[:5000]
    )
    with pytest.raises(NoPositionError, match="--position nav"):
        read_flight("ardupilot", only_pos)


@pytest.mark.parametrize(
    ("source", "renamed", "needle"),
    [
        (
            TLOG,
            "vtol.bin",
            r"MAVLink v\d start byte F[ED] after an 8-byte tlog timestamp.*vtol.tlog",
        ),
        (BIN, "copter.tlog", r"DataFlash FMT header bytes A3 95.*copter.bin"),
        (BIN, "copter.csv", r"DataFlash FMT header bytes A3 95.*copter.bin"),
        ("flights/sample.ulg", "px4.tlog", r"not an ArduPilot log: it looks like a PX4 ULog"),
    ],
    ids=["tlog-as-bin", "bin-as-tlog", "bin-as-csv", "ulog-as-tlog"],
)
def test_a_log_renamed_to_another_format_is_refused_in_one_line(
    shared_data: Path, tmp_path: Path, source: str, renamed: str, needle: str
) -> None:
    """The format is told by the bytes; a name that says otherwise gives one line naming the
    file and what it looks like (not a traceback from the wrong pymavlink reader)."""
    path = tmp_path / renamed
    path.write_bytes((shared_data / source).read_bytes())
    with pytest.raises(UnreadableFlightLogError, match=needle) as info:
        read_flight("ardupilot", path)
    message = str(info.value)
    assert message.startswith(f"{path}: ") and "\n" not in message


def test_the_format_comes_from_the_bytes_not_the_path(shared_data: Path, tmp_path: Path) -> None:
    """A .tlog under a directory named bin, and a DataFlash log without a suffix, import as
    what they are (pymavlink's own chooser would take the path for a program to run)."""
    folder = tmp_path / "bin"
    folder.mkdir()
    (folder / "vtol.tlog").write_bytes((shared_data / TLOG).read_bytes())
    (folder / "copter").write_bytes((shared_data / BIN).read_bytes())
    assert read_flight("ardupilot", folder / "vtol.tlog").log_format == "mavlink-tlog"
    assert read_flight("ardupilot", folder / "copter").log_format == "dataflash-bin"
    for name, content, needle in (("empty.bin", b"", "empty"), ("notes.tlog", b"a b\n", "text")):
        (tmp_path / name).write_bytes(content)
        with pytest.raises(UnreadableFlightLogError, match=f"not an ArduPilot log: .*{needle}"):
            read_flight("ardupilot", tmp_path / name)
