"""The mission loop, written once: a source feeds the observers; at replanning times the planner
gets a snapshot and its plan goes to actuation; everything goes to the sinks.

Simulation, closed-loop replay, open-loop replay and a live link are this loop with different
sources. A world of infinite duration runs until its source ends (a live link: until stopped);
a loop without a planner records what its source gives and never plans.

A stop request (:mod:`sat_replay.stop`: Ctrl-C, SIGTERM, SIGHUP) is checked at every step: the
loop then ends the mission where it is, as cut short. A plan being made when the request came
is replaced by the fallback (the solvers stop early on a request, so the plan would not be the
planner's own), the event ``mission_cut_short`` says when, and :attr:`MissionLoop.end` (the
log's ``sat_replay.mission_end`` record) says how the mission ended.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

from sat_replay import stop
from sat_replay.log.fix import GeoFix
from sat_replay.metrics import (
    MetricsAccumulator,
    gospa_summary,
    mean_uncertainty,
    quantile,
    score_h,
)
from sat_replay.mission.estimator import Estimator
from sat_replay.mission.source import Source, StepData
from sat_replay.mission.world import World
from sat_replay.types import (
    DetectionSet,
    Event,
    MavlinkRaw,
    MissionEnd,
    NvpSet,
    Plan,
    ProbabilityGrid,
    SolverStats,
    TrackSet,
    TruthSet,
    UavState,
    WorldSnapshot,
)


class ReplanPolicy(Protocol):
    """When to ask the planner: ``due`` returns the reason, or "" for no replan this step."""

    def due(self, step: int, t_s: float, event_names: Sequence[str]) -> str: ...


@dataclass
class PlannerPolicy:
    """The planner's own rule: every ``replan_period_s``, on the events it names in
    ``replan_on``, and whenever a UAV runs out of plan."""

    period_steps: int
    triggers: frozenset[str]
    last_step: int = 0

    @classmethod
    def of(cls, planner: Any, dt_s: float) -> PlannerPolicy:
        period = float(getattr(planner, "replan_period_s", math.inf))
        steps = round(period / dt_s) if math.isfinite(period) and period > 0 else 0
        return cls(steps, frozenset(getattr(planner, "replan_on", frozenset())))

    def due(self, step: int, t_s: float, event_names: Sequence[str]) -> str:
        reason = next((n for n in event_names if n in self.triggers or n == "plan_exhausted"), "")
        if not reason and self.period_steps and step - self.last_step >= self.period_steps:
            reason = "period"
        if reason:
            self.last_step = step
        return reason


class Sink(Protocol):
    """Where the loop's records go. ``geo_fix`` and ``mavlink_raw`` are called only for a
    source that delivers them (a live link)."""

    def uav_state(self, state: UavState) -> None: ...
    def scan(self, scan: DetectionSet) -> None: ...
    def truth_scan(self, scan: DetectionSet) -> None: ...
    def truth(self, truth: TruthSet) -> None: ...
    def estimates(self, tracks: TrackSet, grid: ProbabilityGrid | None, nvp: NvpSet) -> None: ...
    def plan(self, plan: Plan) -> None: ...
    def event(self, event: Event) -> None: ...
    def geo_fix(self, fix: GeoFix) -> None: ...
    def mavlink_raw(self, raw: MavlinkRaw) -> None: ...


@dataclass
class MissionResult:
    duration_s: float
    replans: int
    fallbacks: int
    planner_wall_s: list[float]
    samples: Any  # polars frame of per-sample metrics
    score_h: float
    mean_position_uncertainty_m2: float
    plans: list[Plan] = field(default_factory=list)
    end: MissionEnd | None = None
    """How the mission ended (None: not told, as by a loop of another making)."""
    tracking: dict[str, float | int] = field(default_factory=dict)
    """Track purity, id switches, time to first detection (:mod:`sat_replay.gospa`)."""

    @property
    def cut_short(self) -> bool:
        return self.end is not None and self.end.cut_short

    def summary(self) -> dict[str, Any]:
        """The headline figures; the planner's wall times are those its plans record (what
        ``compare`` reads back from the log)."""
        walls = [p.stats.wall_s for p in self.plans]
        return {
            "score_H": self.score_h,
            "mean_position_uncertainty_m2": self.mean_position_uncertainty_m2,
            "duration_s": self.duration_s,
            "replans": self.replans,
            "fallbacks": self.fallbacks,
            "planner_wall_s_median": quantile(walls, 0.5),
            "planner_wall_s_p95": quantile(walls, 0.95),
            "cut_short": self.cut_short,
            **gospa_summary(self.samples),
            **self.tracking,
        }


class MissionLoop:
    def __init__(
        self,
        world: World,
        source: Source,
        planner: Any | None,
        sinks: Sequence[Sink],
        planner_name: str,
        planner_version: str,
        oracle: bool = False,
        policy: ReplanPolicy | None = None,
    ) -> None:
        self.world = world
        self.source = source
        self.planner = planner
        self.sinks = list(sinks)
        self.planner_name = planner_name
        self.planner_version = planner_version
        self.oracle = oracle
        self.policy = policy or PlannerPolicy.of(planner, world.dt_s)
        """Without a planner, ``_replan`` is never called."""
        n_objects = len(world.target_ids) + len(world.late_targets)
        self.estimator = Estimator(world, n_objects)
        self.metrics = MetricsAccumulator(
            world.fov_radius_m, world.area, world.sensor_errors.labelled
        )
        self._platform = world.platform
        self._sensor = world.sensor
        self._observer = world.observer_model(self.estimator.n_objects)
        self._plan: Plan | None = None
        self._events: list[Event] = []
        self._walls: list[float] = []
        self._plans: list[Plan] = []
        self._fallbacks = 0
        self.end: MissionEnd | None = None
        """Set by :meth:`run` when the mission ends."""

    # -- sinks ---------------------------------------------------------------------------------
    def _emit(self, event: Event) -> None:
        self._events.append(event)
        for sink in self.sinks:
            sink.event(event)

    def _record_step(self, data: StepData) -> None:
        states = data.uavs if data.telemetry is None else data.telemetry
        for sink in self.sinks:
            for state in states:
                sink.uav_state(state)
            for fix in data.fixes:
                sink.geo_fix(fix)
            for raw in data.link_messages:
                sink.mavlink_raw(raw)
            for scan in data.scans:
                sink.scan(scan)
            for scan in data.truth_scans:
                sink.truth_scan(scan)
        for event in data.source_events:
            self._emit(event)

    def _record_estimates(self, t_s: float, truth: TruthSet | None) -> TrackSet:
        """The estimates, and the truth beside them: the truth is recorded at the estimate times
        (what the score compares), not every step."""
        tracks = self.estimator.tracks(t_s)
        grid = self.estimator.grid(t_s)
        nvp = self.estimator.nvp(t_s, tracks)
        for sink in self.sinks:
            if truth is not None:
                sink.truth(truth)
            sink.estimates(tracks, grid, nvp)
        if truth is not None:
            self.metrics.add(truth, tracks)
        return tracks

    # -- planning ------------------------------------------------------------------------------
    def _snapshot(self, data: StepData) -> WorldSnapshot:
        tracks = self.estimator.tracks(data.t_s)
        return WorldSnapshot(
            t_s=data.t_s,
            uavs=data.uavs,
            tracks=tracks.tracks,
            nvp=self.estimator.nvp(data.t_s, tracks).windows,
            grid=self.estimator.grid(data.t_s),
            area=self.world.area,
            platform=self._platform,
            sensor=self._sensor,
            observer=self._observer,
            events=tuple(self._events),
            truth=data.truth.targets if (self.oracle and data.truth is not None) else None,
            previous_plan=self._plan,
        )

    def _replan(self, data: StepData, reason: str) -> None:
        planner = self.planner
        assert planner is not None  # run() replans only with a planner
        snapshot = self._snapshot(data)
        self._events.clear()
        start = time.perf_counter()
        try:
            plan = planner.plan(snapshot)
        except Exception as exc:  # a failing plug-in does not end the mission (architecture.md)
            plan = self._fallback_plan(data.t_s, f"{type(exc).__name__}: {exc}")
            self._emit(Event(data.t_s, "planner_failed", plan.stats.message, "error"))
        if stop.requested():  # its solvers were stopped early: not the planner's own plan
            plan = self._fallback_plan(data.t_s, f"stopped by {stop.signal_name()} while planning")
        wall = time.perf_counter() - start
        if plan.stats.status == "fallback":
            self._fallbacks += 1
        self._walls.append(wall)
        self._plan = plan
        self._plans.append(plan)
        self.source.actuate(plan)
        for sink in self.sinks:
            sink.plan(plan)
        self._emit(Event(data.t_s, "replan", f"{reason}; status {plan.stats.status}"))

    def _fallback_plan(self, t_s: float, why: str) -> Plan:
        previous = self._plan
        uavs = previous.uavs if previous is not None else ()
        return Plan(
            t_s,
            self.planner_name,
            self.planner_version,
            uavs,
            SolverStats("fallback", message=f"previous plan kept: {why}"),
        )

    # -- the loop ------------------------------------------------------------------------------
    def run(self, on_progress: Callable[[float], None] | None = None) -> MissionResult:
        """Fly the mission to its duration, or until the source ends or a stop is requested."""
        with stop.polling():
            return self._run(on_progress)

    def _run(self, on_progress: Callable[[float], None] | None) -> MissionResult:
        world = self.world
        dt = world.dt_s
        steps = round(world.duration_s / dt) if math.isfinite(world.duration_s) else None
        estimate_every = max(1, round(1.0 / (world.estimate_rate_hz * dt)))
        planning = self.planner is not None

        data = self.source.initial()
        self._record_step(data)
        self._record_estimates(0.0, data.truth)
        if planning:
            self._replan(data, "start")
        t_s = 0.0
        stopped_by = ""
        for k in itertools.count(1):
            if steps is not None and k > steps:
                break
            if stop.requested():
                stopped_by = stop.signal_name()
                break
            step = self.source.step()
            if step is None:
                break
            data = step
            t_s = data.t_s
            for late in data.new_targets:
                if late.known_covariance is not None:
                    self.estimator.add_known_track(
                        late.target_id, late.state, late.known_covariance, t_s
                    )
                self._emit(Event(t_s, "target_added", f"target {late.target_id}"))
            self.estimator.step(t_s, data.uavs, data.scans)
            self._record_step(data)
            for ev in data.events:
                self._emit(
                    Event(
                        t_s, ev.name, f"uav {ev.uav_id} waypoint {ev.index} target {ev.target_id}"
                    )
                )
            if k % estimate_every == 0:
                self._record_estimates(t_s, data.truth)
            reason = self.policy.due(k, t_s, [ev.name for ev in data.events]) if planning else ""
            if reason:
                self._replan(data, reason)
            if on_progress is not None and k % 100 == 0:
                on_progress(t_s)
        self.end = MissionEnd(bool(stopped_by), t_s, world.duration_s, stopped_by)
        if stopped_by:
            self._emit(
                Event(
                    t_s,
                    "mission_cut_short",
                    f"stopped by {stopped_by} at {t_s:g} s of {world.duration_s:g} s",
                    "warning",
                )
            )
        samples = self.metrics.frame()
        return MissionResult(
            duration_s=t_s,
            replans=len(self._plans),
            fallbacks=self._fallbacks,
            planner_wall_s=self._walls,
            samples=samples,
            score_h=score_h(samples),
            mean_position_uncertainty_m2=mean_uncertainty(samples),
            plans=self._plans,
            end=self.end,
            tracking=self.metrics.tracking(),
        )
