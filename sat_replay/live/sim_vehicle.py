"""A simulated ArduPlane behind a MAVLink endpoint (``sat-replay sim-vehicle``): dry runs of
``sat-replay record`` without SITL, and the vehicle of the live tests.

Each vehicle (system ids 1..N, component 1) is the project's Dubins UAV (1.2)
(:class:`~sat_replay.models.uav.DubinsUav`) under its line-of-sight autopilot
(:class:`~sat_replay.sim.autopilot.LosAutopilot`, the simulator's, with the simulator's
lookahead, acceptance radius and loiter radius), on the local transverse Mercator about home.
It speaks as ArduPlane does, as far as a ground station sees:

* HEARTBEAT (fixed wing, ArduPilot, custom mode, armed flag) at 1 Hz; GLOBAL_POSITION_INT and
  ATTITUDE at ``rate_hz``; GPS_RAW_INT (3D fix) at 5 Hz; MISSION_CURRENT at 1 Hz and on change;
  HOME_POSITION every 10 s; STATUSTEXT on what ArduPlane would say;
* modes (ArduPlane's numbers): AUTO flies the mission from the current item (NAV_WAYPOINT,
  NAV_LOITER_TIME, NAV_LOITER_UNLIM; MISSION_ITEM_REACHED when an item completes; past the last
  item RTL), GUIDED flies to the guided point and circles it (MISSION_ITEM_REACHED 0 on arrival),
  LOITER and CIRCLE circle where they are, RTL flies home and circles it, every other mode (the
  pilot's) holds its course; disarmed, it stands still;
* commands: MAV_CMD_DO_SET_MODE and SET_MODE, MAV_CMD_COMPONENT_ARM_DISARM, MAV_CMD_DO_REPOSITION
  (COMMAND_INT; switches to GUIDED with the change-mode flag), each answered by COMMAND_ACK;
  the mission upload protocol (MISSION_COUNT, MISSION_REQUEST_INT re-sent after 1 s, up to 5
  times, MISSION_ITEM_INT or MISSION_ITEM, MISSION_ACK) and MISSION_SET_CURRENT.

Simulated time runs ``speedup`` times the wall clock (from the first packet of a ground station
with ``wait_for_gcs``). Faults, at simulated times: refuse the
first N uploads (MISSION_ACK MAV_MISSION_DENIED), the link down for D s (nothing sent, what
arrives is dropped), N garbage datagrams (random bytes and a packet with a bad checksum), the
pilot switching modes. The report (JSON, on exit) counts every packet received by type.
"""

from __future__ import annotations

import math
import os
import threading
import time
from collections import Counter
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from sat_replay.errors import ParameterError
from sat_replay.geodesy import LocalProjection
from sat_replay.mission.source import AutopilotEvent
from sat_replay.models.uav import DubinsUav
from sat_replay.sim.autopilot import LosAutopilot
from sat_replay.types import GeoOrigin, UavPlan, Waypoint

MODES = {
    "MANUAL": 0,
    "CIRCLE": 1,
    "STABILIZE": 2,
    "TRAINING": 3,
    "ACRO": 4,
    "FBWA": 5,
    "FBWB": 6,
    "CRUISE": 7,
    "AUTO": 10,
    "RTL": 11,
    "LOITER": 12,
    "GUIDED": 15,
}
"""ArduPlane's mode numbers (pymavlink's mode_mapping_apm)."""
AUTO, RTL, LOITER, CIRCLE, GUIDED = 10, 11, 12, 1, 15
GRAVITY_MPS2 = 9.80665
REQUEST_TIMEOUT_S = 1.0
REQUEST_RETRIES = 5
GPS_PERIOD_S = 0.2
HOME_PERIOD_S = 10.0
MAV_CMD_NAV_WAYPOINT, MAV_CMD_NAV_LOITER_UNLIM, MAV_CMD_NAV_LOITER_TIME = 16, 17, 19
MAV_CMD_DO_SET_MODE, MAV_CMD_DO_REPOSITION = 176, 192
MAV_CMD_COMPONENT_ARM_DISARM = 400
MAV_RESULT_ACCEPTED, MAV_RESULT_DENIED, MAV_RESULT_UNSUPPORTED = 0, 2, 3
MAV_MISSION_ACCEPTED, MAV_MISSION_DENIED, MAV_MISSION_OPERATION_CANCELLED = 0, 14, 15


@dataclass(frozen=True)
class Fault:
    """``drop`` (the link down for ``value`` s), ``garbage`` (``value`` datagrams) or ``mode``
    (the pilot's switch to mode number ``value``) at simulated time ``at_s``."""

    kind: str
    at_s: float
    value: float


def parse_faults(drops: list[str], garbage: list[str], modes: list[str]) -> tuple[Fault, ...]:
    """``T:D``, ``T:N`` and ``T:MODE`` option values -> faults (ParameterError when malformed)."""
    faults = []
    for option, kind, values in (
        ("--drop-link", "drop", drops),
        ("--garbage", "garbage", garbage),
        ("--pilot-mode", "mode", modes),
    ):
        for text in values:
            at, sep, value = text.partition(":")
            try:
                at_s = float(at)
                number = float(MODES[value.upper()]) if kind == "mode" else float(value)
            except (ValueError, KeyError):
                raise ParameterError(f"{option} expects T:VALUE, got {text!r}") from None
            if not sep or not (math.isfinite(at_s) and at_s >= 0 and number >= 0):
                raise ParameterError(f"{option} expects T:VALUE with T >= 0, got {text!r}")
            faults.append(Fault(kind, at_s, number))
    return tuple(sorted(faults, key=lambda f: f.at_s))


@dataclass(frozen=True)
class SimOptions:
    connect: str = "udpout:127.0.0.1:14550"
    home: GeoOrigin = field(default_factory=lambda: GeoOrigin(78.9235, 11.909, 0.0))
    bearing_deg: float = 90.0
    speed_mps: float = 22.0
    turn_radius_m: float = 105.0
    alt_m: float = 100.0
    vehicles: int = 1
    rate_hz: float = 10.0
    speedup: float = 1.0
    mode: str = "FBWA"
    armed: bool = True
    duration_s: float | None = None
    refuse_missions: int = 0
    faults: tuple[Fault, ...] = ()
    spacing_m: float = 300.0
    """Vehicle k starts (k - 1) * spacing_m north of home."""
    wait_for_gcs: bool = False
    """Hold the clock at 0, sending only heartbeats, until a ground station is heard (a
    recording then starts with the flight)."""

    def check(self) -> None:
        if self.mode.upper() not in MODES:
            raise ParameterError(f"--mode must be one of {', '.join(MODES)}, got {self.mode!r}")
        for name, value in (
            ("--speed", self.speed_mps),
            ("--turn-radius", self.turn_radius_m),
            ("--rate", self.rate_hz),
            ("--speedup", self.speedup),
        ):
            if not (math.isfinite(value) and value > 0):
                raise ParameterError(f"{name} must be positive, got {value}")
        if not 1 <= self.vehicles <= 250:
            raise ParameterError(f"--vehicles must be within 1..250, got {self.vehicles}")


@dataclass
class _Upload:
    count: int
    items: dict[int, Any] = field(default_factory=dict)
    next_seq: int = 0
    deadline_wall: float = 0.0
    tries: int = 0


class SimPlane:
    """One simulated ArduPlane (see the module docstring)."""

    def __init__(self, system_id: int, options: SimOptions, projection: LocalProjection, conn: Any):
        from pymavlink.dialects.v20 import ardupilotmega as mavlink

        self.system_id = system_id
        self.options = options
        self.projection = projection
        self.mav = mavlink.MAVLink(conn, srcSystem=system_id, srcComponent=1)
        self.mav.robust_parsing = True
        heading = math.pi / 2 - math.radians(options.bearing_deg)
        start_y = (system_id - 1) * options.spacing_m
        self.uav = DubinsUav(
            system_id,
            0.0,
            start_y,
            heading,
            options.speed_mps,
            options.speed_mps / options.turn_radius_m,
        )
        r_min = options.turn_radius_m
        self.loiter_radius_m = 1.2 * r_min
        self.pilot = LosAutopilot(
            system_id,
            lookahead_m=1.5 * r_min,
            acceptance_m=0.5 * r_min,
            loiter_radius_m=self.loiter_radius_m,
            speed_mps=options.speed_mps,
        )
        self.mode = MODES[options.mode.upper()]
        self.armed = options.armed
        self.mission: list[Any] = []
        self.current = 0
        self.route: list[int] = []
        """Mission seq of each waypoint given to the autopilot."""
        self.guided: tuple[float, float] | None = None
        self.upload: _Upload | None = None
        self.refusals_left = options.refuse_missions
        self.accepted = 0
        self.refused = 0
        self.reached: list[tuple[float, int]] = []
        self.modes: list[tuple[float, str]] = []
        self._fly_straight = True

    # --- modes ----------------------------------------------------------------------------

    def set_mode(self, t_s: float, mode: int, why: str) -> None:
        self.mode = mode
        name = next((k for k, v in MODES.items() if v == mode), str(mode))
        self.modes.append((t_s, f"{name} ({why})"))
        self._start_mode(t_s)

    def _start_mode(self, t_s: float) -> None:
        x, y = self.uav.x_m, self.uav.y_m
        self._fly_straight = False
        if self.mode == AUTO:
            self._fly_mission(t_s)
        elif self.mode == GUIDED:
            target = self.guided or (x, y)
            self.route = []
            self.pilot.set_plan(
                UavPlan(self.system_id, (Waypoint(*target, loiter_s=math.inf),)), x, y
            )
        elif self.mode in (LOITER, CIRCLE):
            self.pilot.set_plan(UavPlan(self.system_id, (Waypoint(x, y, math.inf),)), x, y)
        elif self.mode == RTL:
            self.pilot.set_plan(UavPlan(self.system_id, (Waypoint(0.0, 0.0, math.inf),)), x, y)
        else:
            self._fly_straight = True

    def _fly_mission(self, t_s: float) -> None:
        """Hand the autopilot the mission from the current item on."""
        self.current = max(self.current, 1)
        waypoints, self.route = [], []
        for seq in range(self.current, len(self.mission)):
            item = self.mission[seq]
            x, y = self._local(item)
            if item.command == MAV_CMD_NAV_WAYPOINT:
                waypoints.append(Waypoint(x, y))
            elif item.command == MAV_CMD_NAV_LOITER_TIME:
                waypoints.append(Waypoint(x, y, float(item.param1)))
            elif item.command == MAV_CMD_NAV_LOITER_UNLIM:
                waypoints.append(Waypoint(x, y, math.inf))
            else:
                continue
            self.route.append(seq)
        if not waypoints:
            self.pilot.set_plan(
                UavPlan(self.system_id, (Waypoint(self.uav.x_m, self.uav.y_m, math.inf),)),
                self.uav.x_m,
                self.uav.y_m,
            )
            return
        self.pilot.set_plan(UavPlan(self.system_id, tuple(waypoints)), self.uav.x_m, self.uav.y_m)

    def _local(self, item: Any) -> tuple[float, float]:
        scale = 1e-7 if item.get_type() == "MISSION_ITEM_INT" else 1.0
        x, y = self.projection.to_local(item.x * scale, item.y * scale)
        return float(x), float(y)

    # --- flying ---------------------------------------------------------------------------

    def step(self, t_s: float, dt_s: float) -> None:
        if not self.armed:
            return
        if self._fly_straight:
            self.uav.step(dt_s, 0.0)
            return
        u, events = self.pilot.command(t_s, self.uav.x_m, self.uav.y_m, self.uav.heading_rad)
        for event in events:
            self._progress(t_s, event)
        self.uav.step(dt_s, u)

    def _progress(self, t_s: float, event: AutopilotEvent) -> None:
        if self.mode == GUIDED:
            if event.name == "waypoint_reached":
                self._reached(t_s, 0)
            return
        if self.mode != AUTO or not 0 <= event.index < len(self.route):
            return
        seq = self.route[event.index]
        command = self.mission[seq].command
        done = (event.name == "waypoint_reached" and command == MAV_CMD_NAV_WAYPOINT) or (
            event.name == "loiter_finished" and command == MAV_CMD_NAV_LOITER_TIME
        )
        if not done:
            return
        self._reached(t_s, seq)
        self.current = seq + 1
        self.send(self.mav.mission_current_encode(self.current))
        if self.current >= len(self.mission):
            self.send_text(6, "Mission complete, changing mode to RTL")
            self.set_mode(t_s, RTL, "mission complete")

    def _reached(self, t_s: float, seq: int) -> None:
        self.reached.append((t_s, seq))
        self.send(self.mav.mission_item_reached_encode(seq))

    # --- telemetry ------------------------------------------------------------------------

    def send(self, message: Any) -> None:
        self.mav.send(message)

    def send_text(self, severity: int, text: str) -> None:
        self.send(self.mav.statustext_encode(severity, text.encode()[:50]))

    def heartbeat(self) -> None:
        base = 1 | (128 if self.armed else 0) | (8 | 16 if self.mode in (AUTO, GUIDED, RTL) else 0)
        self.send(self.mav.heartbeat_encode(1, 3, base, self.mode, 4 if self.armed else 3, 3))

    def _geodetic(self) -> tuple[float, float, float, float]:
        """(lat, lon, true bearing rad, bearing rate rad/s) of the UAV now."""
        uav = self.uav
        lat_a, lon_a = self.projection.to_geodetic(uav.x_m, uav.y_m)
        lat, lon = float(lat_a), float(lon_a)
        gamma = float(self.projection.grid_convergence_rad(np.array([lat]), np.array([lon]))[0])
        bearing = (0.5 * math.pi - uav.heading_rad - gamma) % (2.0 * math.pi)
        return lat, lon, bearing, -uav.turn_rate_rps

    def position(self, boot_ms: int) -> None:
        lat, lon, bearing, bearing_rate = self._geodetic()
        speed = self.uav.speed_mps if self.armed else 0.0
        alt_mm = round((self.options.home.altitude_m + self.options.alt_m) * 1000)
        north, east = speed * math.cos(bearing), speed * math.sin(bearing)
        self.send(
            self.mav.global_position_int_encode(
                boot_ms,
                round(lat * 1e7),
                round(lon * 1e7),
                alt_mm,
                round(self.options.alt_m * 1000),
                round(north * 100),
                round(east * 100),
                0,
                round(math.degrees(bearing) * 100) % 36000,
            )
        )
        roll = math.atan(speed * self.uav.turn_rate_rps / GRAVITY_MPS2)
        yaw = math.remainder(bearing, 2.0 * math.pi)
        self.send(self.mav.attitude_encode(boot_ms, roll, 0.0, yaw, 0.0, 0.0, bearing_rate))

    def gps(self, boot_ms: int) -> None:
        lat, lon, bearing, _ = self._geodetic()
        speed = self.uav.speed_mps if self.armed else 0.0
        alt_mm = round((self.options.home.altitude_m + self.options.alt_m) * 1000)
        self.send(
            self.mav.gps_raw_int_encode(
                boot_ms * 1000,
                3,
                round(lat * 1e7),
                round(lon * 1e7),
                alt_mm,
                121,
                200,
                round(speed * 100),
                round(math.degrees(bearing) * 100) % 36000,
                12,
            )
        )

    def home_position(self) -> None:
        home = self.options.home
        self.send(
            self.mav.home_position_encode(
                round(home.latitude_deg * 1e7),
                round(home.longitude_deg * 1e7),
                round(home.altitude_m * 1000),
                0.0,
                0.0,
                0.0,
                [1.0, 0.0, 0.0, 0.0],
                0.0,
                0.0,
                0.0,
            )
        )

    # --- what the ground station sends ----------------------------------------------------

    def handle(self, t_s: float, message: Any) -> None:
        kind = message.get_type()
        handler = _HANDLERS.get(kind)
        if handler is not None:
            handler(self, t_s, message)

    def _ack(self, command: int, result: int) -> None:
        self.send(self.mav.command_ack_encode(command, result))

    def _command_long(self, t_s: float, m: Any) -> None:
        command = int(m.command)
        if command == MAV_CMD_DO_SET_MODE:
            mode = int(m.param2)
            if mode in MODES.values():
                self.set_mode(t_s, mode, "commanded")
                self._ack(command, MAV_RESULT_ACCEPTED)
            else:
                self._ack(command, MAV_RESULT_DENIED)
        elif command == MAV_CMD_COMPONENT_ARM_DISARM:
            self.armed = m.param1 > 0.5
            self._ack(command, MAV_RESULT_ACCEPTED)
        else:
            self._ack(command, MAV_RESULT_UNSUPPORTED)

    def _set_mode(self, t_s: float, m: Any) -> None:
        if int(m.custom_mode) in MODES.values():
            self.set_mode(t_s, int(m.custom_mode), "SET_MODE")
            self._ack(MAV_CMD_DO_SET_MODE, MAV_RESULT_ACCEPTED)
        else:
            self._ack(MAV_CMD_DO_SET_MODE, MAV_RESULT_DENIED)

    def _command_int(self, t_s: float, m: Any) -> None:
        command = int(m.command)
        if command != MAV_CMD_DO_REPOSITION:
            self._ack(command, MAV_RESULT_UNSUPPORTED)
            return
        if self.mode != GUIDED and not int(m.param2) & 1:
            self._ack(command, MAV_RESULT_DENIED)
            return
        x, y = self.projection.to_local(m.x * 1e-7, m.y * 1e-7)
        self.guided = (float(x), float(y))
        self._ack(command, MAV_RESULT_ACCEPTED)
        self.set_mode(t_s, GUIDED, "reposition")

    def _mission_count(self, t_s: float, m: Any) -> None:
        if getattr(m, "mission_type", 0) != 0:
            return
        if self.refusals_left > 0:
            self.refusals_left -= 1
            self.refused += 1
            self.send(self.mav.mission_ack_encode(255, 190, MAV_MISSION_DENIED, 0))
            self.send_text(4, "Mission upload refused")
            return
        self.upload = _Upload(int(m.count))
        self._request_next()

    def _request_next(self) -> None:
        upload = self.upload
        assert upload is not None
        upload.tries += 1
        upload.deadline_wall = time.monotonic() + REQUEST_TIMEOUT_S / max(1.0, self.options.speedup)
        self.send(self.mav.mission_request_int_encode(255, 190, upload.next_seq, 0))

    def _mission_item(self, t_s: float, m: Any) -> None:
        upload = self.upload
        if upload is None or int(m.seq) != upload.next_seq:
            return
        upload.items[upload.next_seq] = m
        upload.next_seq += 1
        upload.tries = 0
        if upload.next_seq < upload.count:
            self._request_next()
            return
        self.mission = [upload.items[k] for k in range(upload.count)]
        self.upload = None
        self.accepted += 1
        self.send(self.mav.mission_ack_encode(255, 190, MAV_MISSION_ACCEPTED, 0))
        self.send_text(6, "Flight plan received")
        self.current = min(max(self.current, 1), max(1, len(self.mission) - 1))
        if self.mode == AUTO:
            self._fly_mission(t_s)

    def _set_current(self, t_s: float, m: Any) -> None:
        self.current = int(m.seq)
        self.send(self.mav.mission_current_encode(self.current))
        if self.mode == AUTO:
            self._fly_mission(t_s)

    def poll_upload(self) -> None:
        upload = self.upload
        if upload is None or time.monotonic() < upload.deadline_wall:
            return
        if upload.tries >= REQUEST_RETRIES:
            self.upload = None
            self.send(self.mav.mission_ack_encode(255, 190, MAV_MISSION_OPERATION_CANCELLED, 0))
            return
        self._request_next()


_HANDLERS = {
    "COMMAND_LONG": SimPlane._command_long,
    "COMMAND_INT": SimPlane._command_int,
    "SET_MODE": SimPlane._set_mode,
    "MISSION_COUNT": SimPlane._mission_count,
    "MISSION_ITEM_INT": SimPlane._mission_item,
    "MISSION_ITEM": SimPlane._mission_item,
    "MISSION_SET_CURRENT": SimPlane._set_current,
}


def run_sim_vehicle(options: SimOptions, stop: threading.Event) -> dict[str, Any]:
    """Fly until ``stop`` or ``duration_s``; the report of what happened."""
    options.check()
    os.environ.setdefault("MAVLINK20", "1")
    from pymavlink import mavutil

    projection = LocalProjection(options.home)
    try:
        conn = mavutil.mavlink_connection(
            options.connect, source_system=1, source_component=1, dialect="ardupilotmega"
        )
    except Exception as exc:
        raise ParameterError(f"--connect {options.connect}: cannot open ({exc})") from None
    gate = _Gate(conn)
    planes = {k: SimPlane(k, options, projection, gate) for k in range(1, options.vehicles + 1)}
    for plane in planes.values():
        plane._start_mode(0.0)
    try:
        return _fly(options, stop, conn, gate, planes)
    finally:
        conn.close()


def _fly(
    options: SimOptions,
    stop: threading.Event,
    conn: Any,
    gate: _Gate,
    planes: dict[int, SimPlane],
) -> dict[str, Any]:
    dt = min(0.1, 1.0 / options.rate_hz)
    inbox = _Inbox(conn, planes)
    if options.wait_for_gcs:
        inbox.wait_for_gcs(stop)
    faults = list(options.faults)
    down_until = -1.0
    rng = np.random.default_rng(7)
    wall0 = time.monotonic()
    t_s, k = 0.0, 0
    due = {"heartbeat": 0.0, "gps": 0.0, "current": 0.0, "home": 0.0}
    periods = {"heartbeat": 1.0, "gps": GPS_PERIOD_S, "current": 1.0, "home": HOME_PERIOD_S}
    while not stop.is_set() and (options.duration_s is None or t_s < options.duration_s):
        # Answer what arrives until this step is due: a mission round trip takes ~1 ms.
        while True:
            inbox.read(t_s, up=t_s >= down_until)
            wait = wall0 + t_s / options.speedup - time.monotonic()
            if wait <= 0 or stop.is_set():
                break
            conn.select(min(wait, 0.05))
        while faults and faults[0].at_s <= t_s:
            fault = faults.pop(0)
            if fault.kind == "drop":
                down_until = t_s + fault.value
            elif fault.kind == "garbage":
                _send_garbage(conn, planes[1], int(fault.value), rng)
            else:
                for plane in planes.values():
                    plane.set_mode(t_s, int(fault.value), "pilot")
        gate.up = t_s >= down_until
        sending = {name: t_s >= at for name, at in due.items()}
        boot_ms = round(t_s * 1000)
        for plane in planes.values():
            plane.position(boot_ms)
            if sending["heartbeat"]:
                plane.heartbeat()
            if sending["gps"]:
                plane.gps(boot_ms)
            if sending["current"]:
                plane.send(plane.mav.mission_current_encode(plane.current))
            if sending["home"]:
                plane.home_position()
            plane.poll_upload()
            plane.step(t_s, dt)
        for name, now in sending.items():
            if now:
                due[name] += periods[name]
        k += 1
        t_s = k * dt
    return {
        "sim_s": round(t_s, 3),
        "vehicles": len(planes),
        "received": dict(sorted(inbox.received.items())),
        "dropped_while_down": inbox.dropped,
        "missions_accepted": sum(p.accepted for p in planes.values()),
        "missions_refused": sum(p.refused for p in planes.values()),
        "modes": [[t, p.system_id, m] for p in planes.values() for t, m in p.modes],
        "reached": [[t, p.system_id, seq] for p in planes.values() for t, seq in p.reached],
    }


class _Inbox:
    """What the ground station sends, read and handed to the vehicles it is for."""

    def __init__(self, conn: Any, planes: dict[int, SimPlane]) -> None:
        self.conn = conn
        self.planes = planes
        self.received: Counter[str] = Counter()
        self.dropped = 0

    def read(self, t_s: float, up: bool) -> None:
        while True:
            message = self.conn.recv_msg()
            if message is None:
                return
            if not up:
                self.dropped += 1
                continue
            self.received[message.get_type()] += 1
            target = getattr(message, "target_system", 0)
            for plane in self.planes.values():
                if target in (0, plane.system_id):
                    plane.handle(t_s, message)

    def wait_for_gcs(self, stop: threading.Event) -> None:
        """Hold the clock at 0, sending only heartbeats (4 a wall second, so the ground station
        learns where the vehicle is), until a ground station sends its first packet."""
        next_heartbeat = 0.0
        while not stop.is_set():
            if time.monotonic() >= next_heartbeat:
                next_heartbeat = time.monotonic() + 0.25
                for plane in self.planes.values():
                    plane.heartbeat()
            message = self.conn.recv_msg()
            if message is None:
                self.conn.select(0.05)
                continue
            self.received[message.get_type()] += 1
            if message.get_srcSystem() == 255 or getattr(message, "type", None) == 6:
                return


class _Gate:
    """What the vehicles write through: nothing gets out while the link is down."""

    def __init__(self, conn: Any) -> None:
        self.conn = conn
        self.up = True

    def write(self, data: bytes) -> None:
        if self.up:
            self.conn.write(data)


def _send_garbage(conn: Any, plane: SimPlane, count: int, rng: np.random.Generator) -> None:
    """``count`` datagrams: random bytes, and a heartbeat with a bad checksum."""
    for _ in range(count):
        conn.write(rng.integers(0, 256, size=int(rng.integers(8, 200)), dtype=np.uint8).tobytes())
    heartbeat = plane.mav.heartbeat_encode(1, 3, 1, plane.mode, 4, 3).pack(plane.mav)
    conn.write(heartbeat[:-2] + bytes([heartbeat[-2] ^ 0xFF, heartbeat[-1]]))
