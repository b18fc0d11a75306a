"""Imported real flight -> mission log: provenance, GPS time, and virtual targets seen by the
simulated sensor from the recorded positions (checked by brute force, statistics and a Kalman
replay)."""

from __future__ import annotations

import functools
import hashlib
import json
import tempfile
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from sat_replay.importers import read_flight, write_mission
from sat_replay.importers.base import crop
from sat_replay.importers.errors import TargetSpecError
from sat_replay.log.reader import MissionReader
from sat_replay.observers.kalman import KalmanBank
from sat_replay.scenarios.ny_alesund import FIFTH_ICEBERG, ICEBERGS

CSV_GPS = "flights/arduplane_p23_csv/bin_parser_GPS.csv"
OUT = Path(tempfile.mkdtemp(prefix="sat_replay_mission_"))


@functools.cache
def plane(path: Path):
    return crop(read_flight("ardupilot", path), 0.0, 300.0)


def _read(out: Path) -> dict[str, list]:
    with MissionReader(out) as reader:
        topics: dict[str, list] = {"config": [reader.config]}
        for topic, _, obj in reader.messages():
            topics.setdefault(topic, []).append(obj)
    return topics


@functools.cache
def ny_alesund_log(path: Path, seed: int = 7) -> dict[str, list]:
    out = OUT / f"ny_{seed}.mcap"
    write_mission(plane(path), out, targets="ny-alesund", seed=seed)
    return _read(out)


def test_provenance_and_gps_time(shared_data: Path) -> None:
    log = ny_alesund_log(shared_data / CSV_GPS)
    config = log["config"][0]
    path = shared_data / CSV_GPS
    assert config.provenance["input_file"] == path.name
    assert config.provenance["input_sha256"] == hashlib.sha256(path.read_bytes()).hexdigest()
    assert config.provenance["gps_utc_at_t0"] == "2023-08-09T12:49:19.400Z"
    assert config.source == "import:ardupilot" and config.params["projection"] == "tmerc"
    assert config.params["fov_radius_m"] == 150.0 and config.params["targets"] == "ny-alesund"


def _uav_at(states: list, t: np.ndarray) -> np.ndarray:
    ts = np.array([s.t_s for s in states])
    return np.column_stack(
        [np.interp(t, ts, [s.x_m for s in states]), np.interp(t, ts, [s.y_m for s in states])]
    )


def test_icebergs_are_table_3_3_placed_under_the_flight(shared_data: Path) -> None:
    log = ny_alesund_log(shared_data / CSV_GPS)
    config = log["config"][0]
    scale = config.params["targets_scale"]
    assert 0 < scale < 1
    last = log["/truth/targets"][-1]
    xy = {t.target_id: (t.x_m, t.y_m) for t in last.targets}
    table = dict(enumerate([(x, y) for x, y, _ in ICEBERGS] + [FIFTH_ICEBERG[:2]]))
    for a in table:  # every pairwise distance is Table 3.3's times one scale
        for b in table:
            if a < b:
                d_table = np.hypot(*np.subtract(table[a], table[b]))
                assert np.hypot(*np.subtract(xy[a], xy[b])) == pytest.approx(scale * d_table)
    states = log["/uav/0/state"]
    x = [s.x_m for s in states]
    y = [s.y_m for s in states]
    for tx, ty in xy.values():
        assert min(x) <= tx <= max(x) and min(y) <= ty <= max(y)
    # the fifth iceberg enters at 100 s, as in the trial
    assert all(len(t.targets) == 4 for t in log["/truth/targets"] if t.t_s < 100.0 - 1e-9)
    first_seen_4 = min(
        s.t_s for s in log["/detections"] if any(d.target_id == 4 for d in s.detections)
    )
    assert first_seen_4 >= 100.0


def test_detections_are_exactly_the_targets_in_the_fov(shared_data: Path) -> None:
    log = ny_alesund_log(shared_data / CSV_GPS)
    scans = log["/detections"]
    truth = {t.t_s: t for t in log["/truth/targets"]}
    t = np.array([s.t_s for s in scans])
    assert np.allclose(t / 0.5, np.round(t / 0.5))  # the sensor grid, 2 Hz
    uav = _uav_at(log["/uav/0/state"], t)
    residuals = []
    for scan, p in zip(scans, uav, strict=True):
        targets = truth[scan.t_s].targets
        inside = {g.target_id for g in targets if np.hypot(g.x_m - p[0], g.y_m - p[1]) <= 150.0}
        assert {d.target_id for d in scan.detections} == inside
        where = {g.target_id: (g.x_m, g.y_m) for g in targets}
        residuals += [np.subtract((d.x_m, d.y_m), where[d.target_id]) for d in scan.detections]
    r = np.array(residuals)
    assert len(r) > 500
    # R = 5 I m^2 (Table 3.3): mean 0 and variance 5 per axis, by 99.9 % intervals
    n = len(r)
    assert np.all(np.abs(r.mean(axis=0)) < 3.3 * np.sqrt(5.0 / n))
    lo, hi = stats.chi2.ppf([0.0005, 0.9995], n - 1) * 5.0 / (n - 1)
    assert np.all((r.var(axis=0, ddof=1) > lo) & (r.var(axis=0, ddof=1) < hi))


def test_same_seed_same_detections(shared_data: Path) -> None:
    a = ny_alesund_log(shared_data / CSV_GPS, 7)["/detections"]
    b = ny_alesund_log(shared_data / CSV_GPS, 8)["/detections"]
    out = OUT / "again.mcap"
    write_mission(plane(shared_data / CSV_GPS), out, targets="ny-alesund", seed=7)
    assert _read(out)["/detections"] == a
    assert a != b


def test_kalman_bank_replays_the_detections(shared_data: Path) -> None:
    """The observers run open-loop over the imported flight: a bank stepped on the filter grid
    (dt 0.1 s) fuses every scan, and ends near the (static) icebergs."""
    log = ny_alesund_log(shared_data / CSV_GPS)
    bank = KalmanBank(np.diag([0.5, 0.5, 0.0, 0.0]), 5.0 * np.eye(2), 0.1, (0.0, 0.0))
    for scan in log["/detections"]:
        bank.step(scan.t_s, scan.detections)
    truth = {t.target_id: (t.x_m, t.y_m) for t in log["/truth/targets"][-1].targets}
    for target_id, mean in zip(bank.target_ids, bank.means(), strict=True):
        assert np.hypot(*(mean[:2] - truth[target_id])) < 3.0


def test_target_file_csv_and_json(shared_data: Path, tmp_path: Path) -> None:
    flight = plane(shared_data / CSV_GPS)
    csv_file = tmp_path / "targets.csv"
    csv_file.write_text("id,x,y,vx,vy\n3,-100,120,1.5,-0.5\n9,50,200,0,0\n")
    json_file = tmp_path / "targets.json"
    json_file.write_text(
        json.dumps(
            {
                "targets": [
                    {"target_id": 3, "x_m": -100, "y_m": 120, "vx_mps": 1.5, "vy_mps": -0.5},
                    {"id": 9, "x": 50, "y": 200},
                ]
            }
        )
    )
    logs = []
    for spec in (csv_file, json_file):
        out = tmp_path / (spec.suffix[1:] + ".mcap")
        write_mission(flight, out, targets=str(spec), fov_radius_m=80.0, seed=1)
        logs.append(_read(out))
    assert logs[0]["/detections"] == logs[1]["/detections"]
    assert logs[0]["config"][0].params["fov_radius_m"] == 80.0
    for truth in logs[0]["/truth/targets"]:  # constant velocity, no process noise
        moving = next(t for t in truth.targets if t.target_id == 3)
        assert (moving.x_m, moving.y_m) == pytest.approx(
            (-100 + 1.5 * truth.t_s, 120 - 0.5 * truth.t_s), abs=1e-9
        )
    uav = _uav_at(logs[0]["/uav/0/state"], np.array([s.t_s for s in logs[0]["/detections"]]))
    for scan, p in zip(logs[0]["/detections"], uav, strict=True):
        for d in scan.detections:  # inside 80 m (plus the noise, 5 sigma)
            assert np.hypot(d.x_m - p[0], d.y_m - p[1]) < 80.0 + 5 * np.sqrt(5.0)
    bad = tmp_path / "bad.csv"
    bad.write_text("id,x\n1,2\n")
    with pytest.raises(TargetSpecError, match="no y"):
        write_mission(flight, tmp_path / "bad.mcap", targets=str(bad))
    with pytest.raises(TargetSpecError, match="neither a scenario"):
        write_mission(flight, tmp_path / "bad.mcap", targets="no-such-set")
