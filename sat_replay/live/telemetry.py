"""MAVLink telemetry -> UAV states, geodetic fixes and mission events, one vehicle per system id.

Position (``--position nav``, the default): GLOBAL_POSITION_INT, the autopilot's filtered
estimate; ``--position gps``: GPS_RAW_INT, the receiver's fix. Each position packet that passes
the checks below becomes a :class:`UavState` at the mission time it arrived, on
``/uav/<system id>/state``, and a :class:`GeoFix` of its own latitude, longitude and altitude
(metres above mean sea level) on ``/uav/<system id>/fix``:

* x, y: the local transverse Mercator of the importer (:mod:`sat_replay.geodesy`);
* heading: ATTITUDE.yaw when an ATTITUDE packet arrived within ``MAX_ATTITUDE_AGE_S``, else the
  packet's own heading (GLOBAL_POSITION_INT.hdg, GPS_RAW_INT.cog), else the direction of its
  velocity, else the last heading; each a true bearing turned into a grid heading
  (counter-clockwise from east) with the projection's meridian convergence, as the importer
  does;
* speed: the ground speed (GLOBAL_POSITION_INT vx, vy; GPS_RAW_INT.vel);
* turn rate: minus ATTITUDE.yawspeed (a bearing rate is a clockwise heading rate), 0 without one.

Checks, online versions of the importer's (:mod:`sat_replay.importers.base`): a fix is dropped
for ``no_3d_fix`` (GPS_RAW_INT fix type below 3: the fix itself for ``gps``, the latest one for
``nav``), ``zero_position``, ``out_of_range``, ``duplicate_time`` (the same autopilot time as the
last kept fix), ``time_backwards`` (an older autopilot time: a late packet; a step back of more
than ``REBOOT_STEP_S`` is taken for a reboot and kept) and ``jump`` (a step faster than
``max_speed_mps``, unless ``JUMP_CONFIRM_FIXES`` consistent fixes confirm it, which are then
kept). The first drop of each reason per vehicle is an event; all are counted.

Events: a vehicle's first heartbeat, flight-mode changes, arming and disarming, STATUSTEXT,
HOME_POSITION, mission progress (MISSION_CURRENT changes, MISSION_ITEM_REACHED), named like the
importer's events.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

from sat_replay.geodesy import LocalProjection, local_radii_m
from sat_replay.importers.base import (
    DEFAULT_MAX_SPEED_MPS,
    DROP_REASONS,
    JUMP_CONFIRM_FIXES,
)
from sat_replay.live.link import is_vehicle_heartbeat
from sat_replay.log.fix import GeoFix
from sat_replay.types import Event, GeoOrigin, UavState

POSITION_SOURCES = {"nav": "GLOBAL_POSITION_INT", "gps": "GPS_RAW_INT"}
MAX_ATTITUDE_AGE_S = 1.0
"""An ATTITUDE packet older than this (mission s) gives neither heading nor turn rate."""
REBOOT_STEP_S = 10.0
"""An autopilot clock that steps back further than this has restarted: the fix is kept."""
MAV_SAFETY_ARMED = 128
_UNKNOWN_U16 = 65535
_TAU = 2.0 * math.pi


@dataclass(frozen=True)
class PositionFix:
    """One position packet as numbers: autopilot time (s), WGS-84 degrees, metres above mean
    sea level, ground speed (m/s, NaN unknown), true course (rad, NaN unknown)."""

    t_s: float
    boot_s: float
    latitude_deg: float
    longitude_deg: float
    altitude_m: float
    speed_mps: float
    course_rad: float
    velocity_east_mps: float
    velocity_north_mps: float


def position_of(message: Any) -> PositionFix | None:
    """The position in a GLOBAL_POSITION_INT or GPS_RAW_INT packet (``t_s`` 0: set by the
    caller), None for any other packet."""
    kind = message.get_type()
    if kind == "GLOBAL_POSITION_INT":
        north, east = message.vx * 0.01, message.vy * 0.01
        speed = math.hypot(north, east)
        hdg = message.hdg
        if hdg != _UNKNOWN_U16:
            course = math.radians(hdg * 0.01)
        elif speed > 0.5:
            course = math.atan2(east, north) % _TAU
        else:
            course = math.nan
        return PositionFix(
            0.0,
            message.time_boot_ms * 1e-3,
            message.lat * 1e-7,
            message.lon * 1e-7,
            message.alt * 1e-3,
            speed,
            course,
            east,
            north,
        )
    if kind == "GPS_RAW_INT":
        speed = math.nan if message.vel == _UNKNOWN_U16 else message.vel * 0.01
        course = math.nan if message.cog == _UNKNOWN_U16 else math.radians(message.cog * 0.01)
        known = math.isfinite(speed) and math.isfinite(course)
        return PositionFix(
            0.0,
            message.time_usec * 1e-6,
            message.lat * 1e-7,
            message.lon * 1e-7,
            message.alt * 1e-3,
            speed,
            course,
            speed * math.sin(course) if known else 0.0,
            speed * math.cos(course) if known else 0.0,
        )
    return None


def static_drop_reason(fix: PositionFix, fix_type: int | None) -> str:
    """The reason a fix is dropped on its own (no history needed), "" to keep it."""
    if fix_type is not None and fix_type < 3:
        return "no_3d_fix"
    if fix.latitude_deg == 0.0 and fix.longitude_deg == 0.0:
        return "zero_position"
    if abs(fix.latitude_deg) > 90.0 or abs(fix.longitude_deg) > 180.0:
        return "out_of_range"
    return ""


def good_first_fix(message: Any, position_source: str) -> GeoOrigin | None:
    """The origin a packet gives when it is a good fix of the chosen source (``--origin``
    unset: the local frame is anchored at the first one, as the importer does)."""
    if message.get_type() != POSITION_SOURCES[position_source]:
        return None
    fix = position_of(message)
    fix_type = int(message.fix_type) if message.get_type() == "GPS_RAW_INT" else None
    if fix is None or static_drop_reason(fix, fix_type):
        return None
    if not -89.0 <= fix.latitude_deg <= 89.0:
        return None
    return GeoOrigin(fix.latitude_deg, fix.longitude_deg, fix.altitude_m)


@dataclass
class FixFilter:
    """The history checks of one vehicle's fixes (see the module docstring)."""

    max_speed_mps: float = DEFAULT_MAX_SPEED_MPS
    last: PositionFix | None = None
    pending: list[PositionFix] = field(default_factory=list)
    dropped: dict[str, int] = field(default_factory=lambda: dict.fromkeys(DROP_REASONS, 0))

    def check(self, fix: PositionFix) -> tuple[list[PositionFix], str]:
        """The fixes kept now (this one, or confirmed held-back ones, or none) and the drop
        reason of this one ("" when kept or held back)."""
        last = self.last
        if last is not None:
            step_s = fix.boot_s - last.boot_s
            if step_s == 0.0:
                return self._drop("duplicate_time")
            if 0.0 > step_s >= -REBOOT_STEP_S:
                return self._drop("time_backwards")
            if step_s > 0.0 and self._speed(last, fix) > self.max_speed_mps:
                return self._hold(fix)
        for _ in self.pending:  # the track came back: those were a glitch
            self.dropped["jump"] += 1
        self.pending = []
        self.last = fix
        return [fix], ""

    def _hold(self, fix: PositionFix) -> tuple[list[PositionFix], str]:
        pending = self.pending
        if pending and (
            fix.boot_s <= pending[-1].boot_s or self._speed(pending[-1], fix) > self.max_speed_mps
        ):
            self.dropped["jump"] += len(pending)
            pending.clear()
        pending.append(fix)
        if len(pending) < JUMP_CONFIRM_FIXES:
            return [], ""
        confirmed, self.pending = list(pending), []
        self.last = confirmed[-1]  # the receiver really is over there
        return confirmed, ""

    def _drop(self, reason: str) -> tuple[list[PositionFix], str]:
        self.dropped[reason] += 1
        return [], reason

    @staticmethod
    def _speed(a: PositionFix, b: PositionFix) -> float:
        m_m, n_m = local_radii_m(a.latitude_deg)
        dlat = math.radians(b.latitude_deg - a.latitude_deg)
        dlon = math.radians((b.longitude_deg - a.longitude_deg + 180.0) % 360.0 - 180.0)
        east = dlon * n_m * math.cos(math.radians(a.latitude_deg))
        return math.hypot(east, dlat * m_m) / (b.boot_s - a.boot_s)


@dataclass
class VehicleTelemetry:
    """What is known of one vehicle (system id) from its telemetry."""

    system_id: int
    mode: str = ""
    custom_mode: int = -1
    armed: bool | None = None
    autopilot: int = 0
    vehicle_type: int = 0
    fix_type: int | None = None
    yaw_rad: float = math.nan
    yaw_rate_rps: float = 0.0
    attitude_t_s: float = -math.inf
    heading_rad: float = 0.0
    home: GeoOrigin | None = None
    first_fix: GeoOrigin | None = None
    mission_seq: int = -1
    fixes_kept: int = 0
    filter: FixFilter = field(default_factory=FixFilter)
    reported: set[str] = field(default_factory=set)


@dataclass
class TelemetryStep:
    """What the packets of one loop step gave: every state and fix (arrival order), events."""

    states: list[UavState] = field(default_factory=list)
    fixes: list[GeoFix] = field(default_factory=list)
    events: list[Event] = field(default_factory=list)


class Telemetry:
    """Turns the packets of every vehicle into states, fixes and events (see the module
    docstring). ``latest`` holds each vehicle's latest state."""

    def __init__(
        self,
        projection: LocalProjection,
        position_source: str = "nav",
        max_speed_mps: float = DEFAULT_MAX_SPEED_MPS,
    ) -> None:
        if position_source not in POSITION_SOURCES:
            raise ValueError(f"position source must be one of {', '.join(POSITION_SOURCES)}")
        self.projection = projection
        self.position_message = POSITION_SOURCES[position_source]
        self.max_speed_mps = max_speed_mps
        self.vehicles: dict[int, VehicleTelemetry] = {}
        self.latest: dict[int, UavState] = {}
        self._step = TelemetryStep()

    def take(self) -> TelemetryStep:
        """What was gathered since the last call."""
        step, self._step = self._step, TelemetryStep()
        return step

    def handle(self, t_s: float, message: Any) -> None:
        """One packet received at mission time ``t_s``."""
        system_id = int(message.get_srcSystem())
        vehicle = self.vehicles.get(system_id)
        if vehicle is None:
            if not is_vehicle_heartbeat(message):
                return  # a ground station, a camera, ...: kept raw only
            vehicle = self.vehicles[system_id] = VehicleTelemetry(system_id)
        kind = message.get_type()
        handler = _HANDLERS.get(kind)
        if handler is not None:
            handler(self, t_s, vehicle, message)
        if kind == self.position_message:
            self._position(t_s, vehicle, message)

    def _convergence(self, latitude_deg: float, longitude_deg: float) -> float:
        """The projection's grid convergence gamma at a point (heading = pi/2 - (bearing +
        gamma))."""
        return float(self.projection.grid_convergence_rad(latitude_deg, longitude_deg))

    def dropped(self) -> dict[str, int]:
        """Fixes dropped by reason, all vehicles."""
        total = dict.fromkeys(DROP_REASONS, 0)
        for vehicle in self.vehicles.values():
            for reason, count in vehicle.filter.dropped.items():
                total[reason] += count
        return total

    # --- packets --------------------------------------------------------------------------

    def _event(self, t_s: float, name: str, message: str, level: str = "info") -> None:
        self._step.events.append(Event(t_s, name, message, level))

    def _heartbeat(self, t_s: float, vehicle: VehicleTelemetry, message: Any) -> None:
        if not is_vehicle_heartbeat(message):
            return
        name = mode_name(message)
        armed = bool(message.base_mode & MAV_SAFETY_ARMED)
        uav = f"uav {vehicle.system_id}"
        if vehicle.armed is None:
            vehicle.autopilot, vehicle.vehicle_type = int(message.autopilot), int(message.type)
            self._event(
                t_s,
                "vehicle",
                f"{uav}: {vehicle_description(message)}, mode {name}, "
                + ("armed" if armed else "disarmed"),
            )
        elif int(message.custom_mode) != vehicle.custom_mode:
            self._event(t_s, "flight_mode", f"{uav}: {name} (mode {int(message.custom_mode)})")
        if vehicle.armed is not None and armed != vehicle.armed:
            self._event(t_s, "arming", f"{uav} " + ("armed" if armed else "disarmed"))
        vehicle.mode, vehicle.custom_mode, vehicle.armed = name, int(message.custom_mode), armed

    def _attitude(self, t_s: float, vehicle: VehicleTelemetry, message: Any) -> None:
        if math.isfinite(message.yaw) and math.isfinite(message.yawspeed):
            vehicle.yaw_rad = float(message.yaw) % _TAU
            vehicle.yaw_rate_rps = float(message.yawspeed)
            vehicle.attitude_t_s = t_s

    def _gps_raw(self, t_s: float, vehicle: VehicleTelemetry, message: Any) -> None:
        vehicle.fix_type = int(message.fix_type)

    def _text(self, t_s: float, vehicle: VehicleTelemetry, message: Any) -> None:
        text = str(message.text).rstrip("\x00")
        level = "error" if message.severity <= 3 else "warning" if message.severity == 4 else "info"
        self._event(t_s, "autopilot_text", f"uav {vehicle.system_id}: {text}", level)

    def _home(self, t_s: float, vehicle: VehicleTelemetry, message: Any) -> None:
        home = GeoOrigin(message.latitude * 1e-7, message.longitude * 1e-7, message.altitude * 1e-3)
        if home != vehicle.home:
            vehicle.home = home
            self._event(
                t_s,
                "home",
                f"uav {vehicle.system_id}: home at {home.latitude_deg:.7f}, "
                f"{home.longitude_deg:.7f}, {home.altitude_m:.1f} m",
            )

    def _mission_current(self, t_s: float, vehicle: VehicleTelemetry, message: Any) -> None:
        if message.seq != vehicle.mission_seq:
            vehicle.mission_seq = int(message.seq)
            self._event(
                t_s, "mission_current", f"uav {vehicle.system_id}: mission item {message.seq}"
            )

    def _mission_reached(self, t_s: float, vehicle: VehicleTelemetry, message: Any) -> None:
        self._event(
            t_s, "mission_reached", f"uav {vehicle.system_id}: mission item {message.seq} reached"
        )

    def _position(self, t_s: float, vehicle: VehicleTelemetry, message: Any) -> None:
        raw = position_of(message)
        if raw is None:
            return
        fix = replace(raw, t_s=t_s)
        reason = static_drop_reason(fix, vehicle.fix_type)
        kept: list[PositionFix] = []
        if reason:
            vehicle.filter.dropped[reason] += 1
        else:
            kept, reason = vehicle.filter.check(fix)
        if reason and reason not in vehicle.reported:
            vehicle.reported.add(reason)
            self._event(
                t_s,
                "fix_dropped",
                f"uav {vehicle.system_id}: {message.get_type()} dropped ({reason}); further "
                "drops are counted, not reported",
                "warning",
            )
        for good in kept:
            self._state(t_s, vehicle, good)

    def _state(self, t_s: float, vehicle: VehicleTelemetry, fix: PositionFix) -> None:
        if vehicle.first_fix is None:
            vehicle.first_fix = GeoOrigin(fix.latitude_deg, fix.longitude_deg, fix.altitude_m)
        fresh = t_s - vehicle.attitude_t_s <= MAX_ATTITUDE_AGE_S
        bearing = vehicle.yaw_rad if fresh and math.isfinite(vehicle.yaw_rad) else fix.course_rad
        x, y = self.projection.to_local(fix.latitude_deg, fix.longitude_deg)
        if math.isfinite(bearing):
            gamma = self._convergence(fix.latitude_deg, fix.longitude_deg)
            heading = math.remainder(0.5 * math.pi - (bearing + gamma), _TAU)
            heading = math.pi if heading == -math.pi else heading  # (-pi, pi], as wrap_pi
            vehicle.heading_rad = heading
        else:
            heading = vehicle.heading_rad
            bearing = (0.5 * math.pi - heading) % _TAU  # grid convergence left out: rare case
        speed = fix.speed_mps if math.isfinite(fix.speed_mps) else 0.0
        turn_rate = -vehicle.yaw_rate_rps if fresh else 0.0
        state = UavState(vehicle.system_id, t_s, float(x), float(y), heading, speed, turn_rate)
        vehicle.fixes_kept += 1
        self.latest[vehicle.system_id] = state
        self._step.states.append(state)
        self._step.fixes.append(
            GeoFix(
                vehicle.system_id,
                t_s,
                fix.latitude_deg,
                fix.longitude_deg,
                fix.altitude_m,
                bearing % _TAU,
                fix.velocity_east_mps,
                fix.velocity_north_mps,
            )
        )


_HANDLERS = {
    "HEARTBEAT": Telemetry._heartbeat,
    "ATTITUDE": Telemetry._attitude,
    "GPS_RAW_INT": Telemetry._gps_raw,
    "STATUSTEXT": Telemetry._text,
    "HOME_POSITION": Telemetry._home,
    "MISSION_CURRENT": Telemetry._mission_current,
    "MISSION_ITEM_REACHED": Telemetry._mission_reached,
}


def mode_name(heartbeat: Any) -> str:
    """The flight mode of a heartbeat as its autopilot names it (ArduPilot, PX4), else
    ``Mode(n)``."""
    from pymavlink import mavutil

    return str(mavutil.mode_string_v10(heartbeat))


def vehicle_description(heartbeat: Any) -> str:
    from pymavlink.dialects.v20 import ardupilotmega as mavlink

    kind = mavlink.enums["MAV_TYPE"].get(int(heartbeat.type))
    autopilot = mavlink.enums["MAV_AUTOPILOT"].get(int(heartbeat.autopilot))
    kind_name = kind.name.removeprefix("MAV_TYPE_").lower() if kind else f"type {heartbeat.type}"
    pilot_name = (
        autopilot.name.removeprefix("MAV_AUTOPILOT_") if autopilot else f"{heartbeat.autopilot}"
    )
    return f"{kind_name.replace('_', ' ')}, autopilot {pilot_name}"
