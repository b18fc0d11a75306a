"""The MAVLink link of a live recording: the pymavlink connection, the thread that reads it, and
the health of each vehicle's link.

The link thread does all the I/O: it stamps every packet with the mission time it arrived
(:class:`~sat_replay.live.clock.MissionClock`; on a UDP link from the kernel's timestamp of its
datagram, so a thread held up still times it right), keeps it raw (:class:`MavlinkRaw`; bytes the
parser cannot frame are merged into one ``bad`` record per burst), hands it to the handlers that
must answer at once (guidance: a mission upload answers each MISSION_REQUEST within a
millisecond, whatever the planner is doing), and queues everything for the mission loop, which
drains the queue up to each of its steps (:meth:`MavlinkLink.drain`). A packet sent is queued
raw too (``sent``), so the log holds every byte that crossed the link.

What the link sends on its own, and only when asked: a GCS HEARTBEAT once a second
(``gcs_heartbeat``; a ``udpout:`` link needs one for the other end to learn where to send), and
REQUEST_DATA_STREAM (all streams at ``request_streams_hz``) to each vehicle when it is first
heard and when its link comes back. Everything else is guidance's.

Mission time starts when the recording asks (:meth:`MavlinkLink.wait_for`, at the first good
fix). A vehicle is a system whose HEARTBEAT names an autopilot (not MAV_AUTOPILOT_INVALID) and
is not a ground station. Its link is lost when nothing came from it for ``link_timeout_s`` of
mission time, and back at its next packet; both are events, and handlers are told.
"""

from __future__ import annotations

import contextlib
import errno
import os
import socket
import struct
import sys
import threading
import time
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from sat_replay.errors import SatReplayError
from sat_replay.live.clock import MissionClock
from sat_replay.mission.source import AutopilotEvent
from sat_replay.types import Event, MavlinkRaw

GCS_SYSTEM_ID = 255
"""The recorder's MAVLink system id (a ground station's usual one)."""
GCS_COMPONENT_ID = 190
"""MAV_COMP_ID_MISSIONPLANNER: what autopilots expect of a ground station."""
MAV_AUTOPILOT_INVALID = 8
MAV_TYPE_GCS = 6
MAV_DATA_STREAM_ALL = 0
HEARTBEAT_PERIOD_S = 1.0
"""GCS heartbeat period, wall seconds (MAVLink's 1 Hz)."""
POLL_S = 0.005
"""Longest wait of the link thread for a packet before it runs the handlers' timers."""
_SO_TIMESTAMPNS = 35
"""Linux's SO_TIMESTAMPNS (and SCM_TIMESTAMPNS), which Python's socket module does not name."""
_TIMESPEC = struct.Struct("qq")
_UDP_MAX_BYTES = 65535
SOCKET_BUFFER_BYTES = 4 << 20
"""A UDP link's receive buffer: the datagrams of ~1 s of a 50x-speed replay (~3000 a second),
so none is lost while the recording sets up its world and planner."""
GARBAGE_EVENT_EVERY_S = 5.0
_REMEMBERED = frozenset({"HEARTBEAT", "GLOBAL_POSITION_INT"})
"""At most one event about unparsable bytes per this much mission time (they are counted)."""


class LinkError(SatReplayError):
    """A link that cannot be opened, or no vehicle on it."""


@dataclass(frozen=True)
class Inbound:
    """One item the link thread queued for the loop, at mission time ``t_s``: a parsed packet
    (``message``, a pymavlink message), a raw record, an event, or an autopilot event."""

    t_s: float
    message: Any = None
    raw: MavlinkRaw | None = None
    event: Event | None = None
    autopilot_event: AutopilotEvent | None = None


class LinkHandler(Protocol):
    """What runs in the link thread beside the reading: guidance."""

    def on_message(self, t_s: float, message: Any) -> None: ...
    def on_link(self, t_s: float, system_id: int, up: bool) -> None: ...
    def poll(self, t_s: float) -> None: ...


@dataclass
class VehicleLink:
    """What the link knows of one vehicle: ids, packet counts, times (mission s), link state."""

    system_id: int
    component_id: int
    autopilot: int
    vehicle_type: int
    first_s: float
    last_s: float
    messages: int = 0
    lost: bool = False
    lost_since_s: float = 0.0
    losses: int = 0
    recent: deque[float] = field(default_factory=lambda: deque(maxlen=200))
    """Mission times of its latest position packets, for the fix rate."""

    def fix_rate_hz(self, now_s: float, window_s: float = 5.0) -> float:
        times = [t for t in self.recent if t >= now_s - window_s]
        return len(times) / window_s if times else 0.0


def is_good(message: Any) -> bool:
    """A packet the dialect knows, with ids a MAVLink header can hold (pymavlink gives bytes it
    cannot frame as BAD_DATA, and a packet of an unknown id, whose checksum it cannot check, as
    UNKNOWN_<id>)."""
    try:
        return (
            message.get_msgId() >= 0
            and 0 <= message.get_srcSystem() <= 255
            and 0 <= message.get_srcComponent() <= 255
        )
    except (AttributeError, TypeError):
        return False


def is_vehicle_heartbeat(message: Any) -> bool:
    return (
        message.get_type() == "HEARTBEAT"
        and message.autopilot != MAV_AUTOPILOT_INVALID
        and message.type != MAV_TYPE_GCS
    )


def open_connection(url: str, baud: int) -> Any:
    """A pymavlink connection on ``url`` (any connection string pymavlink takes; a serial
    device at ``baud``). Raises LinkError with one line saying why it cannot be opened."""
    if Path(url).is_file():
        raise LinkError(
            f"--mavlink {url}: a file, not a link (a recorded log is read with sat-replay import)"
        )
    os.environ.setdefault("MAVLINK20", "1")  # parse and send MAVLink 2 (v1 is parsed too)
    from pymavlink import mavutil

    try:
        connection = mavutil.mavlink_connection(
            url,
            baud=baud,
            source_system=GCS_SYSTEM_ID,
            source_component=GCS_COMPONENT_ID,
            dialect="ardupilotmega",
            autoreconnect=url.startswith("tcp:"),
            retries=0,
        )
    except Exception as exc:  # pymavlink raises whatever its transport raises
        raise LinkError(f"--mavlink {url}: cannot open the link ({exc})") from None
    port = getattr(connection, "port", None)
    if isinstance(port, socket.socket) and port.type == socket.SOCK_DGRAM:
        with contextlib.suppress(OSError):  # the kernel caps it at net.core.rmem_max
            port.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, SOCKET_BUFFER_BYTES)
        _time_datagrams(connection, port)
    return connection


def _time_datagrams(connection: Any, port: socket.socket) -> None:
    """Give a pymavlink UDP connection the kernel's arrival time of each datagram
    (``connection.arrival_monotonic``, on the monotonic clock): a reader held up (a busy
    machine, the interpreter busy elsewhere) still times each packet when it arrived. Linux
    only (SO_TIMESTAMPNS); elsewhere packets are timed when read. The replacement ``recv``
    keeps pymavlink's own (mavutil.mavudp.recv): the same return values and client tracking."""
    if sys.platform != "linux" or not hasattr(port, "recvmsg") or struct.calcsize("l") != 8:
        return  # SO_TIMESTAMPNS hands a struct timespec of two 64-bit longs
    try:
        port.setsockopt(socket.SOL_SOCKET, _SO_TIMESTAMPNS, 1)
    except OSError:
        return
    space = socket.CMSG_SPACE(_TIMESPEC.size)

    def recv(n: int | None = None) -> bytes | str:
        try:
            data, ancillary, _, address = port.recvmsg(_UDP_MAX_BYTES, space)
        except OSError as exc:
            if exc.errno in (errno.EAGAIN, errno.EWOULDBLOCK, errno.ECONNREFUSED):
                return ""
            raise
        for level, kind, payload in ancillary:
            if level == socket.SOL_SOCKET and kind == _SO_TIMESTAMPNS:
                seconds, nanoseconds = _TIMESPEC.unpack_from(payload)
                wall = seconds + nanoseconds * 1e-9
                connection.arrival_monotonic = wall - (time.time() - time.monotonic())
        if connection.udp_server:
            connection.clients.add(address)
            connection.clients_last_alive[address] = time.time()
        elif connection.broadcast:
            connection.last_address = address
        return data

    connection.recv = recv


class MavlinkLink:
    """A live link (see the module docstring). ``connection`` is a pymavlink connection."""

    def __init__(
        self,
        connection: Any,
        url: str,
        clock: MissionClock,
        *,
        link_timeout_s: float = 3.0,
        gcs_heartbeat: bool = False,
        request_streams_hz: float = 0.0,
    ) -> None:
        self.connection = connection
        self.url = url
        self.clock = clock
        self.link_timeout_s = link_timeout_s
        self.gcs_heartbeat = gcs_heartbeat
        self.request_streams_hz = request_streams_hz
        self.vehicles: dict[int, VehicleLink] = {}
        self.received = 0
        self.sent = 0
        self.bad_bytes = 0
        self.handler_errors = 0
        self._handlers: list[LinkHandler] = []
        self._new_handlers: list[LinkHandler] | None = None
        self._latest: dict[tuple[int, str], tuple[float, Any]] = {}
        """Each system's latest packet of the kinds a late handler needs."""
        self._queue: deque[Inbound] = deque()
        self._bad = bytearray()
        self._bad_reason = ""
        self._garbage_reported_s = -GARBAGE_EVENT_EVERY_S
        self._garbage_unreported = 0
        self._next_heartbeat_wall = 0.0
        self._heard_vehicle = False
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._lock = threading.Lock()

    @property
    def mav(self) -> Any:
        """The pymavlink encoder (builds messages: ``mav.mission_count_encode(...)``)."""
        return self.connection.mav

    # --- before the thread: waiting for the vehicle ---------------------------------------

    def wait_for(
        self,
        accept: Callable[[Any], bool],
        timeout_s: float,
        stop: threading.Event,
        *,
        start_clock: bool = False,
    ) -> Any | None:
        """Read in this thread until a packet for which ``accept`` is true (returned),
        ``timeout_s`` wall seconds pass or ``stop`` is set (None). With ``start_clock`` the
        mission clock starts at that packet (t = 0; packets before it are stamped 0). Every
        packet is queued as usual."""
        deadline = time.monotonic() + timeout_s
        while not stop.is_set():
            now = time.monotonic()
            if now >= deadline:
                return None
            if self.gcs_heartbeat and now >= self._next_heartbeat_wall:
                self._send_heartbeat(now)
            message = self._read(min(0.05, deadline - now))
            if message is None:
                self._flush_bad(self.clock.now_s())
                continue
            if not self._heard_vehicle and is_vehicle_heartbeat(message):
                self._heard_vehicle = True
                self._next_heartbeat_wall = 0.0  # answer at once: the vehicle end knows us now
            found = is_good(message) and accept(message)
            if found and start_clock and not self.clock.started:
                self.clock.start(getattr(self.connection, "arrival_monotonic", None))
                self._receive(0.0, message)
            else:
                self._receive(self._arrival_s(self.clock.now_s()), message)
            if self.gcs_heartbeat and time.monotonic() >= self._next_heartbeat_wall:
                self._send_heartbeat(time.monotonic())
            if found:
                return message
        return None

    # --- the thread -----------------------------------------------------------------------

    def start(self, handlers: Sequence[LinkHandler] = ()) -> None:
        """Read on in the link thread, running ``handlers``."""
        self._handlers = list(handlers)
        self._thread = threading.Thread(target=self._run, name="sat-replay link", daemon=True)
        self._thread.start()

    def set_handlers(self, handlers: Sequence[LinkHandler]) -> None:
        """Run ``handlers`` in the link thread from now on; they are first handed each vehicle's
        latest HEARTBEAT and GLOBAL_POSITION_INT, so they know the vehicles at once."""
        self._new_handlers = list(handlers)

    def stop(self, drain_s: float = 10.0) -> None:
        """End the thread (within ~0.1 s), queue what had arrived by now and is still in the
        link's buffer (a thread that fell behind leaves it there; no handler runs on it), and
        close the connection. The drain ends at the first packet that arrived after this call
        (UDP: by its kernel timestamp), or after ``drain_s`` wall seconds. Idempotent."""
        if self._stop.is_set():
            return
        stopped = time.monotonic()
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
        self._handlers = []
        with contextlib.suppress(Exception):  # a broken link must not hide the recording's end
            while time.monotonic() < stopped + drain_s:
                message = self._read(0.0)
                if message is None:
                    break
                self._receive(self._arrival_s(self.clock.now_s()), message)
                if getattr(self.connection, "arrival_monotonic", stopped) > stopped:
                    break
            self._flush_bad(self.clock.now_s())
        with contextlib.suppress(Exception):
            self.connection.close()

    def drain(self, t_s: float) -> list[Inbound]:
        """What the thread queued up to mission time ``t_s``, in arrival order."""
        out = []
        queue = self._queue
        while queue and queue[0].t_s <= t_s:
            out.append(queue.popleft())
        return out

    def vehicle_links(self) -> list[VehicleLink]:
        """A copy of the vehicles' link states, for the status line."""
        with self._lock:
            return [
                VehicleLink(**{**v.__dict__, "recent": deque(v.recent)})
                for v in self.vehicles.values()
            ]

    def send(self, message: Any, t_s: float | None = None) -> None:
        """Send ``message`` and queue its bytes raw (``sent``). The link thread's (or, before
        it starts, the waiting thread's) only."""
        mav = self.connection.mav
        mav.send(message)
        self.sent += 1
        t_s = self.clock.now_s() if t_s is None else t_s
        raw = MavlinkRaw(
            t_s,
            int(mav.srcSystem),
            int(mav.srcComponent),
            int(message.get_msgId()),
            bytes(message.get_msgbuf()),
            sent=True,
        )
        self._queue.append(Inbound(t_s, raw=raw))

    def emit(self, t_s: float, event: Event) -> None:
        """Queue a mission event (handlers in the link thread use this)."""
        self._queue.append(Inbound(t_s, event=event))

    def emit_autopilot(self, t_s: float, event: AutopilotEvent) -> None:
        self._queue.append(Inbound(t_s, autopilot_event=event))

    def _run(self) -> None:
        errors_reported = 0
        while not self._stop.is_set():
            if self._new_handlers is not None:
                self._attach(self._new_handlers)
            try:
                message = self._read(POLL_S)
                now = self.clock.now_s()
                if message is not None:
                    self._receive(self._arrival_s(now), message)
                else:
                    self._flush_bad(now)
                self._poll(now)
            except Exception as exc:  # nothing from the link may end the recording
                self.handler_errors += 1
                if errors_reported < 20:
                    errors_reported += 1
                    self.emit(
                        self.clock.now_s(),
                        Event(
                            self.clock.now_s(),
                            "link_error",
                            f"{type(exc).__name__}: {exc}",
                            "error",
                        ),
                    )
                self._stop.wait(0.1)

    def _arrival_s(self, now_s: float) -> float:
        """Mission time the packet just parsed arrived: its datagram's kernel timestamp on a UDP
        link (right however late the thread reads it), else now."""
        arrival = getattr(self.connection, "arrival_monotonic", None)
        if arrival is None:
            return now_s
        return min(now_s, self.clock.at(arrival))

    def _attach(self, handlers: list[LinkHandler]) -> None:
        self._new_handlers = None
        for t_s, message in sorted(self._latest.values(), key=lambda item: item[0]):
            for handler in handlers:
                try:
                    handler.on_message(t_s, message)
                except Exception as exc:
                    self._handler_failed(t_s, handler, exc)
        self._handlers = handlers

    def _read(self, timeout_s: float) -> Any | None:
        message = self.connection.recv_msg()
        if message is None and timeout_s > 0:
            self.connection.select(timeout_s)
            message = self.connection.recv_msg()
        return message

    def _receive(self, t_s: float, message: Any) -> None:
        if not is_good(message):  # garbage, a bad CRC, an id the dialect lacks (unchecked)
            self._bad += bytes(message.get_msgbuf())
            reason = getattr(message, "reason", "") or f"unknown message {message.get_type()}"
            self._bad_reason = self._bad_reason or str(reason)
            return
        self._flush_bad(t_s)
        self.received += 1
        system_id = int(message.get_srcSystem())
        raw = MavlinkRaw(
            t_s,
            system_id,
            int(message.get_srcComponent()),
            int(message.get_msgId()),
            bytes(message.get_msgbuf()),
        )
        self._queue.append(Inbound(t_s, message=message, raw=raw))
        kind = message.get_type()
        if kind in _REMEMBERED:
            self._latest[(system_id, kind)] = (t_s, message)
        self._track(t_s, system_id, message)
        for handler in self._handlers:
            try:
                handler.on_message(t_s, message)
            except Exception as exc:
                self._handler_failed(t_s, handler, exc)

    def _track(self, t_s: float, system_id: int, message: Any) -> None:
        vehicle = self.vehicles.get(system_id)
        if vehicle is None:
            if not is_vehicle_heartbeat(message):
                return
            with self._lock:
                vehicle = self.vehicles[system_id] = VehicleLink(
                    system_id,
                    int(message.get_srcComponent()),
                    int(message.autopilot),
                    int(message.type),
                    t_s,
                    t_s,
                )
            self._request_streams(t_s, vehicle)
        vehicle.messages += 1
        vehicle.last_s = t_s
        if message.get_type() in ("GLOBAL_POSITION_INT", "GPS_RAW_INT"):
            vehicle.recent.append(t_s)
        if vehicle.lost:
            vehicle.lost = False
            self.emit(
                t_s,
                Event(
                    t_s,
                    "link_returned",
                    f"uav {system_id}: link back after {t_s - vehicle.lost_since_s:.1f} s",
                ),
            )
            self._request_streams(t_s, vehicle)
            for handler in self._handlers:
                try:
                    handler.on_link(t_s, system_id, True)
                except Exception as exc:
                    self._handler_failed(t_s, handler, exc)

    def _poll(self, t_s: float) -> None:
        wall = time.monotonic()
        if self.gcs_heartbeat and wall >= self._next_heartbeat_wall:
            self._send_heartbeat(wall, t_s)
        for vehicle in list(self.vehicles.values()):
            silent_s = t_s - vehicle.last_s
            if not vehicle.lost and silent_s > self.link_timeout_s:
                vehicle.lost = True
                vehicle.losses += 1
                vehicle.lost_since_s = vehicle.last_s
                self.emit(
                    t_s,
                    Event(
                        t_s,
                        "link_lost",
                        f"uav {vehicle.system_id}: nothing received for {silent_s:.1f} s",
                        "warning",
                    ),
                )
                for handler in self._handlers:
                    try:
                        handler.on_link(t_s, vehicle.system_id, False)
                    except Exception as exc:
                        self._handler_failed(t_s, handler, exc)
        for handler in self._handlers:
            try:
                handler.poll(t_s)
            except Exception as exc:
                self._handler_failed(t_s, handler, exc)

    def _flush_bad(self, t_s: float) -> None:
        """One raw ``bad`` record for the unparsable bytes read since the last packet."""
        if not self._bad:
            return
        data, self._bad = bytes(self._bad), bytearray()
        reason, self._bad_reason = self._bad_reason, ""
        self.bad_bytes += len(data)
        self._queue.append(Inbound(t_s, raw=MavlinkRaw(t_s, 0, 0, 0, data, bad=True)))
        self._garbage_unreported += len(data)
        if t_s - self._garbage_reported_s >= GARBAGE_EVENT_EVERY_S:
            self._garbage_reported_s = t_s
            count, self._garbage_unreported = self._garbage_unreported, 0
            self.emit(
                t_s,
                Event(
                    t_s,
                    "link_garbage",
                    f"{count} bytes that are no MAVLink packet skipped ({reason or 'bad data'}); "
                    f"{self.bad_bytes} in all",
                    "warning",
                ),
            )

    def _handler_failed(self, t_s: float, handler: object, exc: Exception) -> None:
        self.handler_errors += 1
        self.emit(
            t_s,
            Event(
                t_s,
                "link_error",
                f"{type(handler).__name__}: {type(exc).__name__}: {exc}",
                "error",
            ),
        )

    def _send_heartbeat(self, wall_s: float, t_s: float | None = None) -> None:
        self._next_heartbeat_wall = wall_s + HEARTBEAT_PERIOD_S
        self.send(self.mav.heartbeat_encode(MAV_TYPE_GCS, MAV_AUTOPILOT_INVALID, 0, 0, 4), t_s)

    def _request_streams(self, t_s: float, vehicle: VehicleLink) -> None:
        if self.request_streams_hz <= 0:
            return
        rate = max(1, round(self.request_streams_hz))
        self.send(
            self.mav.request_data_stream_encode(
                vehicle.system_id, vehicle.component_id, MAV_DATA_STREAM_ALL, rate, 1
            ),
            t_s,
        )
        self.emit(
            t_s,
            Event(
                t_s,
                "guidance_sent",
                f"uav {vehicle.system_id}: REQUEST_DATA_STREAM all streams at {rate} Hz",
            ),
        )
