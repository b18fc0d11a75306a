"""What ``sat-replay import`` promises on bad input, each a finding of mutation fuzzing and of
trying the tool by hand: no hang, no traceback, no partial or lost output, nothing on stdout
with ``--json`` but the JSON, physical ranges enforced, GPS time where the log has it."""

from __future__ import annotations

import errno
import json
import math
import os
import resource
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sat_replay.importers import read_flight, write_mission
from sat_replay.importers.base import (
    MAX_UNCONFIRMED_GAP_S,
    ModeChange,
    build_flight,
    clean_fixes,
    position_records,
    utc_text,
)
from sat_replay.importers.errors import ImportOptionError, UnreadableFlightLogError
from sat_replay.importers.origin import parse_origin
from sat_replay.importers.plausible import ALTITUDE_RANGE_M
from sat_replay.log import mcapfile
from sat_replay.log.errors import LogWriteError
from sat_replay.log.reader import MissionReader
from sat_replay.log.writer import MissionWriter
from sat_replay.types import UavState
from tests.importers.mutations import csv_seeds
from tests.importers.outcomes import (
    SENTINEL,
    assert_kept_promise,
    import_argv,
    run_import,
    with_sentinel,
)
from tests.support.paths import REPO

BIN = "flights/dronekit_la_log171.bin"
ULOG = "flights/sample_px4_events.ulg"


def _csv_flight(folder: Path, shared_data: Path, edit_row: int | None = None, **cells: str) -> Path:
    """The ArduPlane CSV seed (GPS and POS dumps) in ``folder``; with ``edit_row``, that GPS row
    (1 = the first) with ``cells`` set. The GPS dump's path."""
    gps, pos = csv_seeds(shared_data)
    lines = gps.splitlines(keepends=True)
    if edit_row is not None:
        header = lines[0].rstrip("\n").split(",")
        row = lines[edit_row].rstrip("\n").split(",")
        for name, value in cells.items():
            row[header.index(name)] = value
        lines[edit_row] = ",".join(row) + "\n"
    (folder / "plane_GPS.csv").write_text("".join(lines))
    (folder / "plane_POS.csv").write_text(pos)
    return folder / "plane_GPS.csv"


# --- times ------------------------------------------------------------------------------------


def test_a_csv_row_timed_2_63_us_is_dropped_and_the_import_with_targets_ends(
    shared_data: Path, tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    """One GPS row with TimeUS = 2^63 - 1 made the sensor simulation step through 292 000
    years of mission time."""
    source = _csv_flight(tmp_path, shared_data, 300, TimeUS=str(2**63 - 1))
    out = with_sentinel(tmp_path / "out.mcap")
    argv = import_argv("ardupilot", source, out, "--targets", "ny-alesund")
    summary = assert_kept_promise(run_import(argv, capfd), out)
    assert summary is not None
    assert summary["dropped_by_reason"] == {"bad_time": 1}
    assert summary["duration_s"] < 130.0  # the 2 min of the seed, not 292 000 years


def test_one_fix_hours_ahead_neither_ends_the_track_nor_stretches_it() -> None:
    t = np.arange(100) * 0.2
    t[50] += 5 * 3600.0  # a corrupt time, within the span one flight may have
    lat = 78.92 + np.arange(100) * 1e-5
    records = position_records("gps", "GPS", t, lat, np.full(100, 11.9), np.full(100, 50.0))
    kept, dropped = clean_fixes(records)
    assert dropped["jump"] == 1 and sum(dropped.values()) == 1
    assert len(kept) == 99 and kept.boot_s[-1] == pytest.approx(19.8)
    # a real outage: the fixes after it confirm the step and are kept
    t = np.concatenate([np.arange(50) * 0.2, 10.0 + MAX_UNCONFIRMED_GAP_S + np.arange(50) * 0.2])
    records = position_records("gps", "GPS", t, lat, np.full(100, 11.9), np.full(100, 50.0))
    kept, dropped = clean_fixes(records)
    assert len(kept) == 100 and sum(dropped.values()) == 0


def test_records_timed_outside_the_flight_are_left_out_and_those_after_it_end_at_its_end(
    tmp_path: Path,
) -> None:
    t = np.arange(50) * 0.2
    records = position_records(
        "gps", "GPS", t, 60.0 + t * 1e-5, np.full(50, 5.0), np.full(50, 20.0)
    )
    modes = (ModeChange(1.0, "AUTO"), ModeChange(20.0, "RTL"), ModeChange(1e12, "JUNK"))
    (tmp_path / "x.bin").write_bytes(b"the log the records came from")
    flight = build_flight(
        kind="ardupilot",
        log_format="dataflash-bin",
        path=tmp_path / "x.bin",
        records=records,
        max_speed_mps=120.0,
        what="GPS fixes",
        modes=modes,
    )
    assert [m.name for m in flight.modes] == ["AUTO", "RTL"]
    assert any("1 flight mode record(s) timed outside the flight" in n for n in flight.notes)
    out = tmp_path / "x.mcap"
    write_mission(flight, out)
    with MissionReader(out) as reader:
        events = {e.name + e.message[:3]: (t_s, e) for _, t_s, e in reader.messages(["/events"])}
        end_s = reader.config.duration_s
    t_s, rtl = events["flight_modeRTL"]
    assert t_s == end_s and "after the last fix" in rtl.message


# --- outputs ----------------------------------------------------------------------------------


def test_an_import_failing_while_it_writes_leaves_no_partial_log_under_the_output_name(
    shared_data: Path,
    tmp_path: Path,
    capfd: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Without --targets, an import refused while writing (a value the log cannot store) exited
    2 but left the log written so far under the output's name."""
    source = _csv_flight(tmp_path, shared_data)
    real = MissionWriter.write_uav_state
    written = {"n": 0}

    def refuse_the_500th(self: MissionWriter, state: UavState) -> None:
        written["n"] += 1
        if written["n"] == 500:
            raise LogWriteError(self.path, "/uav/0/state: a value the log cannot store")
        real(self, state)

    monkeypatch.setattr(MissionWriter, "write_uav_state", refuse_the_500th)
    for existing in (False, True):
        out = tmp_path / "out.mcap"
        if existing:
            with_sentinel(out)
        written["n"] = 0
        outcome = run_import(import_argv("ardupilot", source, out), capfd)
        assert outcome.code == 2 and "cannot store" in outcome.err
        assert out.exists() == existing and not (tmp_path / "out.mcap.partial").exists()
        if existing:
            assert out.read_bytes() == SENTINEL


def _fail_after(calls: int):
    count = {"n": 0}
    real = mcapfile.McapFileWriter._emit

    def emit(self: mcapfile.McapFileWriter, data: bytes) -> None:
        count["n"] += 1
        if count["n"] > calls:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        real(self, data)

    return emit


@pytest.mark.parametrize("calls", [0, 6], ids=["at-once", "mid-log"])
@pytest.mark.parametrize("existing", [True, False], ids=["existing-out", "new-out"])
def test_a_full_disk_during_import_is_one_line_and_leaves_no_partial_log(
    shared_data: Path,
    tmp_path: Path,
    capfd: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    calls: int,
    existing: bool,
) -> None:
    """Disk full while the log is written (the writer's own write fails with ENOSPC): one line,
    exit 2, no partial file, an older log of that name as it was."""
    source = _csv_flight(tmp_path, shared_data)
    out = tmp_path / "out.mcap"
    if existing:
        with_sentinel(out)
    monkeypatch.setattr(mcapfile.McapFileWriter, "_emit", _fail_after(calls))
    outcome = run_import(import_argv("ardupilot", source, out), capfd)
    assert outcome.code == 2 and outcome.out == ""
    assert "No space left on device" in outcome.err and outcome.err.count("\n") == 1
    assert "Traceback" not in outcome.err
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        ["plane_GPS.csv", "plane_POS.csv"] + (["out.mcap"] if existing else [])
    )
    if existing:
        assert out.read_bytes() == SENTINEL


def test_a_file_size_limit_in_a_real_process_is_one_line_and_leaves_no_partial_log(
    shared_data: Path, tmp_path: Path
) -> None:
    """The same in a separate ``sat-replay`` process whose writes beyond 16 KiB fail (a
    RLIMIT_FSIZE limit with SIGXFSZ ignored: EFBIG, as reliable here as a full disk and
    needing no special file system)."""
    source = _csv_flight(tmp_path, shared_data)
    out = with_sentinel(tmp_path / "out.mcap")

    def limit_file_size() -> None:
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (16 * 1024, 16 * 1024))

    done = subprocess.run(
        [sys.executable, "-m", "sat_replay", *import_argv("ardupilot", source, out)],
        cwd=REPO,
        capture_output=True,
        text=True,
        preexec_fn=limit_file_size,
        timeout=300,
        check=False,
    )
    assert done.returncode == 2, done.stderr[-2000:]
    assert done.stdout == ""
    assert done.stderr.startswith("sat-replay: error: cannot write mission log")
    assert "File too large" in done.stderr and done.stderr.count("\n") == 1
    assert out.read_bytes() == SENTINEL and not (tmp_path / "out.mcap.partial").exists()


@pytest.mark.parametrize("link", ["hard", "symbolic", "same"])
def test_import_refuses_an_output_that_is_the_input_under_another_name(
    shared_data: Path, tmp_path: Path, capfd: pytest.CaptureFixture[str], link: str
) -> None:
    """--out a hard link of the input destroyed the input, and exited 0."""
    source = tmp_path / "copter.bin"
    source.write_bytes((shared_data / BIN).read_bytes())
    before = source.read_bytes()
    out = tmp_path / "copter.mcap"
    if link == "hard":
        os.link(source, out)
    elif link == "symbolic":
        out.symlink_to(source)
    else:
        out = source
    outcome = run_import(import_argv("ardupilot", source, out), capfd)
    assert outcome.code == 2 and outcome.out == ""
    assert (
        outcome.err == f"sat-replay: error: --out {out} is the input {source}; write to "
        "another file\n"
    )
    assert source.read_bytes() == before


def test_import_refuses_an_output_that_is_the_dump_read_beside_the_input(
    shared_data: Path, tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    source = _csv_flight(tmp_path, shared_data)
    pos = tmp_path / "plane_POS.csv"
    before = pos.read_bytes()
    out = tmp_path / "out.mcap"
    os.link(pos, out)
    outcome = run_import(import_argv("ardupilot", source, out, "--position", "nav"), capfd)
    assert outcome.code == 2 and f"is the input {pos}" in outcome.err
    assert pos.read_bytes() == before and not (tmp_path / "out.mcap.partial").exists()


@pytest.mark.parametrize(
    ("options", "needle"),
    [
        (["--seed", "-1", "--targets", "ny-alesund"], "--seed: must be in [0, "),
        (["--seed", str(2**63)], "--seed: must be in [0, "),
        (["--fov", "30"], "--fov: needs --targets"),
        (["--fov", "nan", "--targets", "ny-alesund"], "--fov: must be a finite number"),
        (["--fov", "6000", "--targets", "ny-alesund"], "--fov: must be in (0, 5000] m"),
        (["--targets", "no-such-scenario"], "--targets 'no-such-scenario'"),
        (["--start", "nan"], "--start: must be a finite"),
        (["--start", "10", "--end", "5"], "--end: must be at or after --start"),
        (["--origin", "1,2,1e30"], "--origin: altitude must be within"),
        (["--max-speed", "0"], "--max-speed"),
        (["--position", "ekf"], "--position"),
    ],
    ids=[
        "seed-negative",
        "seed-huge",
        "fov-alone",
        "fov-nan",
        "fov-huge",
        "targets",
        "start",
        "end",
        "origin",
        "speed",
        "source",
    ],
)
def test_options_are_refused_before_the_log_is_read(
    tmp_path: Path,
    capfd: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    options: list[str],
    needle: str,
) -> None:
    import sat_replay.importers.ardupilot as ardupilot

    def must_not_read(*args: object, **kwargs: object) -> None:
        raise AssertionError("the log was read before the options were checked")

    monkeypatch.setattr(ardupilot, "detect_format", must_not_read)
    out = with_sentinel(tmp_path / "out.mcap")
    outcome = run_import(import_argv("ardupilot", tmp_path / "x.bin", out, *options), capfd)
    assert outcome.code == 2 and needle in outcome.err and outcome.err.count("\n") == 1
    assert out.read_bytes() == SENTINEL


def test_an_output_folder_that_cannot_be_written_is_refused_before_the_log_is_read(
    tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    missing = tmp_path / "missing" / "out.mcap"
    outcome = run_import(import_argv("ardupilot", tmp_path / "x.bin", missing), capfd)
    assert outcome.code == 2 and "folder" in outcome.err and "does not exist" in outcome.err


# --- positions --------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "text", ["51,-2,1e30", "51,-2,-1000", "51,-2,nan", "95,0", "0,181", "1,2,inf"]
)
def test_an_origin_outside_the_physical_ranges_is_refused(text: str) -> None:
    """An origin altitude of 1e30 m was accepted."""
    with pytest.raises(ImportOptionError, match="--origin"):
        parse_origin(text)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats() | st.integers().map(float), min_size=2, max_size=3))
def test_any_origin_text_gives_a_physical_origin_or_one_error(values: list[float]) -> None:
    text = ",".join(repr(v) for v in values)
    try:
        origin = parse_origin(text)
    except ImportOptionError as exc:
        assert str(exc).startswith("--origin: ")
        return
    assert -89.0 <= origin.latitude_deg <= 89.0 and -180.0 <= origin.longitude_deg <= 180.0
    assert ALTITUDE_RANGE_M[0] <= origin.altitude_m <= ALTITUDE_RANGE_M[1]


@pytest.mark.parametrize("alt", ["1e30", "-1e30", "20000", "-600"])
def test_a_fix_outside_the_physical_ranges_is_dropped_and_counted(
    shared_data: Path, tmp_path: Path, alt: str
) -> None:
    source = _csv_flight(tmp_path, shared_data, 200, Alt=alt)
    flight = read_flight("ardupilot", source)
    assert flight.dropped["out_of_range"] == 1
    assert np.all(np.abs(flight.fixes.altitude_m) < 1000.0)


def test_ground_speeds_beyond_the_speed_limit_are_unknown_not_kept(
    shared_data: Path, tmp_path: Path
) -> None:
    source = _csv_flight(tmp_path, shared_data, 200, Spd="1e30")
    flight = read_flight("ardupilot", source)
    assert np.nanmax(flight.fixes.ground_speed_mps) < 120.0
    assert any("1 ground speed(s) outside [0, 120] m/s" in n for n in flight.notes)


# --- what the libraries print, and where they loop ----------------------------------------------


def _ulog_data_message(data: bytes) -> int:
    """Offset of the first data message (type 'D') of a ULog file."""
    ofs = 16
    while ofs + 3 <= len(data):
        if data[ofs + 2] == ord("D"):
            return ofs
        ofs += 3 + int.from_bytes(data[ofs : ofs + 2], "little")
    raise AssertionError("no data message")


def test_what_pyulog_prints_on_a_damaged_ulog_becomes_warnings_not_stdout(
    shared_data: Path, tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    """pyulog printed on stdout on damaged ULog files, breaking ``import px4 --json``."""
    data = bytearray((shared_data / ULOG).read_bytes())
    at = _ulog_data_message(data)
    data[at + 3 : at + 5] = (0xFFFE).to_bytes(2, "little")  # a subscription id never added
    source = tmp_path / "damaged.ulg"
    source.write_bytes(bytes(data))
    out = with_sentinel(tmp_path / "out.mcap")
    outcome = run_import(import_argv("px4", source, out), capfd)
    summary = assert_kept_promise(outcome, out)
    assert summary is not None and outcome.err == ""
    assert summary["warnings"] == [
        "pyulog: Warning: no subscription found for message id 65534. Continuing, but file is "
        "most likely corrupt"
    ]
    with MissionReader(out) as reader:
        names = [e.name for _, _, e in reader.messages(["/events"])]
    assert "import_warning" in names
    # without --json the warnings go to stderr, the summary to stdout
    outcome = run_import(import_argv("px4", source, out)[:-1], capfd)
    assert outcome.code == 0 and "Warning" not in outcome.out
    assert outcome.err.startswith("warning: pyulog: Warning: no subscription found")


def test_a_ulog_that_sends_pyulog_round_in_circles_is_refused_in_one_line(
    shared_data: Path, tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    """A ULog cut short after a copy of its own first 264 bytes: pyulog's recovery seeks back
    further than it read and reads the same bytes for ever."""
    data = (shared_data / ULOG).read_bytes()
    source = tmp_path / "loop.ulg"
    source.write_bytes(data[:31611] + data[:264] + data[31611:31612])
    out = with_sentinel(tmp_path / "out.mcap")
    outcome = run_import(import_argv("px4", source, out), capfd)
    assert_kept_promise(outcome, out)
    assert outcome.code == 2 and "went round in circles" in outcome.err


def test_a_dataflash_log_damaged_at_its_first_byte_is_read_as_its_name_says(
    shared_data: Path, tmp_path: Path
) -> None:
    data = bytearray((shared_data / BIN).read_bytes())
    data[1] ^= 0x10
    source = tmp_path / "copter.bin"
    source.write_bytes(bytes(data))
    flight = read_flight("ardupilot", source)
    assert flight.log_format == "dataflash-bin" and len(flight.fixes) == 1038
    source.write_bytes(b"ULog" + bytes(data[4:]))  # another format's bytes: refused
    with pytest.raises(UnreadableFlightLogError, match="looks like a PX4 ULog"):
        read_flight("ardupilot", source)


# --- GPS time -----------------------------------------------------------------------------------


def test_gps_time_of_t0_comes_from_the_first_fix_that_has_a_week(
    shared_data: Path, tmp_path: Path
) -> None:
    """A DataFlash log whose first fix lacks the GPS week got no GPS time at t = 0 although the
    next fixes carry it."""
    from pymavlink import DFReader

    with open(os.devnull, "w") as sink, __import__("contextlib").redirect_stderr(sink):
        reader = DFReader.DFReader_binary(str(shared_data / BIN), zero_time_base=False)
    gps = reader.name_to_id["GPS"]
    assert reader.formats[gps].format.startswith("BIH")  # Status, TimeMS, Week
    intact = read_flight("ardupilot", shared_data / BIN)
    first = 161  # the first GPS record with a 3D fix
    data = bytearray((shared_data / BIN).read_bytes())
    week_at = reader.offsets[gps][first] + 3 + 1 + 4  # header, Status (B), TimeMS (I)
    assert int.from_bytes(data[week_at : week_at + 2], "little") == 1871
    data[week_at : week_at + 2] = bytes(2)
    source = tmp_path / "no_week.bin"
    source.write_bytes(bytes(data))
    flight = read_flight("ardupilot", source)
    assert flight.boot_t0_s == intact.boot_t0_s and math.isnan(flight.fixes.gps_unix_s[0])
    expected = intact.fixes.gps_unix_s[1] - (intact.fixes.boot_s[1] - intact.fixes.boot_s[0])
    assert flight.gps_unix_at_t0_s == pytest.approx(expected, abs=1e-9)
    assert abs(flight.gps_unix_at_t0_s - intact.fixes.gps_unix_s[0]) < 0.25
    out = tmp_path / "no_week.mcap"
    write_mission(flight, out)
    with MissionReader(out) as reader:
        assert reader.config.provenance["gps_utc_at_t0"] == utc_text(expected)
        gps_time = next(e for _, _, e in reader.messages(["/events"]) if e.name == "gps_time")
    assert utc_text(expected) in gps_time.message


# --- memory -------------------------------------------------------------------------------------

_PEAK_RSS = """
import json, resource, sys
from sat_replay.importers import read_flight, write_mission
peaks = {}
for kind, path, source, targets, out in json.loads(sys.argv[1]):
    try:
        write_mission(read_flight(kind, path, position_source=source), out, targets=targets)
    except Exception as exc:
        peaks[path + ' (failed)'] = str(exc)[:80]
    peaks[path] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss // 1024
print(json.dumps(peaks))
"""


@pytest.mark.slow
def test_the_memory_of_the_largest_imports_stays_bounded(shared_data: Path, tmp_path: Path) -> None:
    """Peak RSS of one process importing the largest inputs in turn (the whole .bin, .tlog and
    ULogs, the 17 000-row POS dump, and the 2^63 - 1 mutant with targets): about 150 MB here,
    most of it the libraries; 1 GB is only a safety net."""
    mutant = _csv_flight(tmp_path, shared_data, 300, TimeUS=str(2**63 - 1))
    csv = shared_data / "flights/arduplane_p23_csv/bin_parser_GPS.csv"
    jobs = [
        ("ardupilot", str(shared_data / BIN), "gps", None),
        ("ardupilot", str(shared_data / "flights/uavlogviewer_vtol.tlog"), "nav", None),
        ("px4", str(shared_data / ULOG), "gps", "ny-alesund"),
        ("px4", str(shared_data / "flights/sample.ulg"), "gps", None),
        ("ardupilot", str(csv), "nav", None),
        ("ardupilot", str(mutant), "gps", "ny-alesund"),
    ]
    argv = [(*job, str(tmp_path / f"{i}.mcap")) for i, job in enumerate(jobs)]
    done = subprocess.run(
        [sys.executable, "-c", _PEAK_RSS, json.dumps(argv)],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=600,
        check=True,
    )
    peaks = json.loads(done.stdout.splitlines()[-1])
    print(peaks)
    assert max(v for v in peaks.values() if isinstance(v, int)) < 1024
