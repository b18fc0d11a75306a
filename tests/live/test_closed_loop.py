"""The closed loop over loopback MAVLink: ``record --planner visitation --targets ny-alesund
--guide`` against the simulated ArduPlane (a separate process, 10x faster than real time,
recorded with --time-scale 10). The vehicle flies the uploaded plans (its track passes by each
plan's first waypoint before the next plan), and the mission scores as ``simulate`` of the same
scenario does: H within 0.03, the mean position uncertainty within 10 %, the same number of
replans give or take one. The live log replays open-loop with the same planner."""

from __future__ import annotations

import itertools
import signal
import time
from pathlib import Path

import numpy as np
import pytest

from sat_replay.errors import SatReplayError
from sat_replay.log.reader import MissionReader
from sat_replay.mission.run import prepare, run_prepared
from sat_replay.outputs import partial_path
from sat_replay.replay.engine import replay
from sat_replay.scenarios.ny_alesund import NyAlesundScenarioParams
from tests.support.live import (
    events,
    free_udp_port,
    json_report,
    parse_packets,
    raw_packets,
    record,
    sim_vehicle,
    started,
    wait_until_bound,
)

pytestmark = pytest.mark.slow
DURATION_S = 100.0
SPEEDUP = 10
DEFAULTS = NyAlesundScenarioParams()
ORIGIN = f"{DEFAULTS.latitude_deg},{DEFAULTS.longitude_deg}"


@pytest.fixture(scope="module")
def flown(tmp_path_factory: pytest.TempPathFactory) -> dict:
    tmp = tmp_path_factory.mktemp("closed")
    port = free_udp_port()
    live = tmp / "live.mcap"
    with started(
        record(
            port,
            live,
            "--planner",
            "visitation",
            "--targets",
            "ny-alesund",
            "--guide",
            "--fence-radius",
            "5000",
            "--origin",
            ORIGIN,
            "--duration",
            str(DURATION_S),
            "--time-scale",
            str(SPEEDUP),
            "--heartbeat-timeout",
            "30",
        ),
        "record",
    ) as recorder:
        wait_until_bound(port)
        with started(
            sim_vehicle(port, "--origin", ORIGIN, "--speedup", str(SPEEDUP), "--wait-for-gcs"),
            "sim-vehicle",
        ) as vehicle:
            code, out, err = recorder.finish(timeout_s=90)
            assert code == 0, err
            summary = json_report(out)
            vehicle.signal(signal.SIGTERM)
            sim_code, sim_out, sim_err = vehicle.finish(timeout_s=30)
            assert sim_code == 0, sim_err
    simulated = tmp / "simulated.mcap"
    result = run_prepared(prepare("ny-alesund", "visitation", 0, {}, {}, DURATION_S), simulated)
    return {
        "live": live,
        "summary": summary,
        "vehicle": json_report(sim_out),
        "simulated": result,
        "tmp": tmp,
    }


def test_the_mission_scores_as_in_simulation(flown: dict) -> None:
    summary, simulated = flown["summary"], flown["simulated"]
    assert summary["stopped_by"] == "duration"
    assert abs(summary["score_H"] - simulated.score_h) <= 0.03
    assert abs(summary["replans"] - simulated.replans) <= 1
    with MissionReader(flown["live"]) as reader:
        tracks = [obj for _, _, obj in reader.messages(["/estimate/tracks"])]
    sigma = np.mean([np.mean([t.position_uncertainty_m2 for t in s.tracks]) for s in tracks])
    assert sigma == pytest.approx(simulated.mean_position_uncertainty_m2, rel=0.10)


def test_the_vehicle_flies_the_plans(flown: dict) -> None:
    with MissionReader(flown["live"]) as reader:
        plans = [obj for _, _, obj in reader.messages(["/plan"])]
        track = np.array([(s.t_s, s.x_m, s.y_m) for _, _, s in reader.messages(["/uav/1/state"])])
    assert len(plans) >= 3
    passes = []
    for plan, following in itertools.pairwise(plans):
        first = plan.uavs[0].waypoints[0]
        during = track[(track[:, 0] >= plan.t_s) & (track[:, 0] <= following.t_s + 1.0)]
        passes.append(np.hypot(during[:, 1] - first.x_m, during[:, 2] - first.y_m).min())
    # The autopilot takes a waypoint within its 52.5 m acceptance radius, or when it passes it
    # abeam (Fossen 10.3.2), which behind a sharp turn can be up to a turn radius (105 m) off.
    assert max(passes) <= 105.0, passes
    assert sum(p > 60.0 for p in passes) <= 1, passes


def test_every_command_and_ack_is_in_the_log(flown: dict) -> None:
    names = [e.name for e in events(flown["live"])]
    uploads = sum(1 for e in events(flown["live"]) if "MISSION_COUNT" in e.message)
    accepted = sum(1 for e in events(flown["live"]) if "MAV_MISSION_ACCEPTED" in e.message)
    assert uploads >= 3 and accepted == uploads
    assert "guidance_engaged" in names and "loiter_started" in names
    assert flown["vehicle"]["missions_accepted"] == uploads
    sent = [m.get_type() for raw, m in parse_packets(raw_packets(flown["live"])) if raw.sent]
    assert sent.count("MISSION_COUNT") == uploads
    assert set(sent) <= {
        "HEARTBEAT",
        "MISSION_COUNT",
        "MISSION_ITEM_INT",
        "MISSION_SET_CURRENT",
        "COMMAND_LONG",
    }
    received = flown["vehicle"]["received"]
    assert received["MISSION_COUNT"] == uploads
    assert received["MISSION_ITEM_INT"] == sent.count("MISSION_ITEM_INT")


def test_the_live_log_replays_open_loop(flown: dict) -> None:
    out = flown["tmp"] / "replayed.mcap"
    result = replay(flown["live"], "visitation", out, mode="open")
    assert result.mode == "open" and result.mission.replans == flown["summary"]["replans"]
    assert result.diverged_at_s is None
    assert result.mission.score_h == pytest.approx(flown["summary"]["score_H"], abs=0.03)
    assert Path(out).is_file()


def test_guided_repositioning_and_sigterm(tmp_path: Path) -> None:
    """``--guide-by reposition``: a DO_REPOSITION per waypoint, the next one when the vehicle
    reports the point reached; SIGTERM ends the recording with a finished log."""
    port = free_udp_port()
    live = tmp_path / "reposition.mcap"
    args = ["--planner", "visitation", "--targets", "ny-alesund", "--guide", "--guide-by"]
    args += ["reposition", "--fence-radius", "5000", "--origin", ORIGIN]
    args += ["--time-scale", str(SPEEDUP), "--heartbeat-timeout", "30"]
    with started(record(port, live, *args), "record") as recorder:
        wait_until_bound(port)
        with started(
            sim_vehicle(port, "--origin", ORIGIN, "--speedup", str(SPEEDUP), "--wait-for-gcs"),
            "sim-vehicle",
        ) as vehicle:
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline and not _has_event(
                partial_path(live), "loiter_started"
            ):
                time.sleep(0.3)
            recorder.signal(signal.SIGTERM)
            code, out, err = recorder.finish(timeout_s=30)
            assert code == 0, err
            vehicle.signal(signal.SIGTERM)
            vehicle.finish(timeout_s=30)
    assert json_report(out)["stopped_by"] == "stop"
    with MissionReader(live) as reader:
        assert reader.summary.complete
    log = events(live)
    names = [e.name for e in log]
    assert "loiter_started" in names and "waypoint_reached" in names
    assert any("DO_REPOSITION waypoint 0" in e.message for e in log)
    assert any("COMMAND_ACK DO_REPOSITION MAV_RESULT_ACCEPTED" in e.message for e in log)
    assert any(e.name == "flight_mode" and "GUIDED" in e.message for e in log)
    sent = {m.get_type() for raw, m in parse_packets(raw_packets(live)) if raw.sent}
    assert sent == {"HEARTBEAT", "COMMAND_INT"}


def _has_event(path: Path, name: str) -> bool:
    """Whether the log, being written, holds the event yet (its complete chunks are read)."""
    try:
        return any(e.name == name for e in events(path))
    except SatReplayError:  # not there yet, or cut inside its first chunk
        return False
