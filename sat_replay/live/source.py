"""The live link as a mission source: one :class:`~sat_replay.mission.source.StepData` per tick
of the world's ``dt_s`` on the mission clock.

``step()`` waits until the clock reaches the next tick k * dt_s (at once when the loop runs
behind, e.g. after a long plan: it then catches up tick by tick), drains what the link and the
detection feed delivered up to that time, and returns it: the latest state of every vehicle
(what the observers and the planner see), every state, fix and raw packet received in the step
(what the log keeps), the virtual targets' scans and truth, the real detections, the autopilot
events of guidance (and ``plan_exhausted`` for a vehicle heard for the first time: it has no
plan yet) and the link's events. It returns None once ``stop`` is set (Ctrl-C,
SIGTERM, the end of ``--duration`` is the loop's). ``actuate(plan)`` hands the plan to guidance,
when there is guidance.

Virtual targets scan on their own grid (every sensor_period_s) from each vehicle's latest
state moved on along its heading to the scan time; a vehicle whose last fix is older than
``MAX_FIX_GAP_S`` is not scanned (no position is invented over a GPS or link gap).
"""

from __future__ import annotations

import math
import threading
from typing import Any

import numpy as np

from sat_replay.importers.virtual_targets import MAX_FIX_GAP_S, VirtualTargets
from sat_replay.live.clock import MissionClock
from sat_replay.live.detections_feed import DetectionFeed, FeedMessage, place
from sat_replay.live.guidance import Guidance
from sat_replay.live.link import MavlinkLink
from sat_replay.live.status import StatusBoard
from sat_replay.live.telemetry import Telemetry
from sat_replay.mission.source import AutopilotEvent, StepData
from sat_replay.mission.world import LateTarget, World
from sat_replay.types import Detection, DetectionSet, Event, MavlinkRaw, Plan, UavState


class LiveSource:
    def __init__(
        self,
        world: World,
        clock: MissionClock,
        link: MavlinkLink,
        telemetry: Telemetry,
        stop: threading.Event,
        *,
        targets: VirtualTargets | None = None,
        feed: DetectionFeed | None = None,
        guidance: Guidance | None = None,
        status: StatusBoard | None = None,
        on_step: Any = None,
        first_events: list[Event] | None = None,
    ) -> None:
        self.world = world
        self.clock = clock
        self.link = link
        self.telemetry = telemetry
        self.stop = stop
        self.targets = targets
        self.feed = feed
        self.guidance = guidance
        self.status = status
        self.on_step = on_step
        self.has_truth = targets is not None
        self.steps = 0
        self.scan_gaps = 0
        self.unplaced_detections = 0
        self.unreadable_packets = 0
        self._late = {late.target_id: late for late in world.late_targets}
        self._pending_events: list[Event] = list(first_events or ())
        self._seen: set[int] = set()

    # --- the Source protocol --------------------------------------------------------------

    def initial(self) -> StepData:
        """Mission time 0: what was received while waiting for the vehicle, its first fix last
        (the first plan starts from it)."""
        return self._collect(0.0)

    def step(self) -> StepData | None:
        if self.stop.is_set():
            return None
        t_s = (self.steps + 1) * self.world.dt_s
        if not self.clock.wait_until(t_s, self.stop):
            return None
        self.steps += 1
        return self._collect(t_s)

    def actuate(self, plan: Plan) -> None:
        if self.status is not None:
            self.status.plan(plan)
        if self.guidance is not None:
            self._pending_events += self.guidance.submit(plan)

    def idle_uavs(self) -> list[int]:
        return []

    # --- one step -------------------------------------------------------------------------

    def _collect(self, t_s: float) -> StepData:
        raws: list[MavlinkRaw] = []
        autopilot: list[AutopilotEvent] = []
        events, self._pending_events = self._pending_events, []
        for item in self.link.drain(t_s):
            if item.raw is not None:
                raws.append(item.raw)
            if item.message is not None:
                self._telemetry(item.t_s, item.message, events)
            if item.event is not None:
                events.append(item.event)
            if item.autopilot_event is not None:
                autopilot.append(item.autopilot_event)
        gathered = self.telemetry.take()
        events += gathered.events
        latest = tuple(self.telemetry.latest[k] for k in sorted(self.telemetry.latest))
        for state in latest:  # a vehicle heard first now has no plan: the planner's rule replans
            if state.uav_id not in self._seen:
                self._seen.add(state.uav_id)
                if self.steps:
                    autopilot.append(AutopilotEvent("plan_exhausted", state.uav_id))
        scans: list[DetectionSet] = []
        new_targets: list[LateTarget] = []
        truth_at = None
        if self.targets is not None:
            if self.steps:
                new_targets, entered = self._step_targets(t_s)
                events += entered
                scans += self._virtual_scans(t_s, latest)
            truth_at = self.targets.truth
        if self.feed is not None:
            feed_scans, feed_events = self._real_detections(t_s)
            scans += feed_scans
            events += feed_events
        if self.status is not None:
            self.status.t_s = t_s
            self.status.scan_gaps = self.scan_gaps
        if self.on_step is not None:
            self.on_step()
        return StepData(
            t_s,
            latest,
            tuple(scans),
            truth_at,
            autopilot,
            tuple(new_targets),
            telemetry=tuple(gathered.states),
            fixes=tuple(gathered.fixes),
            link_messages=tuple(raws),
            source_events=tuple(sorted(events, key=lambda e: e.t_s)),
        )

    def _telemetry(self, t_s: float, message: Any, events: list[Event]) -> None:
        """One packet into the telemetry; a packet it cannot read is an event, never the end
        of the recording (the packet is in the log raw all the same)."""
        try:
            self.telemetry.handle(t_s, message)
        except Exception as exc:
            self.unreadable_packets += 1
            if self.unreadable_packets <= 20:
                events.append(
                    Event(
                        t_s,
                        "link_error",
                        f"{message.get_type()} from system {message.get_srcSystem()} not "
                        f"read: {type(exc).__name__}: {exc}",
                        "error",
                    )
                )

    def _step_targets(self, t_s: float) -> tuple[list[LateTarget], list[Event]]:
        assert self.targets is not None
        entered = self.targets.step()
        new_targets = [self._late[i] for i in entered if i in self._late]
        events = [  # scenario late targets are announced by the loop as target_added
            Event(t_s, "target_added", f"virtual target {i} enters")
            for i in entered
            if i not in self._late
        ]
        return new_targets, events

    def _virtual_scans(self, t_s: float, latest: tuple[UavState, ...]) -> list[DetectionSet]:
        assert self.targets is not None
        if not self.targets.scan_due:
            return []
        scans = []
        for state in latest:
            xy = position_at(state, t_s)
            if xy is None:
                self.scan_gaps += 1
                continue
            scans.append(self.targets.scan(xy, state.uav_id))
        return scans

    def _real_detections(self, t_s: float) -> tuple[list[DetectionSet], list[Event]]:
        assert self.feed is not None
        scans, events = [], []
        for item in self.feed.drain(t_s):
            if isinstance(item, Event):
                events.append(item)
                continue
            scans.append(self._placed(item))
        return scans, events

    def _placed(self, message: FeedMessage) -> DetectionSet:
        state = self.telemetry.latest.get(message.uav_id)
        uav_xy = None
        if state is not None:
            moved = position_at(state, message.t_s)
            uav_xy = None if moved is None else (float(moved[0]), float(moved[1]))
        detections = []
        for d in message.detections:
            xy = place(d, self.telemetry.projection, uav_xy)
            if xy is None or not (math.isfinite(xy[0]) and math.isfinite(xy[1])):
                self.unplaced_detections += 1
                continue
            detections.append(Detection(d.target_id, xy[0], xy[1]))
        return DetectionSet(message.t_s, message.uav_id, tuple(detections))


def position_at(state: UavState, t_s: float) -> np.ndarray | None:
    """The UAV's position at ``t_s``: its state moved on along its heading and turn rate (an arc,
    (1.2)); None when the state is more than MAX_FIX_GAP_S old."""
    age = t_s - state.t_s
    if age > MAX_FIX_GAP_S:
        return None
    age = max(0.0, age)
    v, psi, u = state.speed_mps, state.heading_rad, state.turn_rate_rps
    if abs(u) < 1e-9:
        return np.array([state.x_m + v * age * math.cos(psi), state.y_m + v * age * math.sin(psi)])
    psi1 = psi + u * age
    return np.array(
        [
            state.x_m + v / u * (math.sin(psi1) - math.sin(psi)),
            state.y_m - v / u * (math.cos(psi1) - math.cos(psi)),
        ]
    )
