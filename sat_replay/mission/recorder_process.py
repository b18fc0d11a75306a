"""Recording on the second core: the MCAP sink's encoding, compression and writing run in a
child process, so a simulation pays only for handing its records over.

Encoding a mission's ~60 000 messages in Python costs about a quarter of the CPU time of an 1800 s
simulation (docs/benchmarks.md); done here in a forked child (like a ROS bag recorder, a process of
its own), the simulation's wall time grows by a few per cent (docs/benchmarks.md). The parent keeps
each record as a plain tuple and sends a batch through a pipe every 10 s of mission (a chunk's span)
or every ``batch`` records; the child writes them in the order sent, with the same
:class:`MissionWriter` calls as :class:`McapSink`, so the log holds the same messages in the same
order (tests/test_recorder_process.py).

The pipe carries pickles made by this process for its own child, never anything read from a
log; a live link's raw packets cross it as ``bytes`` values, data the child writes as they
are. A write error in the child (disk full, ...) is reported back and raised as
``LogWriteError`` a few batches later or at :meth:`close`. :meth:`close` sends the last batch
and the mission's end (the ``sat_replay.mission_end`` record, when given), and returns once
the child has written the summary and footer, fsynced the file and, with ``publish_to``,
renamed it into place (:func:`sat_replay.outputs.publish`); :meth:`discard` ends it
unpublished and removes it.

The child runs in a session of its own and ignores SIGINT, SIGTERM and SIGHUP: a signal to the
whole process group (Ctrl-C, a closed terminal, ``kill -- -PGID``, even SIGKILL) reaches only
the parent, which stops the mission and closes the log (:mod:`sat_replay.stop`), or dies. A
parent that dies lets the child finish the log with what it was sent, at most the last 10 s of
mission: it writes the end record itself (cut short where the records stop) and publishes the
log as :meth:`close` would. Where a child cannot be forked (no ``fork`` start method, or inside
a daemonic worker) :func:`open_recorder` falls back to the in-process sink.
"""

from __future__ import annotations

import contextlib
import io
import math
import multiprocessing
import multiprocessing.connection
import os
import pickle
import signal
import weakref
from pathlib import Path
from typing import Any, NamedTuple

from sat_replay.durable import fsync_file
from sat_replay.log import topics
from sat_replay.log.errors import LogWriteError
from sat_replay.log.fix import GeoFix
from sat_replay.log.writer import MissionWriter
from sat_replay.mission.recorder import McapSink
from sat_replay.outputs import publish
from sat_replay.types import (
    Detection,
    DetectionSet,
    Event,
    MavlinkRaw,
    MissionConfig,
    MissionEnd,
    NvpSet,
    NvpWindow,
    Plan,
    ProbabilityGrid,
    TargetTruth,
    TrackEstimate,
    TrackSet,
    TruthSet,
    UavState,
)

_BATCH = 4096
SEND_SPAN_S = 10.0
"""A batch goes to the child every 10 s of mission (the span of a log chunk), on the first UAV
state or estimate at or past that time: what a crash of this process can lose, as a crash of
the writer loses its chunk."""
PARENT_LOST = "the mission process ended without closing the log"
"""The reason of the end record a child writes when its parent died."""
_CHECK_EVERY_SENDS = 8
_PARENT_ENDS: weakref.WeakSet[multiprocessing.connection.Connection] = weakref.WeakSet()
"""The parent-side pipe ends of the live recorders of this process (closed in each child)."""
_STATE, _SCAN, _TRUTH, _ESTIMATES, _PLAN, _EVENT, _FIX, _RAW = range(8)


class RecordBatcher:
    """The simulation's side of the background recorder: every record kept as a plain tuple,
    and a batch handed to :meth:`_deliver` every 10 s of mission (or every ``batch`` records).
    tools/bench_handover.py measures this part alone, with batches pickled and dropped."""

    def __init__(self, batch: int = _BATCH) -> None:
        self._batch: list[tuple[Any, ...]] = []
        self._batch_size = batch
        self._send_at_s = SEND_SPAN_S

    # --- the Sink protocol ---------------------------------------------------------------

    def uav_state(self, s: UavState) -> None:
        self._batch.append(
            (_STATE, s.uav_id, s.t_s, s.x_m, s.y_m, s.heading_rad, s.speed_mps, s.turn_rate_rps)
        )
        if s.t_s >= self._send_at_s or len(self._batch) >= self._batch_size:
            self._send_due(s.t_s)

    def scan(self, scan: DetectionSet) -> None:
        self._scan(scan, topics.DETECTIONS)

    def truth_scan(self, scan: DetectionSet) -> None:
        self._scan(scan, topics.TRUTH_DETECTIONS)

    def _scan(self, scan: DetectionSet, topic: str) -> None:
        detections = scan.detections
        items = tuple([(d.target_id, d.x_m, d.y_m) for d in detections]) if detections else ()
        self._batch.append((_SCAN, scan.t_s, scan.uav_id, items, topic))

    def truth(self, truth: TruthSet) -> None:
        targets = [(g.target_id, g.x_m, g.y_m, g.vx_mps, g.vy_mps) for g in truth.targets]
        self._batch.append((_TRUTH, truth.t_s, targets))

    def estimates(self, tracks: TrackSet, grid: ProbabilityGrid | None, nvp: NvpSet) -> None:
        # Plain tuples pickle several times faster than the frozen dataclasses, the grid too
        # (docs/benchmarks.md, Recording overhead).
        track_items = [(e.target_id, e.mean, e.covariance, e.age_s) for e in tracks.tracks]
        tentative = [(e.target_id, e.mean, e.covariance, e.age_s) for e in tracks.tentative]
        windows = [(w.target_id, w.nvp_s, w.deadline_s, w.probability) for w in nvp.windows]
        grid_item = None
        if grid is not None:
            grid_item = (
                grid.t_s,
                grid.origin_x_m,
                grid.origin_y_m,
                grid.cell_size_m,
                grid.nx,
                grid.ny,
                grid.values,
            )
        self._batch.append(
            (_ESTIMATES, tracks.t_s, track_items, tentative, grid_item, nvp.t_s, windows)
        )
        if tracks.t_s >= self._send_at_s:
            self._send_due(tracks.t_s)

    def plan(self, plan: Plan) -> None:
        self._batch.append((_PLAN, plan))

    def event(self, event: Event) -> None:
        self._batch.append((_EVENT, event))

    def geo_fix(self, f: GeoFix) -> None:
        self._batch.append(
            (
                _FIX,
                f.uav_id,
                f.t_s,
                f.latitude_deg,
                f.longitude_deg,
                f.altitude_m,
                f.bearing_rad,
                f.velocity_east_mps,
                f.velocity_north_mps,
            )
        )

    def mavlink_raw(self, r: MavlinkRaw) -> None:
        self._batch.append(
            (_RAW, r.t_s, r.system_id, r.component_id, r.message_id, bytes(r.data), r.bad, r.sent)
        )
        if len(self._batch) >= self._batch_size:
            self._send()

    def _send_due(self, t_s: float) -> None:
        """Send now, and next once the mission is 10 s further on than ``t_s``."""
        if t_s >= self._send_at_s:
            self._send_at_s = t_s + SEND_SPAN_S
        self._send()

    def _send(self) -> None:
        batch, self._batch = self._batch, []
        self._deliver(batch)

    def _deliver(self, batch: list[tuple[Any, ...]]) -> None:
        raise NotImplementedError


class BackgroundMcapSink(RecordBatcher):
    """The MCAP sink of :mod:`sat_replay.mission.recorder`, written by a forked child."""

    def __init__(
        self,
        path: Path,
        config: MissionConfig,
        batch: int = _BATCH,
        write_fix: bool = True,
        publish_to: Path | None = None,
    ) -> None:
        super().__init__(batch)
        self.path = Path(path)
        self.publish_to = publish_to
        context = multiprocessing.get_context("fork")
        child_records, self._records = context.Pipe(duplex=False)  # (receiving, sending)
        self._errors, child_errors = context.Pipe(duplex=False)
        # Opening the log here, before the fork, reports a bad path at once, in this process.
        writer = MissionWriter(self.path, config, write_fix=write_fix)
        _PARENT_ENDS.update((self._records, self._errors))
        self._process = context.Process(
            target=_child_main,
            args=(writer, child_records, child_errors, publish_to),
            name=f"sat-replay recorder {self.path.name}",
            daemon=False,
        )
        self._process.start()
        child_records.close()
        child_errors.close()
        writer.abandon()  # the child owns the file now
        self._sends = 0
        self._closed = False
        self._published = False
        self._error_raised = False  # the child's error has been raised once already

    def close(self, end: MissionEnd | None = None) -> None:
        """Send what is left and ``end`` (the log's end record, when given), wait until the
        child has finished the log (summary, footer, fsync) and renamed it to ``publish_to``,
        and raise its error if it had one (the log is then finished but not renamed)."""
        if self._closed:
            return
        self._closed = True
        try:
            if not self._error_raised:
                self._send()
        finally:
            error = self._finish(end, publish=not self._error_raised)
        self._published = not error and not self._error_raised and self.publish_to is not None
        if error and not self._error_raised:
            raise LogWriteError(self.path, error)

    def discard(self) -> None:
        """End the recording of a run that failed: the log is finished, not renamed, and
        removed (its name is free again)."""
        if not self._closed:
            self._closed = True
            self._finish(None, publish=False)
        if not self._published:
            self.path.unlink(missing_ok=True)

    def join(self, timeout_s: float | None = None) -> None:
        """After :meth:`close`: wait until the child has exited (the log is fsynced by then)."""
        self._process.join(timeout_s)

    # --- internals ------------------------------------------------------------------------

    def _deliver(self, batch: list[tuple[Any, ...]]) -> None:
        if self._error_raised:  # the child writes nothing more after an error
            return
        self._sends += 1
        if self._sends % _CHECK_EVERY_SENDS == 0:
            self._raise_child_error()
        if not batch:
            return
        try:
            self._records.send_bytes(pickle_batch(batch))
        except (BrokenPipeError, OSError):
            self._raise_child_error()
            self._error_raised = True
            raise LogWriteError(self.path, "the recorder process is gone") from None

    def _raise_child_error(self) -> None:
        """Raise the error the child reported, if it reported one by now."""
        if self._errors.poll():
            try:
                kind, message = self._errors.recv()
            except EOFError:
                self._error_raised = True
                raise LogWriteError(self.path, "the recorder process is gone") from None
            if kind == "error":
                self._error_raised = True
                raise LogWriteError(self.path, message)

    def _finish(self, end: MissionEnd | None, publish: bool) -> str:
        """Tell the child how the log ends, end the stream, wait for it; its error or ""."""
        with contextlib.suppress(OSError):  # the child is gone: _wait_closed says how it ended
            self._records.send_bytes(pickle.dumps(_Close(end, publish)))
        self._records.close()
        error = self._wait_closed()
        _PARENT_ENDS.discard(self._records)
        _PARENT_ENDS.discard(self._errors)
        self._errors.close()
        multiprocessing.active_children()  # reaps recorders that have exited
        return error

    def _wait_closed(self) -> str:
        """The child's first error ("" for none), once it says the log is closed."""
        error = ""
        while True:
            try:
                kind, message = self._errors.recv()
            except EOFError:  # the child died before it could say so
                self._process.join()
                return error or f"the recorder process ended with code {self._process.exitcode}"
            if kind == "closed":
                return error
            error = error or message


class _Close(NamedTuple):
    """The parent's last message: the end record to write (None: none), and whether to
    publish the log (False: the run failed, the parent removes it)."""

    end: MissionEnd | None
    publish: bool


def _child_main(
    writer: MissionWriter,
    records: multiprocessing.connection.Connection,
    status: multiprocessing.connection.Connection,
    publish_to: Path | None,
) -> None:
    """Write every batch received until the parent's close message (or, if the parent dies,
    the end of the stream), then finish the log, publish it, say so, and exit."""
    _detach()
    failed = False
    close: _Close | None = None
    last_t_s = 0.0
    try:
        while True:
            try:
                message = pickle.loads(records.recv_bytes())
            except EOFError:
                break
            if isinstance(message, _Close):
                close = message
                break
            if failed:
                continue
            try:
                _write_batch(writer, message)
                last_t_s = max(last_t_s, _batch_time(message))
            except LogWriteError as exc:
                status.send(("error", str(exc).removeprefix(f"{writer.path}: ")))
                failed = True
            except Exception as exc:  # a bad record: report it, keep what was written
                status.send(("error", f"recording failed: {type(exc).__name__}: {exc}"))
                failed = True
    finally:
        if close is None:  # the parent died: the log ends, cut short, where its records stop
            close = _Close(MissionEnd(True, last_t_s, writer.config.duration_s, PARENT_LOST), True)
        failed = not _finish_log(writer, status, close, failed, publish_to) or failed
        status.close()
        os._exit(1 if failed else 0)  # skip atexit handlers and buffers inherited by the fork


def _detach() -> None:
    """Leave the parent's session and process group, so that a signal to the group does not
    kill the recorder before it has finished the log, and ignore the stop signals sent to this
    process alone: the parent ends the recording (or dies, which ends it too)."""
    os.setsid()
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, signal.SIG_IGN)
    for inherited in list(_PARENT_ENDS):  # the fork copied the parents' ends of every pipe:
        inherited.close()  # closed here, so a parent closing its end is seen as end of stream


def _finish_log(
    writer: MissionWriter,
    status: multiprocessing.connection.Connection,
    close: _Close,
    failed: bool,
    publish_to: Path | None,
) -> bool:
    """End record (unless the writing failed), summary, footer, fsync, rename; False when
    closing failed. Says "closed" to a parent that still listens."""
    end, publish_log = close
    try:
        if end is not None and not failed:
            writer.write_mission_end(end)
        writer.close(sync=False)
        if publish_log and not failed and publish_to is not None:
            publish(writer.path, publish_to)  # fsyncs the data, then the rename
        else:
            fsync_file(writer.path)
        _tell(status, ("closed", ""))
        return True
    except (LogWriteError, OSError) as exc:
        _tell(status, ("error", f"closing the log: {exc}"))
        _tell(status, ("closed", ""))
        return False


def _tell(status: multiprocessing.connection.Connection, message: tuple[str, str]) -> None:
    with contextlib.suppress(OSError):  # a parent gone, or done waiting: nobody hears
        status.send(message)


def _batch_time(batch: list[tuple[Any, ...]]) -> float:
    """The mission time of a batch's last record (batches are sent in time order)."""
    if not batch:
        return 0.0
    record = batch[-1]
    kind = record[0]
    t_s = record[1].t_s if kind in (_PLAN, _EVENT) else record[2 if kind in (_STATE, _FIX) else 1]
    return float(t_s) if math.isfinite(t_s) else 0.0


def pickle_batch(batch: list[tuple[Any, ...]]) -> memoryview:
    """The batch pickled without a memo ("fast" mode), which takes fewer of the handover's
    instructions (docs/benchmarks.md, Recording overhead). Safe here: records, plans and events are
    trees (no object refers back to itself); a value met twice is written twice."""
    buffer = io.BytesIO()
    pickler = pickle.Pickler(buffer, pickle.HIGHEST_PROTOCOL)
    pickler.fast = True
    pickler.dump(batch)
    return buffer.getbuffer()


def _write_batch(writer: MissionWriter, batch: list[tuple[Any, ...]]) -> None:
    for record in batch:
        kind = record[0]
        if kind == _STATE:
            writer.write_uav_state(UavState(*record[1:]))
        elif kind == _SCAN:
            _, t_s, uav_id, items, topic = record
            detections = tuple(Detection(*item) for item in items)
            writer.write_detections(DetectionSet(t_s, uav_id, detections), topic)
        elif kind == _TRUTH:
            _, t_s, targets = record
            writer.write_truth(TruthSet(t_s, tuple(TargetTruth(*g) for g in targets)))
        elif kind == _ESTIMATES:
            _, t_s, track_items, tentative, grid, nvp_t_s, windows = record
            confirmed = tuple(TrackEstimate(*e) for e in track_items)
            writer.write_tracks(
                TrackSet(t_s, confirmed, tuple(TrackEstimate(*e) for e in tentative))
            )
            if grid is not None:
                writer.write_grid(ProbabilityGrid(*grid))
            writer.write_nvp(NvpSet(nvp_t_s, tuple(NvpWindow(*w) for w in windows)))
        elif kind == _PLAN:
            writer.write_plan(record[1])
        elif kind == _EVENT:
            writer.write_event(record[1])
        elif kind == _FIX:
            writer.write_geo_fix(GeoFix(*record[1:]))
        else:
            writer.write_mavlink_raw(MavlinkRaw(*record[1:]))


def can_fork_recorder() -> bool:
    """True when a recorder child can be forked here."""
    return (
        "fork" in multiprocessing.get_all_start_methods()
        and not multiprocessing.current_process().daemon
    )


def open_recorder(
    path: Path,
    config: MissionConfig,
    background: bool | None = None,
    write_fix: bool = True,
    publish_to: Path | None = None,
) -> McapSink | BackgroundMcapSink:
    """The MCAP sink for a mission, writing ``path`` and, with ``publish_to``, renaming it
    there once finished: in a child process when ``background`` (None: when one can be forked
    and ``SAT_REPLAY_RECORDER`` is not ``inline``), else in this process. ``write_fix=False``
    for a source that gives the autopilots' own fixes."""
    if background is None:
        background = os.environ.get("SAT_REPLAY_RECORDER", "") != "inline"
    if background and can_fork_recorder():
        return BackgroundMcapSink(path, config, write_fix=write_fix, publish_to=publish_to)
    return McapSink(path, config, write_fix=write_fix, publish_to=publish_to)
