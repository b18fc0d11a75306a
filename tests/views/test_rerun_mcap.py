"""A mission log opens in Rerun: ``rerun mcap convert`` turns ``/uav/<id>/fix`` into GeoPoints
(read back from the .rrd with rerun.chunk.RrdReader), ``rerun mcap check`` finds no issue, and
``rerun rrd verify`` accepts the converted .rrd. Skipped when the rerun CLI is not installed."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest

from sat_replay.geodesy import LocalProjection
from sat_replay.log.fix import fix_from_state
from sat_replay.types import UavState
from tests.support.synthetic_mission import SMALL, write_mission

RERUN = shutil.which("rerun", path=str(Path(sys.executable).parent)) or shutil.which("rerun")
pytestmark = pytest.mark.skipif(RERUN is None, reason="the rerun CLI is not installed")
ENV = {**os.environ, "RERUN_ANALYTICS": "0"}


def rerun(*args: str) -> subprocess.CompletedProcess[str]:
    assert RERUN is not None
    return subprocess.run(
        [RERUN, *args], capture_output=True, text=True, env=ENV, timeout=300, check=False
    )


@pytest.fixture(scope="module")
def mission(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[Any]]:
    path = tmp_path_factory.mktemp("rerun") / "mission.mcap"
    objects = write_mission(path, replace(SMALL, duration_s=25.0, uavs=2), chunk_size_bytes=16384)
    return path, objects


def geo_points(rrd: Path, entity: str) -> list[tuple[int, tuple[float, float]]]:
    """(log time ns, (lat, lon)) of every GeoPoints row of an entity in an .rrd."""
    from rerun.chunk import RrdReader

    rows = []
    for chunk in RrdReader(rrd).stream().collect().stream():
        if chunk.entity_path != entity:
            continue
        batch = chunk.to_record_batch()
        if "GeoPoints:positions" not in batch.schema.names:
            continue
        times = batch.column("message_log_time").cast("int64").to_pylist()
        for t, positions in zip(
            times, batch.column("GeoPoints:positions").to_pylist(), strict=True
        ):
            (position,) = positions
            rows.append((t, (position[0], position[1])))
    return sorted(rows)


def test_convert_decodes_fixes_into_geo_points(
    mission: tuple[Path, list[Any]], tmp_path: Path
) -> None:
    path, objects = mission
    rrd = tmp_path / "out.rrd"
    proc = rerun("mcap", "convert", str(path), "-o", str(rrd))
    assert proc.returncode == 0, proc.stderr
    projection = LocalProjection(SMALL.origin)
    for uav in (0, 1):
        want = [
            (round(o.t_s * 1e9), fix_from_state(o, projection))
            for o in objects
            if isinstance(o, UavState) and o.uav_id == uav
        ]
        got = geo_points(rrd, f"/uav/{uav}/fix")
        assert [t for t, _ in got] == [t for t, _ in want]
        for (_, (lat, lon)), (_, fix) in zip(got, want, strict=True):
            assert lat == pytest.approx(fix.latitude_deg, abs=1e-9)
            assert lon == pytest.approx(fix.longitude_deg, abs=1e-9)


def converts_and_verifies(log: Path, rrd: Path) -> None:
    proc = rerun("mcap", "convert", str(log), "-o", str(rrd))
    assert proc.returncode == 0, proc.stderr
    proc = rerun("rrd", "verify", str(rrd))
    assert proc.returncode == 0, proc.stderr[-2000:]


def test_converted_log_passes_rrd_verify(mission: tuple[Path, list[Any]], tmp_path: Path) -> None:
    """Each fix carries its UAV's colour: Rerun wrote fixes without one as GeoPoints whose
    colour column ``rrd verify`` rejected."""
    path, _ = mission
    converts_and_verifies(path, tmp_path / "out.rrd")
    colours = {fix_colours(tmp_path / "out.rrd", f"/uav/{uav}/fix") for uav in (0, 1)}
    assert len(colours) == 2 and all(len(c) == 1 for c in colours)  # one per UAV


def fix_colours(rrd: Path, entity: str) -> frozenset[int]:
    """The packed RGBA colours of an entity's GeoPoints in an .rrd."""
    from rerun.chunk import RrdReader

    colours: set[int] = set()
    for chunk in RrdReader(rrd).stream().collect().stream():
        batch = chunk.to_record_batch()
        if chunk.entity_path == entity and "GeoPoints:colors" in batch.schema.names:
            colours.update(c for row in batch.column("GeoPoints:colors").to_pylist() for c in row)
    return frozenset(colours)


def check_rows(output: str) -> list[list[str]]:
    """The table rows of ``rerun mcap check``: status, id, chunks, topic, issues."""
    lines = output.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("Status"))
    return [line.split(None, 4) for line in lines[start + 2 :] if line.strip()]


@pytest.mark.parametrize("full", [False, True], ids=["structure", "full-decode"])
def test_check_reports_no_issue(mission: tuple[Path, list[Any]], full: bool) -> None:
    path, _ = mission
    proc = rerun("mcap", "check", *(["--full"] if full else []), str(path))
    assert proc.returncode == 0, proc.stderr
    rows = check_rows(proc.stdout)
    assert {r[3] for r in rows} >= {"/uav/0/fix", "/uav/1/state", "/plan", "/events"}
    assert all(r[0] == "ok" and r[4] == "—" for r in rows), proc.stdout


def test_check_would_see_an_issue(tmp_path: Path) -> None:
    """The check is not vacuous: chunks written out of time order are flagged."""
    path = tmp_path / "bad.mcap"
    backwards = [UavState(0, (99 - k) * 0.1, 0.0, 0.0, 0.0, 1.0) for k in range(100)]
    write_mission(path, SMALL, backwards, chunk_size_bytes=300, write_fix=False)
    proc = rerun("mcap", "check", str(path))
    rows = check_rows(proc.stdout)
    assert rows and rows[0][0] == "PROBLEM"


def test_recovered_log_converts(mission: tuple[Path, list[Any]], tmp_path: Path) -> None:
    from sat_replay.log import recover

    path, _ = mission
    cut = tmp_path / "cut.mcap"
    data = path.read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    recover(cut, tmp_path / "rec.mcap")
    proc = rerun("mcap", "check", str(tmp_path / "rec.mcap"))
    assert all(r[0] == "ok" for r in check_rows(proc.stdout)), proc.stdout
    rrd = tmp_path / "rec.rrd"
    converts_and_verifies(tmp_path / "rec.mcap", rrd)
    assert geo_points(rrd, "/uav/0/fix")
