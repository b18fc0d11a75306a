"""Open-loop and closed-loop replay of a recorded mission with another planner.

Open loop: the recorded telemetry and detections go through fresh observers on a virtual clock;
at every recorded replanning time (or by the candidate planner's own rule) the candidate gets
the snapshot it would have had then; its plan is recorded beside the recorded plan, with how far
the two depart and whether the recorded flight still follows the candidate's plan.

Closed loop: the recorded configuration (scenario, parameters, seed) is simulated again with the
candidate in the loop. The world's random streams are seeded apart from the planner's, so the
targets and the noise draws are those of the recorded mission.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from sat_replay.errors import ParameterError, PlannerError, SatReplayError
from sat_replay.log import topics
from sat_replay.log.reader import MissionReader
from sat_replay.mission.loop import MissionLoop, MissionResult, PlannerPolicy
from sat_replay.mission.recorder import McapSink
from sat_replay.mission.run import prepare, prepare_planner, run_prepared
from sat_replay.outputs import partial_path
from sat_replay.provenance import file_sha256, software_versions
from sat_replay.replay.contents import ContentFilter
from sat_replay.replay.divergence import PlanDivergence, compare_plans, departs
from sat_replay.replay.log_source import LogSource, RecordedMission
from sat_replay.replay.world_of import log_bounds, log_world
from sat_replay.types import Event, MissionConfig, ParamValue, Plan

MODES = ("open", "closed")


class ReplayError(SatReplayError):
    pass


@dataclass
class RecordedTimesPolicy:
    """Replan exactly when the recorded planner did."""

    steps: frozenset[int]

    def due(self, step: int, t_s: float, event_names: Sequence[str]) -> str:
        return "recorded" if step in self.steps else ""


@dataclass
class ReplayResult:
    mode: str
    config: MissionConfig
    mission: MissionResult
    divergences: list[tuple[float, PlanDivergence]] = field(default_factory=list)
    diverged_at_s: float | None = None
    notes: list[str] = field(default_factory=list)

    def summary(self) -> dict[str, Any]:
        out: dict[str, Any] = {"mode": self.mode, **self.mission.summary()}
        has_truth = not math.isnan(self.mission.score_h)
        out["score_H"] = self.mission.score_h if has_truth else None
        out["diverged_at_s"] = self.diverged_at_s
        out["planner"] = self.config.planner
        out["planner_version"] = self.config.planner_version
        out["notes"] = self.notes
        return out


class ReplaySink(McapSink):
    """Writes the replayed mission, and beside each candidate plan the recorded plan in force
    at that time (on ``/replay/recorded_plan``) and the divergence terms."""

    def __init__(
        self,
        path: Path,
        config: MissionConfig,
        recorded: RecordedMission,
        horizon_s: float,
        threshold_m: float,
        publish_to: Path | None = None,
    ) -> None:
        super().__init__(path, config, publish_to=publish_to)
        self.recorded_plans = recorded.plans
        self._plan_times = [p.t_s for p in recorded.plans]
        self._flown = _flown_by_uav(recorded)
        self.horizon_s = horizon_s
        self.threshold_m = threshold_m
        self.divergences: list[tuple[float, PlanDivergence]] = []
        self.diverged_at_s: float | None = None
        self._uavs_at: dict[int, Any] = {}

    def uav_state(self, state: Any) -> None:
        self._uavs_at[state.uav_id] = state
        super().uav_state(state)

    def plan(self, plan: Plan) -> None:
        i = bisect.bisect_right(self._plan_times, plan.t_s + 1e-9) - 1
        reference = self.recorded_plans[i] if i >= 0 else None
        if reference is not None and reference.t_s > plan.t_s - 1e-9:
            self.writer.write(topics.RECORDED_PLAN, reference.t_s, reference)
        terms = list(plan.terms)
        for uav_plan in plan.uavs:
            uav = self._uavs_at.get(uav_plan.uav_id)
            if uav is None:
                continue
            ref = reference.for_uav(uav_plan.uav_id) if reference is not None else None
            flown = self._flown.get(uav_plan.uav_id, np.zeros((0, 3)))
            start = np.searchsorted(flown[:, 0], plan.t_s - 1e-9) if len(flown) else 0
            div = compare_plans(uav_plan, ref, uav, flown[start:], self.horizon_s)
            self.divergences.append((plan.t_s, div))
            terms += _terms(div)
            if self.diverged_at_s is None and departs(div, ref is not None, self.threshold_m):
                self.diverged_at_s = plan.t_s
                self.event(
                    Event(
                        plan.t_s,
                        "diverged",
                        f"uav {div.uav_id}: this plan leaves the flown one (mean "
                        f"{div.path_distance_m:.0f} m over {self.horizon_s:.0f} s); later plans "
                        "are conditioned on a flight this planner would not have made",
                        "warning",
                    )
                )
        super().plan(replace(plan, terms=tuple(terms)))


def _terms(div: PlanDivergence) -> list[tuple[str, float]]:
    u = div.uav_id
    return [
        (f"uav{u}.first_waypoint_m", div.first_waypoint_m),
        (f"uav{u}.order_agreement", div.order_agreement),
        (f"uav{u}.path_distance_m", div.path_distance_m),
        (f"uav{u}.flight_deviation_m", div.flight_deviation_m),
    ]


def _flown_by_uav(recorded: RecordedMission) -> dict[int, np.ndarray]:
    rows: dict[int, list[tuple[float, float, float]]] = {}
    for s in recorded.uav_states:
        rows.setdefault(s.uav_id, []).append((s.t_s, s.x_m, s.y_m))
    return {k: np.array(v) for k, v in rows.items()}


def _provenance(in_path: Path, config: MissionConfig) -> dict[str, str]:
    return {
        "input_log": in_path.name,
        "input_sha256": file_sha256(in_path),
        "input_planner": config.planner,
        "input_planner_version": config.planner_version,
    }


def replay(
    in_path: Path,
    planner_ref: str,
    out_path: Path,
    mode: str | None = None,
    planner_params: Mapping[str, str | ParamValue] | None = None,
    replan: str = "auto",
    horizon_s: float = 100.0,
    on_progress: Callable[[float], None] | None = None,
    on_start: Callable[[float], None] | None = None,
) -> ReplayResult:
    """Replay ``in_path`` with ``planner_ref`` and write the new mission to ``out_path``.

    ``mode``: "open" or "closed"; by default closed for a simulated log (it has the truth and the
    seeds) and open otherwise. ``replan`` (open loop): "recorded" (at the recorded planner's
    times), "planner" (the candidate's own period and events), or "auto": recorded when the log
    has plans (a real flight imported from an autopilot has none), else planner.
    ``on_start`` gets the replay's mission length (s) once the log is read and checked,
    ``on_progress`` the mission time every 100 steps.
    """
    if out_path.resolve() == in_path.resolve():
        raise ReplayError(f"{out_path}: the output must not overwrite the input log")
    _check_options(mode, replan, horizon_s)
    with MissionReader(in_path) as reader:
        config = reader.config
        contents = ContentFilter(log_bounds(in_path, config))
        recorded = RecordedMission.read(reader, contents)
    log = _Input(in_path, config, recorded)
    if not recorded.complete:
        log.notes.append(
            f"{in_path.name} is incomplete; replayed up to its last complete message at "
            f"{recorded.end_s:.1f} s"
        )
    if contents.skipped:
        note = f"{in_path.name}: {contents.note()}"
        log.notes.append(note)
        log.events.append(Event(0.0, "input_skipped", note, "warning"))
    chosen = mode or ("closed" if config.source == "simulation" and recorded.truth else "open")
    if on_start is not None:
        on_start(config.duration_s if chosen == "closed" and recorded.complete else recorded.end_s)
    if chosen == "closed":
        return _closed(log, planner_ref, out_path, planner_params, on_progress)
    if replan == "auto":
        replan = "recorded" if recorded.plans else "planner"
    return _open(log, planner_ref, out_path, planner_params, replan, horizon_s, on_progress)


@dataclass
class _Input:
    """The recorded mission, and what the replay says about it: notes for the user, events
    for the output log (written at its start)."""

    path: Path
    config: MissionConfig
    recorded: RecordedMission
    notes: list[str] = field(default_factory=list)
    events: list[Event] = field(default_factory=list)


def _check_options(mode: str | None, replan: str, horizon_s: float) -> None:
    if mode is not None and mode not in MODES:
        raise ParameterError(f"--mode must be open or closed, got {mode!r}")
    if replan not in ("auto", "recorded", "planner"):
        raise ParameterError(f"--replan must be auto, recorded or planner, got {replan!r}")
    if not (math.isfinite(horizon_s) and horizon_s > 0):
        raise ParameterError(f"--horizon must be a positive number of seconds, got {horizon_s}")


def _closed(
    log: _Input,
    planner_ref: str,
    out_path: Path,
    planner_params: Mapping[str, str | ParamValue] | None,
    on_progress: Callable[[float], None] | None,
) -> ReplayResult:
    config, recorded = log.config, log.recorded
    if config.source not in ("simulation", "replay-closed") or not recorded.truth:
        raise ReplayError(
            f"{log.path}: closed-loop replay needs a simulated log (truth and seeds); "
            f"this one is {config.source!r}; use --mode open"
        )
    duration = config.duration_s if recorded.complete else recorded.end_s
    log_world(log.path, replace(config, duration_s=duration))  # the shortened run, checked
    mission = prepare(
        config.scenario,
        planner_ref,
        config.seed,
        dict(config.params),
        planner_params,
        duration,
        source="replay-closed",
        provenance=_provenance(log.path, config),
    )
    result = run_prepared(mission, out_path, on_progress, events=tuple(log.events))
    return ReplayResult("closed", mission.config, result, notes=log.notes)


def _open(
    log: _Input,
    planner_ref: str,
    out_path: Path,
    planner_params: Mapping[str, str | ParamValue] | None,
    replan: str,
    horizon_s: float,
    on_progress: Callable[[float], None] | None,
) -> ReplayResult:
    config, recorded = log.config, log.recorded
    world = replace(log_world(log.path, config, recorded.uav_states), duration_s=recorded.end_s)
    mission = prepare_planner(
        config, world, planner_ref, planner_params, "replay-open", _provenance(log.path, config)
    )
    if mission.oracle and not recorded.truth:
        raise PlannerError(
            f"planner {mission.config.planner!r} needs the truth, which {log.path} lacks"
        )
    out_config = replace(mission.config, duration_s=recorded.end_s, software=software_versions())
    source = LogSource(world, recorded)
    if replan == "recorded":
        policy: Any = RecordedTimesPolicy(
            frozenset(round(p.t_s / world.dt_s) for p in recorded.plans if p.t_s > 0)
        )
    else:
        policy = PlannerPolicy.of(mission.planner, world.dt_s)
    # written to NAME.partial and renamed when finished (sat_replay.outputs), as a simulation
    sink = ReplaySink(
        partial_path(out_path),
        out_config,
        recorded,
        horizon_s,
        world.fov_radius_m,
        publish_to=out_path,
    )
    try:
        for event in log.events:
            sink.event(event)
        loop = MissionLoop(
            world,
            source,
            mission.planner,
            [sink],
            out_config.planner,
            out_config.planner_version,
            oracle=mission.oracle,
            policy=policy,
        )
        result = loop.run(on_progress)
        sink.close(loop.end)
    finally:
        sink.discard()  # after close: nothing; after a failure: the partial log removed
    return ReplayResult(
        "open", out_config, result, sink.divergences, sink.diverged_at_s, notes=log.notes
    )


__all__ = ["MODES", "ReplayError", "ReplayResult", "replay"]
