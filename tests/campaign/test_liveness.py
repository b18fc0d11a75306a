"""A campaign's output folder has one writer at a time, and a campaign never waits for ever:
two ``--resume`` on the same folder fly each run once (the second is refused with one line),
and a campaign whose cluster lost every worker (started with Ctrl-C ignored, as with
``trap '' INT``) ends with an error naming the runs it could not finish."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from collections.abc import Iterator
from pathlib import Path

import polars as pl
import pytest

from sat_replay.campaign.store import (
    KEY,
    CampaignLockedError,
    load_results,
    lock_path,
    locked_store,
    part_files,
)
from tests.campaign.test_dask import CAMPAIGN, campaign, report
from tests.support.dask_cluster import DASK, dask_cluster

GRID = ["--planners", "random", "--duration", "30"]


def _raw_rows(out: Path) -> pl.DataFrame:
    """Every row of every part, duplicates included (load_results would hide them)."""
    return pl.concat([pl.read_parquet(p) for p in part_files(out)])


def test_the_lock_refuses_a_second_holder_and_names_the_first(tmp_path: Path) -> None:
    out = tmp_path / "c.parquet"
    probe = textwrap.dedent(
        f"""
        from pathlib import Path
        from sat_replay.campaign.store import CampaignLockedError, locked_store
        try:
            with locked_store(Path({str(out)!r})):
                print("locked")
        except CampaignLockedError as exc:
            print(exc)
        """
    )
    with locked_store(out) as made:
        assert made and lock_path(out).exists()
        other = subprocess.run(
            [sys.executable, "-c", probe], capture_output=True, text=True, timeout=60
        )
        assert other.stdout.strip() == (
            f"--out {out} is being written by another campaign (process {os.getpid()}); "
            "wait for it to end or choose another --out"
        )
        with pytest.raises(CampaignLockedError), locked_store(out):  # another descriptor too
            pass
    assert not out.exists()  # made for the lock alone, so removed again
    other = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True)
    assert other.stdout.strip() == "locked"


@pytest.mark.slow
def test_two_resumes_on_the_same_output_fly_each_run_once(tmp_path: Path) -> None:
    out = tmp_path / "c.parquet"
    assert report(campaign(*GRID, "--runs", "10", "--out", str(out), "--workers", "1"))["ran"] == 10
    args = [*CAMPAIGN, *GRID, "--runs", "20", "--out", str(out), "--resume", "--workers", "1"]
    procs = [
        subprocess.Popen(
            [*args, "--json"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        for _ in range(2)
    ]
    results = [(p.wait(timeout=300), *p.communicate()) for p in procs]
    codes = sorted(code for code, _, _ in results)
    assert codes == [0, 2], results
    refused = next(err for code, _, err in results if code == 2)
    assert refused.strip().splitlines() == [
        next(line for line in refused.splitlines() if "is being written by another" in line)
    ]
    ran = next(json.loads(out_text.splitlines()[-1]) for code, out_text, _ in results if code == 0)
    assert (ran["skipped"], ran["ran"]) == (10, 10)
    rows = _raw_rows(out)
    assert rows.height == 20 and rows.select(KEY).is_unique().all()
    assert load_results(out).height == 20


@pytest.fixture
def lone_worker(tmp_path: Path) -> Iterator[tuple[str, subprocess.Popen[bytes]]]:
    """A `dask scheduler` and one `dask worker --no-nanny` (nothing restarts it once killed)."""
    if not DASK.exists():
        pytest.skip(f"dask command line not found at {DASK}")
    with dask_cluster(tmp_path, ["--no-nanny"]) as cluster:
        yield cluster


@pytest.mark.slow
def test_a_campaign_whose_workers_died_ends_naming_the_runs_it_lost(
    tmp_path: Path, lone_worker: tuple[str, subprocess.Popen[bytes]]
) -> None:
    address, worker = lone_worker
    out = tmp_path / "c.parquet"
    proc = subprocess.Popen(
        [*CAMPAIGN, "--planners", "random", "--duration", "300", "--runs", "12", "--batch", "1",
         "--out", str(out), "--scheduler", address, "--no-worker-timeout", "5"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN),  # trap '' INT
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None and not part_files(out):
            time.sleep(0.05)
        assert part_files(out), "no run finished"
        worker.kill()
        _, err = proc.communicate(timeout=120)  # bounded: 5 s without a worker, then the end
    finally:
        proc.kill()
    assert proc.returncode == 2, err[-2000:]
    line = err.strip().splitlines()[-1]
    assert line.startswith("sat-replay: error: the cluster has had no worker for 5 s; ")
    kept = load_results(out)
    lost = int(line.split("; ")[1].split()[0])
    assert kept.height >= 1 and kept.height + lost == 12
    assert "random (default) run " in line and "continue with --resume" in line
