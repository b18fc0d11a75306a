"""Logs with hostile but well-formed contents: valid MCAP whose configuration or messages hold
values no recorder of ours writes. ``replay`` (open and closed loop), ``compare``, ``view`` and
``info`` exit 0 or 2, never with a traceback, within a time bound; a configuration out of its
ranges is refused naming the field, a message that is not physical is skipped and counted.

The named tests are the findings of the hardening issue, one per class; the fuzz tests draw
from :mod:`tests.support.hostile_logs` (``make fuzz`` draws many more)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
from hypothesis import given

from sat_replay.log.reader import MissionReader
from sat_replay.log.writer import LogWriteError
from sat_replay.mission.run import prepare, run_prepared
from sat_replay.replay.contents import MAX_SPEED_MPS
from sat_replay.types import DetectionSet, Event, Plan, TrackSet, TruthSet, UavState
from tests.support.fuzz import fuzz_settings, run_cli
from tests.support.hostile_logs import Recorded, hostile, with_config_json
from tests.support.paths import LOGS

SECONDS = 60.0
"""Time bound of one command on a 10-15 s log (a few seconds on a loaded machine)."""


@pytest.fixture(scope="module")
def sim(tmp_path_factory: pytest.TempPathFactory) -> Recorded:
    """A real small simulated log: ``sat`` with the random base case, 10 s."""
    path = tmp_path_factory.mktemp("sim") / "sat.mcap"
    run_prepared(prepare("sat", "random", 7, {"area_x": "1400"}, {}, 10.0), path)
    return Recorded.read(path)


@pytest.fixture(scope="module")
def flight() -> Recorded:
    """A real imported flight (ArduPlane with virtual Ny-Ålesund icebergs), its first 15 s
    (the first iceberg is seen at 12 s)."""
    return Recorded.read(LOGS / "arduplane_p23_ny_alesund.mcap", until_s=15.0)


def _replay(log: Path, mode: str, *extra: str) -> tuple[int, str]:
    out = log.with_name(f"{log.stem}-{mode}.out.mcap")
    args = ["replay", str(log), "--planner", "random", "--mode", mode, "--out", str(out)]
    run = run_cli([*args, *extra], SECONDS)
    return run.code, run.stderr


def _refused(rec: Recorded, tmp_path: Path, mode: str, *words: str) -> None:
    code, err = _replay(rec.write(tmp_path / "hostile.mcap"), mode)
    assert code == 2, err
    assert "hostile.mcap" in err and all(w in err for w in words), err
    assert len(err.strip().splitlines()) == 1


# --- the configuration: refused, naming the field ------------------------------------------


@pytest.mark.parametrize("mode", ["open", "closed"])
def test_a_negative_seed_in_the_log_is_refused_naming_the_field(
    sim: Recorded, tmp_path: Path, mode: str
) -> None:
    _refused(sim.with_config("seed", -1), tmp_path, mode, "'seed'", "got -1")


@pytest.mark.parametrize("value", [math.nan, math.inf, -1.0, 1e300])
def test_a_duration_that_is_not_a_mission_length_is_refused(
    sim: Recorded, tmp_path: Path, value: float
) -> None:
    _refused(sim.with_config("duration_s", value), tmp_path, "open", "'duration_s'")


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("dt_s", math.nan),
        ("dt_s", 0.0),
        ("fov_radius_m", -5.0),
        ("speed_mps", math.inf),
        ("area_x", 1e30),
        ("objects", 10**9),
        ("k0_per_m2", 0.0),
    ],
)
@pytest.mark.parametrize("mode", ["open", "closed"])
def test_scenario_parameters_of_a_log_are_checked_as_set_is(
    sim: Recorded, tmp_path: Path, key: str, value: float, mode: str
) -> None:
    _refused(sim.with_config(f"params.{key}", value), tmp_path, mode, f"'{key}'")


def test_a_time_step_of_a_nanosecond_is_refused_not_run_for_days(
    sim: Recorded, tmp_path: Path
) -> None:
    rec = sim.with_config("params.dt_s", 1e-9).with_config("duration_s", 86400.0)
    _refused(rec, tmp_path, "open", "'dt_s'", "at most 1000000 steps")


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("targets_count", 1e9),
        ("targets_count", math.nan),
        ("targets_count", -1),
        ("fov_radius_m", 0.0),
        ("fov_radius_m", 1e300),
        ("r_xx_m2", math.nan),
        ("r_xy_m2", 1e30),
        ("dt_s", 0.0),
        ("sensor_period_s", -1.0),
        ("targets_scenario.turn_radius_m", 0.0),
        ("targets_scenario", "atlantis"),
    ],
)
def test_an_imported_flights_parameters_are_checked_by_their_params(
    flight: Recorded, tmp_path: Path, key: str, value: object
) -> None:
    _refused(flight.with_config(f"params.{key}", value), tmp_path, "open", key.split(".")[-1])


def test_an_origin_out_of_range_is_refused(sim: Recorded, tmp_path: Path) -> None:
    _refused(sim.with_config("origin.altitude_m", 1e30), tmp_path, "open", "origin.altitude_m")
    base = sim.write(tmp_path / "base.mcap")
    log = with_config_json(base, tmp_path / "hostile.mcap", {"origin.latitude_deg": 95.0})
    code, err = _replay(log, "open")
    assert code == 2 and "origin.latitude_deg" in err, err


# --- the messages: skipped and counted -----------------------------------------------------


def _skipped(log: Path, mode: str = "open") -> tuple[str, list[Event], float]:
    """Replay ``log``: the stderr note, the output's input_skipped events, its end time."""
    code, err = _replay(log, mode)
    assert code == 0, err
    out = log.with_name(f"{log.stem}-{mode}.out.mcap")
    with MissionReader(out) as reader:
        events = [e for _, _, e in reader.messages(["/events"]) if e.name == "input_skipped"]
        end_s = reader.summary.end_s or 0.0
    return err, events, end_s


def test_a_state_at_1e300_s_is_skipped_and_the_replay_ends_with_the_mission(
    sim: Recorded, tmp_path: Path
) -> None:
    last = sim.indices(UavState)[-1]
    rec = sim.with_value(last, "t_s", 1e300).with_log_time(last, 9.95)
    err, events, end_s = _skipped(rec.write(tmp_path / "late.mcap"))
    assert "skipped 1 message(s) that are not physical" in err
    assert "/uav/0/state (t_s is not the log time)" in err
    assert len(events) == 1 and events[0].level == "warning"
    assert end_s <= 10.0


def test_a_state_logged_after_the_mission_end_does_not_lengthen_the_replay(
    sim: Recorded, tmp_path: Path
) -> None:
    last = sim.indices(UavState)[-1]
    rec = sim.with_value(last, "t_s", 1e7).with_log_time(last, 1e7)
    err, _, end_s = _skipped(rec.write(tmp_path / "after.mcap"))
    assert "after the mission's end" in err and end_s <= 10.0


@pytest.mark.parametrize("value", [math.nan, 1e30, -1e300])
@pytest.mark.parametrize("field", ["x_m", "y_m"])
def test_uav_positions_that_are_not_finite_or_far_are_skipped(
    sim: Recorded, flight: Recorded, tmp_path: Path, value: float, field: str
) -> None:
    for name, rec in (("sim", sim), ("flight", flight)):
        i = rec.indices(UavState)[20]
        err, events, _ = _skipped(rec.with_value(i, field, value).write(tmp_path / f"{name}.mcap"))
        assert "position not finite or out of the mission's bounds" in err and events


@pytest.mark.parametrize(
    ("field", "value"), [("speed_mps", 2 * MAX_SPEED_MPS), ("heading_rad", math.nan)]
)
def test_uav_speeds_and_headings_that_are_not_physical_are_skipped(
    flight: Recorded, tmp_path: Path, field: str, value: float
) -> None:
    i = flight.indices(UavState)[5]
    err, _, _ = _skipped(flight.with_value(i, field, value).write(tmp_path / "speed.mcap"))
    assert "heading, speed or turn rate" in err


def test_a_state_whose_time_is_nan_is_skipped_not_written_to_the_output(
    sim: Recorded, tmp_path: Path
) -> None:
    i = sim.indices(UavState)[30]
    err, _, _ = _skipped(sim.with_value(i, "t_s", math.nan).write(tmp_path / "nan.mcap"))
    assert "t_s is not the log time" in err


def test_a_detection_set_of_200000_entries_is_skipped_at_once(
    flight: Recorded, tmp_path: Path
) -> None:
    i = next(j for j in flight.indices(DetectionSet) if flight.messages[j][2].detections)
    rec = flight.with_length(i, "detections", 200_000)
    err, _, _ = _skipped(rec.write(tmp_path / "many.mcap"))
    assert "more detections than targets" in err


def test_detections_of_targets_the_mission_does_not_have_are_skipped(
    sim: Recorded, tmp_path: Path
) -> None:
    i = next(j for j in sim.indices(DetectionSet) if sim.messages[j][2].detections)
    twice = sim.with_length(i, "detections", 2)
    err, _, _ = _skipped(twice.write(tmp_path / "twice.mcap"))
    assert "a target twice" in err
    stranger = sim.with_value(i, "detections[0].target_id", 10**9)
    err, _, _ = _skipped(stranger.write(tmp_path / "stranger.mcap"))
    assert "a target the mission does not have" in err


def test_plans_and_truth_that_are_not_physical_are_skipped(sim: Recorded, tmp_path: Path) -> None:
    plan = sim.indices(Plan)[0]
    truth = sim.indices(TruthSet)[3]
    rec = sim.with_value(plan, "uavs[0].waypoints[0].x_m", math.inf)
    rec = rec.with_value(truth, "targets[0].vx_mps", 1e30)
    err, _, _ = _skipped(rec.write(tmp_path / "plans.mcap"), mode="closed")
    assert "/plan (position not finite" in err and "/truth/targets (velocity" in err


@pytest.mark.parametrize("log", ["sim", "flight"])
def test_a_log_whose_first_states_are_missing_replays_from_the_uav_start(
    sim: Recorded, flight: Recorded, tmp_path: Path, log: str
) -> None:
    rec = (sim if log == "sim" else flight).without(UavState, before_s=5.0)
    code, err = _replay(rec.write(tmp_path / "late-start.mcap"), "open")
    assert code == 0, err


def test_an_imported_flight_without_a_physical_state_is_refused(
    flight: Recorded, tmp_path: Path
) -> None:
    rec = flight
    for i in flight.indices(UavState):
        rec = rec.with_value(i, "x_m", math.nan)
    _refused(rec, tmp_path, "open", "needs UAV states")


# --- compare, check and view read the same way ---------------------------------------------


def test_compare_skips_a_track_with_a_nan_mean_and_says_so(sim: Recorded, tmp_path: Path) -> None:
    i = next(j for j in sim.indices(TrackSet) if sim.messages[j][2].tracks)
    log = sim.with_value(i, "tracks[0].mean[0]", math.nan).write(tmp_path / "nan-track.mcap")
    run = run_cli(["compare", str(log), "--json"], SECONDS)
    assert run.code == 0, run.stderr
    out = json.loads(run.stdout)
    assert out["missions"][0]["skipped_messages"] == 1
    assert "/estimate/tracks (position not finite" in out["notes"][0]


def test_compare_refuses_a_configuration_out_of_its_ranges(sim: Recorded, tmp_path: Path) -> None:
    log = sim.with_config("params.fov_radius_m", math.nan).write(tmp_path / "hostile.mcap")
    run = run_cli(["compare", str(log)], SECONDS)
    assert run.code == 2 and "'fov_radius_m'" in run.stderr and "hostile.mcap" in run.stderr


def test_view_shows_a_log_with_nan_and_huge_values(sim: Recorded, tmp_path: Path) -> None:
    tracks = next(j for j in sim.indices(TrackSet) if sim.messages[j][2].tracks)
    rec = sim.with_config("params.fov_radius_m", 1e300)
    rec = rec.with_value(tracks, "tracks[0].covariance[0]", 1e300)
    rec = rec.with_value(sim.indices(UavState)[3], "x_m", math.nan)
    log = rec.write(tmp_path / "view.mcap")
    run = run_cli(["view", str(log), "--rrd", str(tmp_path / "v.rrd"), "--json"], SECONDS)
    assert run.code == 0, run.stderr
    notes = json.loads(run.stdout)["notes"]
    assert any("'fov_radius_m'" in n for n in notes)
    assert any("skipped 2 message(s)" in n for n in notes)


def test_check_notes_what_it_skipped(sim: Recorded, tmp_path: Path) -> None:
    baseline = tmp_path / "baseline"
    baseline.mkdir()
    i = sim.indices(UavState)[-1]
    sim.with_value(i, "x_m", math.nan).write(baseline / "one.mcap")
    run = run_cli(["check", "--baseline", str(baseline), "--candidate", "random", "--json"])
    assert run.code in (0, 1), run.stderr
    assert "not physical" in json.loads(run.stdout)[0]["note"]


# --- memory ----------------------------------------------------------------------------------

_PEAK_RSS = """
import resource, sys
from pathlib import Path
from sat_replay.replay.engine import replay
for log in sys.argv[1:]:
    replay(Path(log), "random", Path(log + ".out.mcap"), mode="open")
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
"""
PEAK_RSS_BOUND_KB = 1_000_000
"""A safety net only: the worst inputs peak near 175 MB, 20 MB over a clean log of the same
flight (docs/robustness.md)."""


@pytest.mark.slow
def test_the_worst_inputs_stay_within_a_memory_bound(flight: Recorded, tmp_path: Path) -> None:
    i = next(j for j in flight.indices(DetectionSet) if flight.messages[j][2].detections)
    last = flight.indices(UavState)[-1]
    logs = [
        flight.with_length(i, "detections", 200_000).write(tmp_path / "many.mcap"),
        flight.with_value(last, "t_s", 1e300).write(tmp_path / "late.mcap"),
    ]
    proc = subprocess.run(
        [sys.executable, "-c", _PEAK_RSS, *map(str, logs)],
        capture_output=True,
        text=True,
        check=True,
        timeout=300,
    )
    peak_kb = int(proc.stdout.split()[-1])
    assert peak_kb < PEAK_RSS_BOUND_KB, f"peak RSS {peak_kb} kB"


# --- fuzzing -----------------------------------------------------------------------------------


def _write_or_none(rec: Recorded, folder: Path) -> Path | None:
    try:
        return rec.write(folder / "fuzz.mcap")
    except LogWriteError:  # a value the format itself cannot hold: not a log
        return None


def _exits_0_or_2(commands: list[list[str]]) -> None:
    for args in commands:
        run = run_cli(args, SECONDS)
        assert run.code in (0, 2), (args, run.code, run.stderr)
        if run.code == 2:
            assert len(run.stderr.strip().splitlines()) == 1, run.stderr


@pytest.mark.fuzz
@pytest.mark.parametrize("log", ["sim", "flight"])
def test_replay_of_hostile_contents_exits_0_or_2_in_bounded_time(
    sim: Recorded, flight: Recorded, log: str
) -> None:
    base = sim if log == "sim" else flight

    @fuzz_settings(ci_examples=4)
    @given(rec=hostile(base))
    def replays(rec: Recorded) -> None:
        with tempfile.TemporaryDirectory() as tmp:
            path = _write_or_none(rec, Path(tmp))
            if path is None:
                return
            modes = ["open", "closed"] if log == "sim" else ["open"]
            _exits_0_or_2(
                [
                    [
                        "replay",
                        str(path),
                        "--planner",
                        "random",
                        "--mode",
                        m,
                        "--out",
                        f"{tmp}/{m}.mcap",
                    ]
                    for m in modes
                ]
            )

    replays()


@pytest.mark.fuzz
def test_compare_view_and_info_of_hostile_contents_exit_0_or_2(sim: Recorded) -> None:
    @fuzz_settings(ci_examples=4)
    @given(rec=hostile(sim))
    def reads(rec: Recorded) -> None:
        with tempfile.TemporaryDirectory() as tmp:
            path = _write_or_none(rec, Path(tmp))
            if path is None:
                return
            _exits_0_or_2(
                [
                    ["info", str(path), "--json"],
                    ["compare", str(path), "--json"],
                    ["view", str(path), "--rrd", f"{tmp}/v.rrd"],
                ]
            )

    reads()
