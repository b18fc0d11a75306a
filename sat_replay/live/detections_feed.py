"""Real detections during a flight: an image-processing program sends them over UDP
(``--detections udp://HOST:PORT``), one JSON object per datagram.

Wire format, version 1 (docs/field-trials.md)::

    {"format": "sat_replay.detections", "version": 1, "uav_id": 1,
     "detections": [
       {"target_id": 3, "x_m": 812.5, "y_m": -40.0},              # local frame, m
       {"target_id": 4, "lat_deg": 78.9291, "lon_deg": 11.9452},  # WGS-84
       {"target_id": 5, "range_m": 95.0, "bearing_deg": 270.0}    # from the UAV, true bearing
     ],
     "covariance_m2": [5.0, 0.0, 5.0]}

``uav_id``: the MAVLink system id of the UAV whose camera saw them. ``target_id``: the target's
identity (an integer >= 0): the observers have no data association (5.3), so unlabelled
detections are refused. A position is exactly one of the three forms; range and bearing are from
the UAV's position when the datagram arrives. ``covariance_m2`` (optional: xx, xy, yy of the
measurement noise, m^2) is checked (finite, positive semi-definite) but the observers use the
world's R (5.3) for every detection. The detections are timed at the datagram's arrival.

A datagram that is not such an object (not UTF-8 JSON, another format or version, a bad field) is
malformed: counted, its first reasons reported as events, never fatal.
"""

from __future__ import annotations

import contextlib
import json
import math
import socket
import threading
import time
from collections import deque
from dataclasses import dataclass
from typing import TypeGuard
from urllib.parse import urlsplit

import numpy as np

from sat_replay.errors import SatReplayError
from sat_replay.geodesy import LocalProjection
from sat_replay.live.clock import MissionClock
from sat_replay.types import Event

FORMAT = "sat_replay.detections"
VERSION = 1
MAX_DETECTIONS = 1000
"""Detections a datagram may carry."""
MAX_DATAGRAM_BYTES = 65507
MALFORMED_EVENTS = 20
"""Malformed datagrams reported one by one as events; the rest are counted."""


class FeedError(SatReplayError):
    """A detection feed address that cannot be used."""


class MalformedDatagram(ValueError):
    pass


@dataclass(frozen=True)
class FeedDetection:
    """One detection as sent: ``kind`` is ``xy``, ``geo`` or ``range_bearing``, ``a`` and ``b``
    its two numbers (x, y m; lat, lon deg; range m, bearing deg)."""

    target_id: int
    kind: str
    a: float
    b: float


@dataclass(frozen=True)
class FeedMessage:
    """A well-formed datagram, at the mission time it arrived."""

    t_s: float
    uav_id: int
    detections: tuple[FeedDetection, ...]
    covariance_m2: tuple[float, float, float] | None = None


def parse_address(url: str) -> tuple[str, int]:
    """``udp://HOST:PORT`` -> (host, port). Raises FeedError naming ``--detections``."""
    parts = urlsplit(url)
    try:
        port = parts.port
    except ValueError:
        port = None
    if parts.scheme != "udp" or not parts.hostname or port is None:
        raise FeedError(f"--detections {url!r}: expected udp://HOST:PORT")
    return parts.hostname, port


def parse_datagram(data: bytes, t_s: float) -> FeedMessage:
    """A datagram -> FeedMessage; raises MalformedDatagram saying what is wrong."""
    try:
        doc = json.loads(data.decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise MalformedDatagram(f"not UTF-8 JSON ({type(exc).__name__})") from None
    if not isinstance(doc, dict):
        raise MalformedDatagram("not a JSON object")
    if doc.get("format") != FORMAT or doc.get("version") != VERSION:
        raise MalformedDatagram(
            f"format {doc.get('format')!r} version {doc.get('version')!r}, expected "
            f"{FORMAT!r} version {VERSION}"
        )
    uav_id = doc.get("uav_id")
    if not _is_int(uav_id) or not 0 <= uav_id < 2**32:
        raise MalformedDatagram(f"uav_id must be an integer >= 0, got {uav_id!r}")
    items = doc.get("detections")
    if not isinstance(items, list) or len(items) > MAX_DETECTIONS:
        raise MalformedDatagram(f"detections must be a list of at most {MAX_DETECTIONS}")
    detections = tuple(_detection(i, item) for i, item in enumerate(items))
    return FeedMessage(t_s, uav_id, detections, _covariance(doc.get("covariance_m2")))


def _is_int(value: object) -> TypeGuard[int]:
    return isinstance(value, int) and not isinstance(value, bool)


def _finite(item: dict, key: str, where: str) -> float:
    value = item.get(key)
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise MalformedDatagram(f"{where}: {key} must be a finite number, got {value!r}")
    return float(value)


_FORMS = {
    "xy": ("x_m", "y_m"),
    "geo": ("lat_deg", "lon_deg"),
    "range_bearing": ("range_m", "bearing_deg"),
}


def _detection(index: int, item: object) -> FeedDetection:
    where = f"detection {index}"
    if not isinstance(item, dict):
        raise MalformedDatagram(f"{where} is not an object")
    target_id = item.get("target_id")
    if not _is_int(target_id) or not 0 <= target_id < 2**62:
        raise MalformedDatagram(f"{where}: target_id must be an integer >= 0, got {target_id!r}")
    forms = [kind for kind, (a, b) in _FORMS.items() if a in item or b in item]
    if len(forms) != 1:
        raise MalformedDatagram(
            f"{where}: give one of x_m/y_m, lat_deg/lon_deg, range_m/bearing_deg"
        )
    kind = forms[0]
    a_key, b_key = _FORMS[kind]
    a, b = _finite(item, a_key, where), _finite(item, b_key, where)
    if kind == "geo" and not (abs(a) <= 90.0 and abs(b) <= 180.0):
        raise MalformedDatagram(f"{where}: ({a}, {b}) is not a latitude, longitude")
    if kind == "range_bearing" and a < 0.0:
        raise MalformedDatagram(f"{where}: range_m must be >= 0, got {a}")
    return FeedDetection(target_id, kind, a, b)


def _covariance(value: object) -> tuple[float, float, float] | None:
    if value is None:
        return None
    if not isinstance(value, list) or len(value) != 3:
        raise MalformedDatagram("covariance_m2 must be [xx, xy, yy]")
    xx, xy, yy = (_finite({"v": v}, "v", "covariance_m2") for v in value)
    if xx < 0 or yy < 0 or xx * yy - xy * xy < -1e-12 * max(1.0, xx * yy):
        raise MalformedDatagram("covariance_m2 is not positive semi-definite")
    return (xx, xy, yy)


class DetectionFeed:
    """The UDP socket of ``--detections`` and the thread that reads it: well-formed datagrams are
    queued for the loop (:meth:`drain`), malformed ones counted (events for the first
    ``MALFORMED_EVENTS``)."""

    def __init__(self, url: str, clock: MissionClock) -> None:
        host, port = parse_address(url)
        self.url = url
        self.clock = clock
        self.received = 0
        self.malformed = 0
        self.last_problem = ""
        self._queue: deque[FeedMessage | Event] = deque()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self._socket.bind((host, port))
        except OSError as exc:
            self._socket.close()
            raise FeedError(f"--detections {url}: cannot listen there ({exc.strerror})") from None
        self._socket.settimeout(0.1)
        self.arrivals_wall: deque[float] = deque(maxlen=10000)
        """Monotonic arrival times of the well-formed datagrams (the latency benchmark)."""

    def start(self) -> None:
        self._thread = threading.Thread(target=self._run, name="sat-replay detections", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
        with contextlib.suppress(OSError):
            self._socket.close()

    def drain(self, t_s: float) -> list[FeedMessage | Event]:
        """Datagrams (and malformed-datagram events) that arrived up to mission time ``t_s``."""
        out = []
        queue = self._queue
        while queue and queue[0].t_s <= t_s:
            out.append(queue.popleft())
        return out

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                data = self._socket.recv(MAX_DATAGRAM_BYTES + 1)
            except TimeoutError:
                continue
            except OSError:
                if self._stop.is_set():
                    return
                self._stop.wait(0.1)
                continue
            arrival = time.monotonic()
            t_s = self.clock.now_s()
            self.received += 1
            try:
                message = parse_datagram(data, t_s)
            except MalformedDatagram as exc:
                self._malformed(t_s, str(exc))
                continue
            except Exception as exc:  # nothing a sender does may end the recording
                self._malformed(t_s, f"{type(exc).__name__}: {exc}")
                continue
            self.arrivals_wall.append(arrival)
            self._queue.append(message)

    def _malformed(self, t_s: float, why: str) -> None:
        self.malformed += 1
        self.last_problem = why
        if self.malformed <= MALFORMED_EVENTS:
            more = (
                "; later ones are counted, not reported"
                if self.malformed == MALFORMED_EVENTS
                else ""
            )
            self._queue.append(
                Event(
                    t_s, "detection_malformed", f"datagram {self.received}: {why}{more}", "warning"
                )
            )


def place(
    detection: FeedDetection, projection: LocalProjection, uav_xy_m: tuple[float, float] | None
) -> tuple[float, float] | None:
    """The local position of a detection (None: range and bearing without a UAV position). A
    true bearing becomes a grid direction with the meridian convergence at the UAV."""
    if detection.kind == "xy":
        return detection.a, detection.b
    if detection.kind == "geo":
        x, y = projection.to_local(detection.a, detection.b)
        return float(x), float(y)
    if uav_xy_m is None:
        return None
    lat, lon = projection.to_geodetic(uav_xy_m[0], uav_xy_m[1])
    direction = float(
        projection.heading_from_bearing(
            np.array([math.radians(detection.b)]), np.atleast_1d(lat), np.atleast_1d(lon)
        )[0]
    )
    return (
        uav_xy_m[0] + detection.a * math.cos(direction),
        uav_xy_m[1] + detection.a * math.sin(direction),
    )
