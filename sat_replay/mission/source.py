"""What a mission source is: the one interface the loop reads.

The simulator, a recorded log (open- or closed-loop replay), an imported flight and a live
link are each a :class:`Source`. A source yields one :class:`StepData` per step of the world's
``dt_s``; ``actuate`` hands it a plan (a source that cannot act, such as the recorded flight of
an open-loop replay, ignores it).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

from sat_replay.log.fix import GeoFix
from sat_replay.mission.world import LateTarget
from sat_replay.types import DetectionSet, Event, MavlinkRaw, Plan, TruthSet, UavState


@dataclass(frozen=True)
class AutopilotEvent:
    name: str  # waypoint_reached, loiter_started, loiter_finished, plan_exhausted
    uav_id: int
    target_id: int = -1
    index: int = -1


@dataclass
class StepData:
    """What a source yields for one step: the UAVs, the sensor scans made at this step (possibly
    none), the truth (simulation only) and what happened.

    The truth is built on first use by ``truth_at`` (a mission reads it at its estimate times
    and replans only, and building it is a tenth of a step's cost).

    A live link also hands over what only the log needs: ``telemetry``, every UAV state received
    in the step (several per UAV; the sinks record these instead of ``uavs``, the latest state
    of each UAV, which the observers and the planner see; None: record ``uavs``), the
    autopilots' own geodetic ``fixes``, the raw ``link_messages``, and ``source_events``, what
    the source observed (mode changes, autopilot texts, link loss, guidance), emitted as
    mission events."""

    t_s: float
    uavs: tuple[UavState, ...]
    scans: tuple[DetectionSet, ...] = ()
    truth_at: Callable[[], TruthSet] | None = None
    events: list[AutopilotEvent] = field(default_factory=list)
    new_targets: tuple[LateTarget, ...] = ()
    telemetry: tuple[UavState, ...] | None = None
    fixes: tuple[GeoFix, ...] = ()
    link_messages: tuple[MavlinkRaw, ...] = ()
    source_events: tuple[Event, ...] = ()
    truth_scans_at: Callable[[], tuple[DetectionSet, ...]] | None = None
    """Builds :attr:`truth_scans` on first use (only the sinks read them)."""
    _truth: TruthSet | None = field(default=None, init=False, repr=False)
    _truth_scans: tuple[DetectionSet, ...] | None = field(default=None, init=False, repr=False)

    @property
    def truth(self) -> TruthSet | None:
        if self._truth is None and self.truth_at is not None:
            self._truth = self.truth_at()
        return self._truth

    @property
    def truth_scans(self) -> tuple[DetectionSet, ...]:
        """The scans with each detection's true origin (a simulator whose sensor has errors),
        recorded for scoring and never given to the observers."""
        if self._truth_scans is None:
            self._truth_scans = self.truth_scans_at() if self.truth_scans_at is not None else ()
        return self._truth_scans


class Source(Protocol):
    """``initial`` is the state at t = 0; ``step`` the next step, or None when the source has
    no more; ``idle_uavs`` the UAVs whose plan is flown to its end."""

    has_truth: bool

    def initial(self) -> StepData: ...
    def step(self) -> StepData | None: ...
    def actuate(self, plan: Plan) -> None: ...
    def idle_uavs(self) -> list[int]: ...
