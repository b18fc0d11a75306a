"""A recorded mission as a source for the mission loop (open-loop replay).

The log's UAV telemetry and detections are put on a virtual clock of the mission's step dt:
step k carries, for each UAV, its latest state recorded in (t_{k-1}, t_k] (or the one before,
when telemetry is sparser than dt; its start in the world before its first state), and every
detection scan recorded in that window. Truth, when the log has it, rides along for the
metrics. The recorded plans and their times are kept for the replay to compare against.
Nothing is actuated: the flight is what was flown.

Only physical messages are read (:class:`~sat_replay.replay.contents.ContentFilter`): the
others are skipped and counted, so the replay's work is bounded by the configured duration.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass, field
from typing import Generic, TypeVar

from sat_replay.log import topics
from sat_replay.log.reader import MissionReader
from sat_replay.mission.source import AutopilotEvent, StepData
from sat_replay.mission.world import LateTarget, World
from sat_replay.replay.contents import ContentFilter
from sat_replay.types import DetectionSet, Event, Plan, TruthSet, UavState

_REPLAYED_KINDS = frozenset(
    {
        topics.TopicKind.UAV_STATE,
        topics.TopicKind.DETECTIONS,
        topics.TopicKind.TRUTH,
        topics.TopicKind.PLAN,
        topics.TopicKind.EVENTS,
    }
)
_AUTOPILOT_EVENTS = frozenset(
    {"waypoint_reached", "loiter_started", "loiter_finished", "plan_exhausted"}
)


@dataclass
class RecordedMission:
    """The parts of a log the replay needs, read once, in time order."""

    uav_states: list[UavState] = field(default_factory=list)
    scans: list[DetectionSet] = field(default_factory=list)
    truth: list[TruthSet] = field(default_factory=list)
    plans: list[Plan] = field(default_factory=list)
    events: list[Event] = field(default_factory=list)
    problems: tuple[str, ...] = ()
    complete: bool = True

    @classmethod
    def read(cls, reader: MissionReader, contents: ContentFilter) -> RecordedMission:
        """The log's messages that ``contents`` keeps (it counts the others)."""
        out = cls()
        summary = reader.summary
        out.complete, out.problems = summary.complete, summary.problems
        # Only what the replay feeds or compares: the recorded estimates are not decoded.
        wanted = [t for t in summary.topics if topics.kind_of(t) in _REPLAYED_KINDS]
        for topic, log_t_s, obj in reader.messages(wanted):
            if not contents.keep(topic, log_t_s, obj):
                continue
            if topic == topics.DETECTIONS:
                out.scans.append(obj)
            elif topic == topics.TRUTH:
                out.truth.append(obj)
            elif topic == topics.PLAN:
                out.plans.append(obj)
            elif topic == topics.EVENTS:
                out.events.append(obj)
            elif topics.kind_of(topic) is topics.TopicKind.UAV_STATE:
                out.uav_states.append(obj)
        return out

    @property
    def end_s(self) -> float:
        times = [s.t_s for s in self.uav_states[-1:]] + [s.t_s for s in self.scans[-1:]]
        return max(times, default=0.0)


class LogSource:
    """Feeds a :class:`RecordedMission` to the loop one dt step at a time."""

    def __init__(self, world: World, recorded: RecordedMission) -> None:
        self.world = world
        self.recorded = recorded
        self.has_truth = bool(recorded.truth)
        self._dt = world.dt_s
        self._tol = 1e-6 * world.dt_s
        self._states = _Cursor(recorded.uav_states)
        self._scans = _Cursor(recorded.scans)
        self._truth = _Cursor(recorded.truth)
        self._events = _Cursor([e for e in recorded.events if e.name in _AUTOPILOT_EVENTS])
        self._pending: list[LateTarget] = sorted(world.late_targets, key=lambda lt: lt.t_s)
        self._latest: dict[int, UavState] = {}
        self._last_truth: TruthSet | None = None
        self._uavs: tuple[UavState, ...] | None = None
        self._step = 0
        self._end_step = round(recorded.end_s / self._dt)

    def _advance(self, t_s: float) -> StepData:
        upto = t_s + self._tol
        states = self._states.until(upto)
        for state in states:
            self._latest[state.uav_id] = state
        scans = tuple(self._scans.until(upto))
        truths = self._truth.until(upto)
        if truths:
            self._last_truth = truths[-1]
        events = [AutopilotEvent(e.name, -1) for e in self._events.until(upto)]
        new = []
        while self._pending and self._pending[0].t_s <= upto:
            new.append(self._pending.pop(0))
        missing = [i for i in range(len(self.world.uavs)) if i not in self._latest]
        if states or self._uavs is None or missing:
            held = dict(self._latest)
            held.update((i, self._at_start(i, t_s)) for i in missing)
            self._uavs = tuple(held[k] for k in sorted(held))
        uavs = self._uavs
        truth = self._last_truth
        truth_at = None if truth is None else lambda: truth
        return StepData(t_s, uavs, scans, truth_at, events, tuple(new))

    def _at_start(self, uav: int, t_s: float) -> UavState:
        """A UAV before its first recorded state (a log that lost its first chunk, or whose
        first states were skipped): where the world starts it."""
        start = self.world.uavs[uav]
        return UavState(uav, t_s, start.x_m, start.y_m, start.heading_rad, self.world.speed_mps)

    def initial(self) -> StepData:
        return self._advance(0.0)

    def step(self) -> StepData | None:
        if self._step >= self._end_step:
            return None
        self._step += 1
        return self._advance(self._step * self._dt)

    def actuate(self, plan: Plan) -> None:
        """Open loop: the recorded flight is not changed."""

    def idle_uavs(self) -> list[int]:
        return []


T = TypeVar("T")


class _Cursor(Generic[T]):
    """Hands out the items of a time-ordered list up to a time, once each."""

    def __init__(self, items: list[T]) -> None:
        self._items = items
        self._times = [item.t_s for item in items]  # type: ignore[attr-defined]
        self._i = 0

    def until(self, t_s: float) -> list[T]:
        start = self._i
        end = self._i = bisect.bisect_right(self._times, t_s, start)
        return self._items[start:end] if end > start else []
