"""Run a campaign through Dask distributed and stream its rows to the result folder.

The client submits one task per (planner, setting, run) still to do, collects them with
``as_completed`` as they finish, in whatever order, and hands each row to a
:class:`~sat_replay.campaign.store.PartWriter`, holding the output folder's lock throughout
(:func:`~sat_replay.campaign.store.locked_store`). Every wait is bounded: the client polls for
finished runs, a stop request (Ctrl-C, SIGTERM, :mod:`sat_replay.stop`) ends the campaign as
interrupted within a poll, and a cluster that has had no worker for ``no_worker_s`` (its
workers died and were not replaced) ends it with :class:`LostRunsError` naming the runs not
finished; the finished ones are written either way. Workers are processes with one thread each:
a mission is CPU-bound Python, which threads would serialise on the GIL. By default the cluster
is a ``LocalCluster`` on this machine; with ``scheduler`` it is any running Dask cluster whose
workers have the same ``sat_replay`` and planners installed (and, for ``log_dir``, see the same
file system).
"""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sat_replay import stop
from sat_replay.campaign.execute import failed_row, run_one
from sat_replay.campaign.spec import CampaignSpec, RunTask, check_planners
from sat_replay.campaign.store import (
    PartWriter,
    check_store,
    finished_keys,
    locked_store,
    open_store,
    result_schema,
)
from sat_replay.errors import ParameterError, SatReplayError
from sat_replay.mission.run import prepare

WORKER_WAIT_S = 60.0
"""How long to wait for a first worker on an existing cluster before giving up."""
NO_WORKER_S = 60.0
"""How long a running campaign waits for a worker once its cluster has none left."""
POLL_S = 0.1
"""How often the client looks for finished runs, a stop request and live workers."""
_WORKER_CHECK_S = 2.0
_NAMED_RUNS = 5


class ClusterError(SatReplayError):
    """The Dask scheduler cannot be reached or has no workers."""


class LostRunsError(ClusterError):
    """The cluster lost its workers: the runs not finished are named."""

    def __init__(self, idle_s: float, lost: list[RunTask], out: Path | None = None) -> None:
        self.lost = [t.key for t in lost]
        named = "; ".join(f"{p} {s or '(default)'} run {r}" for p, s, r in self.lost[:_NAMED_RUNS])
        more = f" and {len(self.lost) - _NAMED_RUNS} more" if len(self.lost) > _NAMED_RUNS else ""
        kept = f"; the finished runs are in {out}, continue with --resume" if out else ""
        super().__init__(
            f"the cluster has had no worker for {idle_s:.0f} s; {len(self.lost)} runs not "
            f"finished: {named}{more}{kept}"
        )


class CampaignCallbacks:
    """Progress hooks; the defaults do nothing (the CLI's progress bar overrides them)."""

    def on_start(self, total: int, skipped: int) -> None:
        """``total`` runs will be submitted; ``skipped`` were already finished (resume)."""

    def on_result(self, row: Mapping[str, Any]) -> None:
        """One run finished (``row["error"]`` is set when it failed)."""


@dataclass(frozen=True)
class CampaignReport:
    out: Path
    planned: int
    """Runs in the whole campaign (planners × settings × runs)."""
    skipped: int
    """Runs already in ``out`` and not run again."""
    ran: int
    """Runs finished (and written) by this call."""
    failed: int
    """Of ``ran``, the runs whose row carries an error."""
    interrupted: bool


def validate(spec: CampaignSpec) -> None:
    """Check planners, their parameters and every setting on the client, so a typo fails at
    once (exit 2) and not as hundreds of failed rows: each setting's world is built once and
    each planner made once (both cheap next to a mission)."""
    check_planners(spec.planners)
    settings = spec.settings()
    for setting in settings:
        prepare(spec.scenario, spec.planners[0], 0, dict(setting), {}, spec.duration_s)
    for planner in spec.planners:
        params = dict(spec.planner_params.get(planner, {}))
        prepare(spec.scenario, planner, 0, dict(settings[0]), params, spec.duration_s)


def run_campaign(
    spec: CampaignSpec,
    out: Path,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    resume: bool = False,
    retry_failed: bool = False,
    log_dir: Path | None = None,
    batch_rows: int = 10,
    flush_s: float = 60.0,
    callbacks: CampaignCallbacks | None = None,
    no_worker_s: float = NO_WORKER_S,
) -> CampaignReport:
    """Run every run of ``spec`` not yet in ``out`` and stream the rows there.

    A stop request (:mod:`sat_replay.stop`; a KeyboardInterrupt too) stops the campaign
    cleanly: the finished rows are written, the pending tasks cancelled, and the report says
    ``interrupted``; ``resume=True`` continues. Raises CampaignLockedError when another
    campaign writes ``out``, LostRunsError when the cluster has had no worker for
    ``no_worker_s`` seconds.
    """
    if workers is not None and workers < 1:
        raise ParameterError(f"--workers must be at least 1, got {workers}")
    if retry_failed and not resume:
        raise ParameterError("--retry-failed only makes sense with --resume")
    if not no_worker_s > 0:
        raise ParameterError(f"--no-worker-timeout must be > 0 s, got {no_worker_s}")
    callbacks = callbacks or CampaignCallbacks()
    validate(spec)
    check_store(out, spec, resume)  # refused before the lock: a bad --out leaves nothing
    # Under the lock what is done cannot change; a folder made for it and left empty (a
    # cluster that cannot be reached) is removed again.
    with locked_store(out):
        exists = check_store(out, spec, resume)
        done = finished_keys(out, retry_failed) if exists else set()
        log_root = str(log_dir.resolve()) if log_dir is not None else None
        all_tasks = spec.tasks(log_root)
        todo = [t for t in all_tasks if t.key not in done]
        skipped = len(all_tasks) - len(todo)
        callbacks.on_start(len(todo), skipped)
        ran = failed = 0
        interrupted = False
        if todo:
            with dask_client(scheduler, workers) as client:
                open_store(out, spec, resume)
                schema = result_schema(spec.scenario, spec.axis_keys)
                writer = PartWriter(out, schema, batch_rows, flush_s)
                try:
                    with stop.polling():
                        for row in _stream(client, todo, no_worker_s, out):
                            writer.add(row)
                            ran += 1
                            failed += row["error"] is not None
                            callbacks.on_result(row)
                    interrupted = stop.requested()
                except KeyboardInterrupt:
                    interrupted = True
                finally:
                    writer.close()
        elif not exists:
            open_store(out, spec, resume)
    return CampaignReport(out, len(all_tasks), skipped, ran, failed, interrupted)


def _stream(
    client: Any, tasks: list[RunTask], no_worker_s: float, out: Path | None = None
) -> Iterator[dict[str, Any]]:
    """Rows of ``tasks`` as they finish; a task that raised on the cluster (worker lost,
    cancelled) still yields its row, with the error. Ends early, without error, on a stop
    request; raises LostRunsError when no worker has been seen for ``no_worker_s``."""
    from distributed import as_completed

    by_future = {client.submit(run_one, task, pure=False): task for task in tasks}
    finished = as_completed(by_future)
    watch = _WorkerWatch(client, no_worker_s)
    try:
        while by_future and not stop.requested():
            batch = finished.next_batch(block=False)
            if not batch:
                if watch.idle_s() >= no_worker_s:
                    raise LostRunsError(watch.idle_s(), list(by_future.values()), out)
                time.sleep(POLL_S)
                continue
            for future in batch:
                task = by_future.pop(future)
                try:
                    row = future.result(timeout=no_worker_s)
                except Exception as exc:
                    row = failed_row(task, exc)
                future.release()
                yield row
    finally:
        if by_future:
            with contextlib.suppress(Exception):  # a cluster gone: nothing to cancel
                client.cancel(list(by_future))


class _WorkerWatch:
    """How long the cluster has had no worker (asked every couple of seconds, each question
    bounded in time; a scheduler that does not answer counts as having none)."""

    def __init__(self, client: Any, check_every_s: float) -> None:
        self.client = client
        self.every_s = min(_WORKER_CHECK_S, check_every_s / 4)
        self.last_seen = self.last_check = time.monotonic()

    def idle_s(self) -> float:
        now = time.monotonic()
        if now - self.last_check >= self.every_s:
            self.last_check = now
            try:
                alive = bool(self.client.nthreads(callback_timeout=_WORKER_CHECK_S * 5))
            except Exception:  # the scheduler is unreachable
                alive = False
            if alive:
                self.last_seen = now
        return now - self.last_seen


@contextmanager
def dask_client(scheduler: str | None, workers: int | None) -> Iterator[Any]:
    """A Dask client on ``scheduler``, or on a new local cluster of ``workers`` processes
    (default: one per core) with one thread each, closed on exit."""
    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout="15s")
        except (OSError, TimeoutError) as exc:
            raise ClusterError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
        try:
            try:
                client.wait_for_workers(1, timeout=WORKER_WAIT_S)
            except TimeoutError:
                raise ClusterError(
                    f"--scheduler {scheduler}: no worker joined within {WORKER_WAIT_S:.0f} s;"
                    " start one with: dask worker " + scheduler
                ) from None
            yield client
        finally:
            client.close()
        return
    n_workers = workers or os.cpu_count() or 1
    with (
        LocalCluster(
            n_workers=n_workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
            # no dashboard; its health/metrics HTTP server on a free local port, not 8787
            scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
        ) as cluster,
        Client(cluster) as client,
    ):
        yield client
