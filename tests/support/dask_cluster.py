"""A `dask scheduler` on 127.0.0.1 (a free port) and its workers, as separate processes, for
the campaign tests that need a real cluster."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

DASK = Path(sys.executable).with_name("dask")


@contextmanager
def dask_cluster(
    folder: Path, worker_args: Sequence[str] = ("--nworkers", "1")
) -> Iterator[tuple[str, subprocess.Popen[bytes]]]:
    """(scheduler address, worker process): one `dask worker ... worker_args` with one thread,
    all torn down after (terminated, killed if they linger)."""
    info = folder / "scheduler.json"
    quiet = subprocess.DEVNULL
    sched = subprocess.Popen(
        [DASK, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
         "--scheduler-file", str(info)],
        cwd=folder,
        stdout=quiet,
        stderr=quiet,
    )  # fmt: skip
    procs = [sched]
    try:
        deadline = time.monotonic() + 60
        while not info.exists() and time.monotonic() < deadline:
            time.sleep(0.2)
        assert info.exists(), "dask scheduler did not start"
        time.sleep(0.2)  # the file is written in one go, but let it land
        address = json.loads(info.read_text())["address"]
        worker = subprocess.Popen(
            [DASK, "worker", address, *worker_args, "--nthreads", "1", "--no-dashboard"],
            cwd=folder,
            stdout=quiet,
            stderr=quiet,
        )
        procs.append(worker)
        yield address, worker
    finally:
        for proc in reversed(procs):
            proc.terminate()
        for proc in reversed(procs):
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
