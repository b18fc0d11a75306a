"""Campaigns end to end through the CLI: on a real Dask scheduler and worker started here on
127.0.0.1, on a local cluster, interrupted and resumed. Tiny missions (30 s, cheap planners)."""

from __future__ import annotations

import contextlib
import io
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import polars as pl
import pytest

from sat_replay.campaign.execute import TIMING_COLUMNS
from sat_replay.campaign.store import KEY, load_results, part_files
from sat_replay.cli import campaign_commands  # noqa: F401  (registers the command)
from sat_replay.cli.app import main
from tests.support.dask_cluster import DASK, dask_cluster

GRID = ["--planners", "lawnmower,random", "--set", "area_x=1000,1400", "--duration", "30"]
CAMPAIGN = [sys.executable, "-m", "sat_replay.cli.campaign_commands", "campaign"]


@dataclass
class Outcome:
    returncode: int
    stdout: str
    stderr: str


def campaign(*args: str, check: bool = True) -> Outcome:
    """``sat-replay campaign ... --json`` in this process (its exit code and output)."""
    out, err = io.StringIO(), io.StringIO()
    code = 0
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            main(["campaign", *args, "--json"])
        except SystemExit as exc:
            code = int(exc.code or 0)
    result = Outcome(code, out.getvalue(), err.getvalue())
    if check:
        assert code == 0, result.stderr[-3000:]
    return result


def report(proc: Outcome) -> dict[str, object]:
    return json.loads(proc.stdout.strip().splitlines()[-1])


def comparable(out: Path) -> pl.DataFrame:
    """The rows with the machine-dependent columns dropped, in key order."""
    return load_results(out).drop(*TIMING_COLUMNS, "log").sort(list(KEY))


@pytest.fixture(scope="module")
def scheduler(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """`dask scheduler` and one `dask worker` on 127.0.0.1 (free port), torn down after."""
    if not DASK.exists():
        pytest.skip(f"dask command line not found at {DASK}")
    with dask_cluster(tmp_path_factory.mktemp("dask")) as (address, _):
        yield address


@pytest.mark.slow
def test_rows_on_a_dask_cluster_equal_the_local_rows(scheduler: str, tmp_path: Path) -> None:
    remote, local = tmp_path / "remote.parquet", tmp_path / "local.parquet"
    logs = tmp_path / "logs"
    r = report(
        campaign(*GRID, "--runs", "2", "--out", str(remote), "--scheduler", scheduler,
                 "--logs", str(logs))
    )  # fmt: skip
    assert (r["ran"], r["failed"], r["planned"]) == (8, 0, 8)
    assert report(campaign(*GRID, "--runs", "2", "--out", str(local), "--workers", "1"))["ran"] == 8
    a, b = comparable(remote), comparable(local)
    assert a.height == 8 and a["error"].null_count() == 8
    assert a.equals(b), f"{a}\n{b}"
    assert a["seed"].n_unique() == 4  # one per (setting, run), shared by the planners
    assert len(list(logs.rglob("*.mcap"))) == 8


@pytest.mark.slow
def test_resume_runs_only_the_missing_keys(scheduler: str, tmp_path: Path) -> None:
    out = tmp_path / "r.parquet"
    first = report(campaign(*GRID, "--runs", "1", "--out", str(out), "--scheduler", scheduler))
    assert first["ran"] == 4
    before = load_results(out)
    refused = campaign(
        *GRID, "--runs", "2", "--out", str(out), "--scheduler", scheduler, check=False
    )
    assert refused.returncode == 2 and "--resume" in refused.stderr
    again = campaign(*GRID, "--runs", "2", "--out", str(out), "--scheduler", scheduler, "--resume")
    assert (report(again)["skipped"], report(again)["ran"]) == (4, 4)
    after = load_results(out)
    assert after.height == 8 and after.select(KEY).is_unique().all()
    # the first runs were not flown again: their rows, wall times included, are unchanged
    kept = after.join(before.select(KEY), on=list(KEY), how="semi").sort(list(KEY))
    assert kept.equals(before.sort(list(KEY)))
    done = campaign(*GRID, "--runs", "2", "--out", str(out), "--scheduler", scheduler, "--resume")
    assert report(done)["ran"] == 0


@pytest.mark.slow
def test_an_interrupted_campaign_keeps_its_finished_runs(scheduler: str, tmp_path: Path) -> None:
    """Ctrl-C mid-campaign: the finished rows are on disk, exit 130, and --resume completes it
    to the same rows as an uninterrupted campaign."""
    out, whole = tmp_path / "cut.parquet", tmp_path / "whole.parquet"
    args = [*GRID, "--runs", "2", "--batch", "1", "--scheduler", scheduler]
    proc = subprocess.Popen(
        [*CAMPAIGN, *args, "--out", str(out), "--json"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None and len(part_files(out)) < 2:
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    kept = load_results(out)
    if proc.returncode == 0:  # it finished before the signal landed: nothing to interrupt
        pytest.skip("campaign finished before the interrupt")
    assert proc.returncode == 130, err[-2000:]
    assert "--resume" in err
    assert 2 <= kept.height < 8
    assert report(campaign(*args, "--out", str(out), "--resume"))["ran"] == 8 - kept.height
    campaign(*args, "--out", str(whole))
    assert comparable(out).equals(comparable(whole))


def test_bad_input_is_one_line_and_exit_2(tmp_path: Path) -> None:
    out = str(tmp_path / "r.parquet")
    for args, fragment in (
        (["--planners", "lawnmower", "--set", "area_q=1", "--runs", "1"], "area_q"),
        (["--planners", "nope", "--runs", "1"], "nope"),
        (["--planners", "lawnmower", "--runs", "0"], "--runs"),
        (["--planners", "lawnmower", "--runs", "1", "--scheduler", "tcp://127.0.0.1:9",
          "--workers", "2"], "--workers"),
    ):  # fmt: skip
        proc = campaign(*args, "--out", out, check=False)
        assert proc.returncode == 2, proc.stderr
        assert fragment in proc.stderr and "Traceback" not in proc.stderr
        assert len(proc.stderr.strip().splitlines()) == 1
