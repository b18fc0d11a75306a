"""Guidance (``--guide``): the planner's plans sent to the autopilots, as ArduPilot and PX4 take
them, inside the operating area, and only while the pilot lets it.

Two methods (``--guide-by``):

``mission`` (default)
    The plan becomes a mission uploaded by the MAVLink mission protocol: MISSION_COUNT, then
    one MISSION_ITEM_INT for each MISSION_REQUEST_INT (a MISSION_ITEM for a legacy
    MISSION_REQUEST), until the vehicle's MISSION_ACK. A request or ack that does not come
    within ``TIMEOUT_S`` (wall) is asked for again by resending the last message, up to
    ``RETRIES`` times. Then MISSION_SET_CURRENT to the first item and, unless the vehicle flies
    its mission already, MAV_CMD_DO_SET_MODE to AUTO (ArduPilot AUTO, custom mode 10; PX4
    AUTO.MISSION), retried until its COMMAND_ACK. Items, in the local frame's geodetic
    coordinates at ``alt_m`` above home (MAV_FRAME_GLOBAL_RELATIVE_ALT_INT): for ArduPilot
    item 0 is home (ArduPilot keeps its own there); each waypoint is a NAV_WAYPOINT; a waypoint
    with a loiter is also a NAV_LOITER_TIME of ``loiter_s`` at the same point; the last waypoint
    is followed by a NAV_LOITER_UNLIM there, so the vehicle circles it until the next plan
    (ArduPlane would otherwise end its mission in RTL). Loiter radii are negative:
    counter-clockwise, as the simulated autopilot circles.
``reposition``
    Guided mode: one MAV_CMD_DO_REPOSITION (COMMAND_INT, with the flag that switches the vehicle
    to GUIDED) per waypoint; the next one when the vehicle reports the point reached
    (MISSION_ITEM_REACHED, as ArduPlane does when it starts circling a guided point, or when
    its fix is within the loiter radius), after the waypoint's loiter time.

Progress comes back as the autopilot events the planners replan on: a NAV_WAYPOINT reached is
``waypoint_reached`` (and ``loiter_started`` when it has a loiter, ``plan_exhausted`` when it is
the last waypoint and has none), a NAV_LOITER_TIME reached is ``loiter_finished``.

A vehicle's refusal (MISSION_ACK error, COMMAND_ACK not accepted) or silence (no answer after
the retries) is an event; the vehicle keeps what it flies, and the plan is sent again
``REDELIVER_AFTER_S`` later (``REDELIVERIES`` times at most) unless a newer one comes first.

Safety: a plan is checked against the fence and the minimum altitude (:mod:`.fence`) before
anything is sent; refused, it is an event and the vehicle keeps what it flies. Nothing is sent to
a vehicle that is disarmed, below the minimum altitude (taking off, landing), or whose link is
lost (guidance pauses, and resumes with the latest
plan when the link is back). Once guidance has put a vehicle in its mode, a mode it did not ask
for (the pilot's switch, a failsafe) stops guidance of that vehicle at once, until the vehicle is
put back in the guidance mode. Every command sent and every acknowledgement is an event, and
every packet is in the log raw.
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass, field
from typing import Any

from sat_replay.geodesy import LocalProjection, local_radii_m
from sat_replay.live.fence import Fence
from sat_replay.live.link import GCS_SYSTEM_ID, MavlinkLink, is_vehicle_heartbeat
from sat_replay.mission.source import AutopilotEvent
from sat_replay.types import Event, Plan, UavPlan, Waypoint

METHODS = ("mission", "reposition")
TIMEOUT_S = 1.5
"""Wall seconds to wait for the vehicle's next request or acknowledgement (MAVLink's default)."""
RETRIES = 5
REDELIVER_AFTER_S = 5.0
"""A plan the vehicle refused (or never answered for) is sent again after this much mission
time, ``REDELIVERIES`` times at most, unless a newer plan comes first."""
REDELIVERIES = 3
MAX_WAYPOINTS = 100
"""Waypoints of one plan sent at most (the rest of a long path is left out, with an event)."""
MAV_AUTOPILOT_ARDUPILOTMEGA = 3
MAV_AUTOPILOT_PX4 = 12
MAV_FRAME_GLOBAL_RELATIVE_ALT_INT = 6
MAV_CMD_NAV_WAYPOINT = 16
MAV_CMD_NAV_LOITER_UNLIM = 17
MAV_CMD_NAV_LOITER_TIME = 19
MAV_CMD_DO_SET_MODE = 176
MAV_CMD_DO_REPOSITION = 192
MAV_DO_REPOSITION_FLAGS_CHANGE_MODE = 1
MAV_MODE_FLAG_CUSTOM_MODE_ENABLED = 1
MAV_MISSION_ACCEPTED = 0
MAV_RESULT_ACCEPTED = 0
MAV_RESULT_IN_PROGRESS = 5
MAV_SAFETY_ARMED = 128


@dataclass(frozen=True)
class Flavour:
    """How an autopilot family takes a mission and names its modes: the heartbeat custom mode
    of each guidance mode and the DO_SET_MODE parameters that select it."""

    name: str
    first_seq: int
    """Seq of the first plan item (ArduPilot keeps home at 0)."""
    mission_mode: tuple[int, float, float]
    guided_mode: tuple[int, float, float]


ARDUPILOT = Flavour("ArduPilot", 1, (10, 10.0, 0.0), (15, 15.0, 0.0))
"""ArduPlane AUTO (10) and GUIDED (15) (pymavlink's mode_mapping_apm)."""
PX4 = Flavour("PX4", 0, ((4 << 16) | (4 << 24), 4.0, 4.0), ((4 << 16) | (3 << 24), 4.0, 3.0))
"""PX4 AUTO.MISSION (main mode 4, sub mode 4) and AUTO.LOITER (4, 3), the mode a reposition
leaves it in. Untested against a PX4 vehicle."""


def flavour_of(autopilot: int) -> Flavour:
    return PX4 if autopilot == MAV_AUTOPILOT_PX4 else ARDUPILOT


@dataclass(frozen=True)
class MissionItem:
    """One item to upload and what reaching it means (``kind``: home, waypoint, loiter, hold;
    ``index`` the plan waypoint's)."""

    seq: int
    command: int
    params: tuple[float, float, float, float]
    latitude_e7: int
    longitude_e7: int
    alt_m: float
    kind: str
    index: int = -1
    target_id: int = -1
    loiter_s: float = 0.0


def plan_waypoints(plan: UavPlan) -> tuple[Waypoint, ...]:
    """What the autopilot flies of a UAV's plan: its waypoints, else its path's points (as the
    simulated autopilot does), at most MAX_WAYPOINTS."""
    points = plan.waypoints or tuple(Waypoint(x, y) for x, y in plan.path)
    return points[:MAX_WAYPOINTS]


def build_mission(
    waypoints: tuple[Waypoint, ...],
    projection: LocalProjection,
    alt_m: float,
    loiter_radius_m: float,
    flavour: Flavour,
) -> list[MissionItem]:
    """The mission of ``waypoints`` (see the module docstring)."""
    items: list[MissionItem] = []

    def add(command: int, params: tuple[float, ...], w: Waypoint, kind: str, index: int) -> None:
        lat, lon = projection.to_geodetic(w.x_m, w.y_m)
        p = (*params, 0.0, 0.0, 0.0, 0.0)
        items.append(
            MissionItem(
                len(items),
                command,
                (p[0], p[1], p[2], p[3]),
                round(float(lat) * 1e7),
                round(float(lon) * 1e7),
                0.0 if kind == "home" else alt_m,
                kind,
                index,
                w.target_id,
                w.loiter_s,
            )
        )

    radius = -abs(loiter_radius_m)  # negative: counter-clockwise
    if flavour.first_seq:  # ArduPilot's item 0, home: overwritten by the vehicle
        add(MAV_CMD_NAV_WAYPOINT, (), waypoints[0], "home", -1)
    for i, w in enumerate(waypoints):
        add(MAV_CMD_NAV_WAYPOINT, (), w, "waypoint", i)
        if w.loiter_s > 0:
            add(MAV_CMD_NAV_LOITER_TIME, (w.loiter_s, 0.0, radius), w, "loiter", i)
    add(MAV_CMD_NAV_LOITER_UNLIM, (0.0, 0.0, radius), waypoints[-1], "hold", len(waypoints) - 1)
    return items


@dataclass
class _Pending:
    """A message awaiting its answer: resent every TIMEOUT_S, RETRIES times."""

    message: Any
    what: str
    deadline_wall: float
    tries: int = 1


@dataclass
class VehicleGuidance:
    """Guidance of one vehicle (system id): its state, the plan to deliver and the one flown."""

    system_id: int
    component_id: int = 1
    flavour: Flavour = ARDUPILOT
    custom_mode: int = -1
    armed: bool = False
    link_up: bool = True
    relative_alt_m: float = math.nan
    latitude_deg: float = math.nan
    longitude_deg: float = math.nan
    state: str = "idle"
    """idle, uploading, starting (switching mode), active, stopped (pilot), failed."""
    engaged_once: bool = False
    expected_mode: int = -1
    wanted: tuple[float, tuple[Waypoint, ...]] | None = None
    """(plan time, waypoints) to deliver next."""
    items: list[MissionItem] = field(default_factory=list)
    """The mission being uploaded or flown."""
    reached: set[int] = field(default_factory=set)
    upload: _Pending | None = None
    command: _Pending | None = None
    uploads: int = 0
    waypoints: tuple[Waypoint, ...] = ()
    """Reposition: the waypoints being flown, the current index, its loiter's end."""
    index: int = 0
    loiter_until_s: float | None = None
    waiting_reported: str = ""
    delivering: tuple[float, tuple[Waypoint, ...]] | None = None
    """The plan being delivered (plan time, waypoints), kept to send it again after a refusal."""
    redeliveries: int = 0
    redeliver_at_s: float | None = None


class Guidance:
    """Runs in the link thread (:class:`~sat_replay.live.link.LinkHandler`); plans arrive from
    the mission loop through :meth:`submit`."""

    def __init__(
        self,
        link: MavlinkLink,
        projection: LocalProjection,
        fence: Fence,
        *,
        method: str = "mission",
        alt_m: float | None = None,
        loiter_radius_m: float = 126.0,
    ) -> None:
        if method not in METHODS:
            raise ValueError(f"guidance method must be one of {', '.join(METHODS)}")
        self.link = link
        self.projection = projection
        self.fence = fence
        self.method = method
        self.alt_m = alt_m
        self.loiter_radius_m = loiter_radius_m
        self.vehicles: dict[int, VehicleGuidance] = {}
        self.refused = 0
        self._submitted: dict[int, tuple[float, UavPlan]] = {}
        """Plans from the loop not looked at yet, by UAV (the link thread checks them)."""
        self._lock = threading.Lock()

    # --- from the mission loop ------------------------------------------------------------

    def submit(self, plan: Plan) -> list[Event]:
        """Take each UAV's plan; the link thread checks it against the fence when it may go
        (a newer plan replaces one not sent yet). Nothing to report here: an empty list."""
        with self._lock:
            for uav_plan in plan.uavs:
                self._submitted[uav_plan.uav_id] = (plan.t_s, uav_plan)
        return []

    def _take_submitted(self, t_s: float, vehicle: VehicleGuidance) -> None:
        """A plan from the loop becomes the one to deliver, or is refused with an event."""
        with self._lock:
            submitted = self._submitted.pop(vehicle.system_id, None)
        if submitted is None:
            return
        plan_t_s, plan = submitted
        why = self._refusal(vehicle, plan)
        if why:
            self.refused += 1
            self._event(
                t_s,
                vehicle,
                "guidance_refused",
                f"plan of {plan_t_s:.1f} s not sent: {why}",
                "warning",
            )
            return
        with self._lock:
            vehicle.wanted = (plan_t_s, plan_waypoints(plan))

    def _refusal(self, vehicle: VehicleGuidance, plan: UavPlan) -> str:
        if not (plan.waypoints or plan.path):
            return "the plan is empty"
        alt = self._alt(vehicle)
        if not math.isfinite(alt):
            return "no altitude to fly at (no GLOBAL_POSITION_INT yet: give --alt)"
        if len(plan.waypoints or plan.path) > MAX_WAYPOINTS:
            plan = UavPlan(plan.uav_id, plan_waypoints(plan), (), plan.order)
        return self.fence.check(plan, self.loiter_radius_m, alt)

    def _alt(self, vehicle: VehicleGuidance) -> float:
        if self.alt_m is not None:
            return self.alt_m
        return float(round(vehicle.relative_alt_m))  # NaN until a fix came

    # --- the link thread ------------------------------------------------------------------

    def on_message(self, t_s: float, message: Any) -> None:
        kind = message.get_type()
        system_id = int(message.get_srcSystem())
        if kind == "HEARTBEAT":
            if is_vehicle_heartbeat(message):
                self._heartbeat(t_s, system_id, message)
            return
        vehicle = self.vehicles.get(system_id)
        if vehicle is None:
            return
        if kind == "GLOBAL_POSITION_INT":
            vehicle.relative_alt_m = message.relative_alt * 1e-3
            vehicle.latitude_deg, vehicle.longitude_deg = message.lat * 1e-7, message.lon * 1e-7
            self._check_arrival(t_s, vehicle)
            return
        if getattr(message, "target_system", GCS_SYSTEM_ID) not in (0, GCS_SYSTEM_ID):
            return  # meant for another ground station
        if kind in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
            self._request(t_s, vehicle, message)
        elif kind == "MISSION_ACK":
            self._mission_ack(t_s, vehicle, message)
        elif kind == "COMMAND_ACK":
            self._command_ack(t_s, vehicle, message)
        elif kind == "MISSION_ITEM_REACHED":
            self._reached(t_s, vehicle, int(message.seq))

    def on_link(self, t_s: float, system_id: int, up: bool) -> None:
        vehicle = self.vehicles.get(system_id)
        if vehicle is None:
            return
        vehicle.link_up = up
        if up:
            if vehicle.state in ("uploading", "starting"):
                vehicle.state = "idle"
            self._event(t_s, vehicle, "guidance_resumed", "link back: guidance resumes")
            return
        if vehicle.state in ("uploading", "starting") and vehicle.wanted is None:
            vehicle.wanted = vehicle.delivering
        vehicle.upload = vehicle.command = None
        self._event(t_s, vehicle, "guidance_paused", "link lost: nothing is sent until it is back")

    def poll(self, t_s: float) -> None:
        wall = time.monotonic()
        for vehicle in list(self.vehicles.values()):
            if not vehicle.link_up:
                continue
            self._retry(t_s, wall, vehicle)
            self._redeliver(t_s, vehicle)
            if vehicle.loiter_until_s is not None and t_s >= vehicle.loiter_until_s:
                self._loiter_done(t_s, vehicle)
            if vehicle.state in ("uploading", "starting", "stopped"):
                continue
            with self._lock:
                pending = vehicle.wanted is not None or vehicle.system_id in self._submitted
            if not pending:
                continue
            why = self._waiting(vehicle)
            if why:
                if vehicle.waiting_reported != why:
                    vehicle.waiting_reported = why
                    self._event(t_s, vehicle, "guidance_waiting", f"{why}: nothing is sent")
                continue
            vehicle.waiting_reported = ""
            self._take_submitted(t_s, vehicle)
            with self._lock:
                wanted = vehicle.wanted
            if wanted is None:
                continue
            with self._lock:
                vehicle.wanted = None
            self._deliver(t_s, vehicle, wanted[0], wanted[1])

    def _waiting(self, vehicle: VehicleGuidance) -> str:
        """Why guidance may not take the vehicle now ("" when it may)."""
        if not vehicle.armed:
            return "disarmed"
        minimum = self.fence.min_alt_m
        if minimum > 0 and not vehicle.relative_alt_m >= minimum:  # NaN: no altitude yet
            return f"below the minimum altitude {minimum:g} m (or no GLOBAL_POSITION_INT yet)"
        return ""

    # --- delivery -------------------------------------------------------------------------

    def _failed(self, t_s: float, vehicle: VehicleGuidance) -> None:
        """The delivery failed: the vehicle keeps what it flies; the plan goes again later."""
        vehicle.state = "failed"
        if vehicle.delivering is not None and vehicle.redeliveries < REDELIVERIES:
            vehicle.redeliver_at_s = t_s + REDELIVER_AFTER_S

    def _redeliver(self, t_s: float, vehicle: VehicleGuidance) -> None:
        if vehicle.redeliver_at_s is None or t_s < vehicle.redeliver_at_s:
            return
        vehicle.redeliver_at_s = None
        with self._lock:
            if vehicle.wanted is not None or vehicle.delivering is None:
                return  # a newer plan came
            vehicle.wanted = vehicle.delivering
        vehicle.redeliveries += 1
        self._event(
            t_s,
            vehicle,
            "guidance_retry",
            f"the plan of {vehicle.delivering[0]:.1f} s again (time {vehicle.redeliveries + 1})",
        )

    def _deliver(
        self, t_s: float, vehicle: VehicleGuidance, plan_t_s: float, waypoints: tuple[Waypoint, ...]
    ) -> None:
        if vehicle.delivering is None or vehicle.delivering[0] != plan_t_s:
            vehicle.redeliveries = 0
        vehicle.delivering = (plan_t_s, waypoints)
        vehicle.redeliver_at_s = None
        alt = self._alt(vehicle)
        if self.method == "reposition":
            vehicle.waypoints, vehicle.index, vehicle.loiter_until_s = waypoints, 0, None
            self._reposition(t_s, vehicle)
            return
        vehicle.items = build_mission(
            waypoints, self.projection, alt, self.loiter_radius_m, vehicle.flavour
        )
        vehicle.reached = set()
        vehicle.uploads += 1
        vehicle.state = "uploading"
        count = self.link.mav.mission_count_encode(
            vehicle.system_id, vehicle.component_id, len(vehicle.items), 0
        )
        what = (
            f"MISSION_COUNT {len(vehicle.items)} (upload {vehicle.uploads}, "
            f"plan of {plan_t_s:.1f} s)"
        )
        vehicle.upload = self._send(t_s, vehicle, count, what)

    def _send(self, t_s: float, vehicle: VehicleGuidance, message: Any, what: str) -> _Pending:
        self.link.send(message, t_s)
        self._event(t_s, vehicle, "guidance_sent", what)
        return _Pending(message, what, time.monotonic() + TIMEOUT_S)

    def _retry(self, t_s: float, wall: float, vehicle: VehicleGuidance) -> None:
        for slot in ("upload", "command"):
            pending: _Pending | None = getattr(vehicle, slot)
            if pending is None or wall < pending.deadline_wall:
                continue
            if pending.tries > RETRIES:
                setattr(vehicle, slot, None)
                self._failed(t_s, vehicle)
                self._event(
                    t_s,
                    vehicle,
                    "guidance_error",
                    f"no answer to {pending.what} after {pending.tries} tries: given up",
                    "error",
                )
                continue
            pending.tries += 1
            pending.deadline_wall = wall + TIMEOUT_S
            self.link.send(pending.message, t_s)
            self._event(t_s, vehicle, "guidance_sent", f"{pending.what}, try {pending.tries}")

    def _request(self, t_s: float, vehicle: VehicleGuidance, message: Any) -> None:
        if vehicle.state != "uploading" or getattr(message, "mission_type", 0) != 0:
            return
        seq = int(message.seq)
        if not 0 <= seq < len(vehicle.items):
            return
        item = vehicle.items[seq]
        mav = self.link.mav
        p1, p2, p3, p4 = item.params
        common = (vehicle.system_id, vehicle.component_id, seq, MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)
        if message.get_type() == "MISSION_REQUEST_INT":
            reply = mav.mission_item_int_encode(
                *common, item.command, 0, 1, p1, p2, p3, p4,
                item.latitude_e7, item.longitude_e7, item.alt_m, 0,
            )  # fmt: skip
        else:
            reply = mav.mission_item_encode(
                *common, item.command, 0, 1, p1, p2, p3, p4,
                item.latitude_e7 * 1e-7, item.longitude_e7 * 1e-7, item.alt_m, 0,
            )  # fmt: skip
        self.link.send(reply, t_s)  # each item is in the raw log; one event per upload
        vehicle.upload = _Pending(reply, f"{reply.get_type()} {seq}", time.monotonic() + TIMEOUT_S)

    def _mission_ack(self, t_s: float, vehicle: VehicleGuidance, message: Any) -> None:
        if vehicle.state != "uploading" or getattr(message, "mission_type", 0) != 0:
            return
        vehicle.upload = None
        result = _enum_name("MAV_MISSION_RESULT", int(message.type))
        if message.type != MAV_MISSION_ACCEPTED:
            self._failed(t_s, vehicle)
            self._event(
                t_s,
                vehicle,
                "guidance_error",
                f"mission refused: MISSION_ACK {result} (upload {vehicle.uploads})",
                "error",
            )
            return
        self._event(
            t_s, vehicle, "guidance_ack", f"MISSION_ACK {result} (upload {vehicle.uploads})"
        )
        first = vehicle.flavour.first_seq
        self.link.send(
            self.link.mav.mission_set_current_encode(
                vehicle.system_id, vehicle.component_id, first
            ),
            t_s,
        )
        self._event(t_s, vehicle, "guidance_sent", f"MISSION_SET_CURRENT {first}")
        self._engage(t_s, vehicle, vehicle.flavour.mission_mode, "AUTO")

    def _engage(
        self, t_s: float, vehicle: VehicleGuidance, mode: tuple[int, float, float], name: str
    ) -> None:
        """Fly in ``mode``: already there, or DO_SET_MODE and wait for the heartbeat."""
        custom, param2, param3 = mode
        vehicle.expected_mode = custom
        if vehicle.custom_mode == custom:
            self._active(t_s, vehicle)
            return
        vehicle.state = "starting"
        command = self.link.mav.command_long_encode(
            vehicle.system_id, vehicle.component_id, MAV_CMD_DO_SET_MODE, 0,
            MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, param2, param3, 0, 0, 0, 0,
        )  # fmt: skip
        vehicle.command = self._send(t_s, vehicle, command, f"DO_SET_MODE {name}")

    def _active(self, t_s: float, vehicle: VehicleGuidance) -> None:
        vehicle.state = "active"
        if not vehicle.engaged_once:
            vehicle.engaged_once = True
            self._event(
                t_s, vehicle, "guidance_engaged", f"flying the plans in mode {vehicle.custom_mode}"
            )

    def _command_ack(self, t_s: float, vehicle: VehicleGuidance, message: Any) -> None:
        pending = vehicle.command
        if pending is None or int(message.command) != int(pending.message.command):
            return
        if message.result == MAV_RESULT_IN_PROGRESS:
            return
        vehicle.command = None
        result = _enum_name("MAV_RESULT", int(message.result))
        command = _enum_name("MAV_CMD", int(message.command)).removeprefix("MAV_CMD_")
        if message.result != MAV_RESULT_ACCEPTED:
            self._failed(t_s, vehicle)
            self._event(t_s, vehicle, "guidance_error", f"COMMAND_ACK {command} {result}", "error")
            return
        self._event(t_s, vehicle, "guidance_ack", f"COMMAND_ACK {command} {result}")
        if vehicle.custom_mode == vehicle.expected_mode:
            self._active(t_s, vehicle)

    def _heartbeat(self, t_s: float, system_id: int, message: Any) -> None:
        vehicle = self.vehicles.get(system_id)
        if vehicle is None:
            with self._lock:
                vehicle = self.vehicles[system_id] = VehicleGuidance(
                    system_id, int(message.get_srcComponent()), flavour_of(int(message.autopilot))
                )
        mode = int(message.custom_mode)
        previous, vehicle.custom_mode = vehicle.custom_mode, mode
        vehicle.armed = bool(message.base_mode & MAV_SAFETY_ARMED)
        if mode == previous:
            return
        if vehicle.state == "stopped":
            if mode in self._guidance_modes(vehicle):  # handed back to guidance
                vehicle.state = "idle"
                with self._lock:
                    if vehicle.wanted is None:
                        vehicle.wanted = vehicle.delivering
                self._event(
                    t_s, vehicle, "guidance_resumed", f"back in mode {mode}: guidance resumes"
                )
            return
        if mode == vehicle.expected_mode:
            if vehicle.state == "starting":
                self._active(t_s, vehicle)
            return
        # Not the mode guidance asked for: once guidance has flown the vehicle (or is switching
        # it), whatever the state (an upload, a refusal waiting to be sent again), it stops.
        # Before that, the modes are the pilot's.
        if vehicle.engaged_once or vehicle.state == "starting":
            self._stop(t_s, vehicle, message)

    def _guidance_modes(self, vehicle: VehicleGuidance) -> tuple[int, ...]:
        flavour = vehicle.flavour
        return (flavour.mission_mode[0] if self.method == "mission" else flavour.guided_mode[0],)

    def _stop(self, t_s: float, vehicle: VehicleGuidance, heartbeat: Any) -> None:
        from sat_replay.live.telemetry import mode_name

        vehicle.state = "stopped"
        vehicle.upload = vehicle.command = None
        vehicle.loiter_until_s = vehicle.redeliver_at_s = None
        self._event(
            t_s,
            vehicle,
            "guidance_stopped",
            f"switched to {mode_name(heartbeat)} (mode {heartbeat.custom_mode}), not by guidance: "
            "guidance stopped",
            "warning",
        )

    # --- progress -------------------------------------------------------------------------

    def _reached(self, t_s: float, vehicle: VehicleGuidance, seq: int) -> None:
        if self.method == "reposition":
            if vehicle.state == "active":
                self._arrived(t_s, vehicle)
            return
        if vehicle.state not in ("active", "starting") or seq in vehicle.reached:
            return
        if not 0 <= seq < len(vehicle.items):
            return
        vehicle.reached.add(seq)
        item = vehicle.items[seq]
        uav = vehicle.system_id
        if item.kind == "waypoint":
            self._autopilot(
                t_s, AutopilotEvent("waypoint_reached", uav, item.target_id, item.index)
            )
            if item.loiter_s > 0:
                self._autopilot(
                    t_s, AutopilotEvent("loiter_started", uav, item.target_id, item.index)
                )
            elif seq + 1 < len(vehicle.items) and vehicle.items[seq + 1].kind == "hold":
                self._autopilot(t_s, AutopilotEvent("plan_exhausted", uav))
        elif item.kind == "loiter":
            self._autopilot(t_s, AutopilotEvent("loiter_finished", uav, item.target_id, item.index))

    def _reposition(self, t_s: float, vehicle: VehicleGuidance) -> None:
        w = vehicle.waypoints[vehicle.index]
        lat, lon = self.projection.to_geodetic(w.x_m, w.y_m)
        alt = self._alt(vehicle)
        command = self.link.mav.command_int_encode(
            vehicle.system_id, vehicle.component_id, MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            MAV_CMD_DO_REPOSITION, 0, 0, -1.0, MAV_DO_REPOSITION_FLAGS_CHANGE_MODE, 0.0,
            math.nan, round(float(lat) * 1e7), round(float(lon) * 1e7), alt,
        )  # fmt: skip
        vehicle.state = (
            "active" if vehicle.custom_mode == vehicle.flavour.guided_mode[0] else "starting"
        )
        vehicle.expected_mode = vehicle.flavour.guided_mode[0]
        vehicle.command = self._send(
            t_s,
            vehicle,
            command,
            f"DO_REPOSITION waypoint {vehicle.index} at ({w.x_m:.0f}, {w.y_m:.0f}) m, {alt:g} m",
        )

    def _check_arrival(self, t_s: float, vehicle: VehicleGuidance) -> None:
        if self.method != "reposition" or vehicle.state != "active" or not vehicle.waypoints:
            return
        if vehicle.loiter_until_s is not None or vehicle.index >= len(vehicle.waypoints):
            return
        w = vehicle.waypoints[vehicle.index]
        lat, lon = self.projection.to_geodetic(w.x_m, w.y_m)
        m_m, n_m = local_radii_m(float(lat))
        north = math.radians(vehicle.latitude_deg - float(lat)) * m_m
        east = math.radians(vehicle.longitude_deg - float(lon)) * n_m * math.cos(math.radians(lat))
        if math.hypot(east, north) <= self.loiter_radius_m:
            self._arrived(t_s, vehicle)

    def _arrived(self, t_s: float, vehicle: VehicleGuidance) -> None:
        if vehicle.loiter_until_s is not None or vehicle.index >= len(vehicle.waypoints):
            return
        w = vehicle.waypoints[vehicle.index]
        uav = vehicle.system_id
        self._autopilot(t_s, AutopilotEvent("waypoint_reached", uav, w.target_id, vehicle.index))
        if w.loiter_s > 0:
            self._autopilot(t_s, AutopilotEvent("loiter_started", uav, w.target_id, vehicle.index))
            vehicle.loiter_until_s = t_s + w.loiter_s
        elif vehicle.index + 1 < len(vehicle.waypoints):
            vehicle.index += 1
            self._reposition(t_s, vehicle)
        else:
            vehicle.index += 1
            self._autopilot(t_s, AutopilotEvent("plan_exhausted", uav))

    def _loiter_done(self, t_s: float, vehicle: VehicleGuidance) -> None:
        w = vehicle.waypoints[vehicle.index]
        vehicle.loiter_until_s = None
        self._autopilot(
            t_s, AutopilotEvent("loiter_finished", vehicle.system_id, w.target_id, vehicle.index)
        )
        vehicle.index += 1
        if vehicle.index < len(vehicle.waypoints):
            self._reposition(t_s, vehicle)

    # --- events ---------------------------------------------------------------------------

    def _event(
        self, t_s: float, vehicle: VehicleGuidance, name: str, text: str, level: str = "info"
    ) -> None:
        self.link.emit(t_s, Event(t_s, name, f"uav {vehicle.system_id}: {text}", level))

    def _autopilot(self, t_s: float, event: AutopilotEvent) -> None:
        self.link.emit_autopilot(t_s, event)


def _enum_name(enum: str, value: int) -> str:
    from pymavlink.dialects.v20 import ardupilotmega as mavlink

    entry = mavlink.enums[enum].get(value)
    return entry.name if entry is not None else f"{enum} {value}"
