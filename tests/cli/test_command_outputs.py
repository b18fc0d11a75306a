"""Outputs and exit codes of the commands: a full disk is one line and keeps an older output;
``check`` finds nested logs and refuses a folder without any; ``campaign`` exits 1 naming its
failed runs; a campaign's folder is read as it is by polars and pyarrow."""

from __future__ import annotations

import hashlib
import json
import resource
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import polars as pl
import pyarrow.parquet as pq
import pytest

from sat_replay.campaign.spec import CampaignSpec
from sat_replay.campaign.store import LEGACY_MANIFEST, manifest_path, open_store
from sat_replay.cli.app import main

FILE_LIMIT_BYTES = 16 * 1024
"""Writes past this fail with EFBIG in the child (RLIMIT_FSIZE): a disk that fills up."""


def _run(args: list[str], cwd: Path, file_limit: bool = False) -> subprocess.CompletedProcess[str]:
    def limit() -> None:
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (FILE_LIMIT_BYTES, FILE_LIMIT_BYTES))

    return subprocess.run(
        [sys.executable, "-m", "sat_replay", *args],
        cwd=cwd,
        preexec_fn=limit if file_limit else None,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.fixture(scope="module")
def mission(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("outputs") / "mission.mcap"
    with pytest.raises(SystemExit) as done:
        main(["simulate", "sat", "--planner", "random", "--duration", "30", "--out", str(out)])
    assert done.value.code in (0, None)
    return out


@pytest.mark.parametrize(
    "args",
    [
        ["simulate", "sat", "--planner", "random", "--duration", "60", "--out", "old.mcap"],
        ["replay", "mission.mcap", "--planner", "random", "--out", "old.mcap"],
        ["recover", "mission.mcap", "old.mcap", "--force"],
    ],
    ids=["simulate", "replay", "recover"],
)
def test_a_full_disk_is_one_line_and_keeps_the_existing_output(
    args: list[str], mission: Path, tmp_path: Path
) -> None:
    shutil.copy(mission, tmp_path / "mission.mcap")
    old = tmp_path / "old.mcap"
    old.write_bytes(b"an older log, kept as it was" * 10)
    before = _sha(old)
    done = _run(args, tmp_path, file_limit=True)
    assert done.returncode == 2, done.stderr
    assert len(done.stderr.strip().splitlines()) == 1, done.stderr
    assert "too large" in done.stderr.lower()
    assert _sha(old) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mission.mcap", "old.mcap"]


def test_a_failed_simulate_does_not_leave_a_stub_over_the_old_log(tmp_path: Path) -> None:
    old = tmp_path / "old.mcap"
    old.write_bytes(b"old")
    done = _run(["simulate", "sat", "--duration", "nan", "--out", "old.mcap"], tmp_path)
    assert done.returncode == 2 and "--duration" in done.stderr
    assert old.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["old.mcap"]


def test_check_finds_the_logs_of_nested_folders(mission: Path, tmp_path: Path) -> None:
    nested = tmp_path / "logs" / "random" / "area_x=1000"
    nested.mkdir(parents=True)
    shutil.copy(mission, nested / "run-0.mcap")
    done = _run(["check", "--baseline", "logs", "--candidate", "random", "--json"], tmp_path)
    assert done.returncode in (0, 1), done.stderr
    rows = json.loads(done.stdout)
    assert [r["log"] for r in rows] == ["random/area_x=1000/run-0.mcap"]


def test_check_exits_2_on_a_folder_without_logs(tmp_path: Path) -> None:
    (tmp_path / "empty" / "sub").mkdir(parents=True)
    done = _run(["check", "--baseline", "empty", "--candidate", "random"], tmp_path)
    assert done.returncode == 2
    assert "no mission log" in done.stderr and len(done.stderr.strip().splitlines()) == 1


def test_campaign_exits_1_naming_the_failed_runs(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from sat_replay.campaign import runner
    from sat_replay.campaign.store import PartWriter, result_schema

    def failing_campaign(spec: CampaignSpec, out: Path, **_: object) -> runner.CampaignReport:
        open_store(out, spec, resume=False)  # every run of the campaign failed
        writer = PartWriter(out, result_schema(spec.scenario, spec.axis_keys))
        for task in spec.tasks():
            planner, setting, run = task.key
            row = {"planner": planner, "setting": setting, "run": run, "seed": run}
            writer.add({**row, "error": "RuntimeError: solver blew up"})
        writer.close()
        return runner.CampaignReport(out, spec.runs, 0, spec.runs, spec.runs, False)

    monkeypatch.setattr(runner, "run_campaign", failing_campaign)
    monkeypatch.chdir(tmp_path)
    args = ["campaign", "--planners", "random", "--runs", "2", "--duration", "5"]
    with pytest.raises(SystemExit) as done:
        main([*args, "--out", "r.parquet", "--json"])
    err = capsys.readouterr().err
    assert done.value.code == 1
    assert "2 run(s) failed: random - run 0 (RuntimeError: solver blew up)" in err, err


def _spec() -> CampaignSpec:
    return CampaignSpec(scenario="sat", planners=("random",), axes=(), runs=1, duration_s=5.0)


def test_a_campaign_folder_is_read_as_it_is_by_polars_and_pyarrow(tmp_path: Path) -> None:
    from sat_replay.campaign.store import PartWriter, result_schema

    out = tmp_path / "r.parquet"
    spec = _spec()
    open_store(out, spec, resume=False)
    writer = PartWriter(out, result_schema("sat", spec.axis_keys), batch_rows=1)
    for run in range(3):
        writer.add({"planner": "random", "setting": "", "run": run, "seed": run})
    writer.close()
    assert {p.suffix for p in out.iterdir()} == {".parquet"}
    assert manifest_path(out).is_file()
    assert pl.read_parquet(out).height == 3
    assert pq.read_table(out).num_rows == 3


def test_resume_moves_a_manifest_kept_inside_the_folder_beside_it(tmp_path: Path) -> None:
    out = tmp_path / "r.parquet"
    spec = _spec()
    open_store(out, spec, resume=False)
    manifest_path(out).rename(out / LEGACY_MANIFEST)  # the layout of older campaigns
    open_store(out, spec, resume=True)
    assert not (out / LEGACY_MANIFEST).exists() and manifest_path(out).is_file()
