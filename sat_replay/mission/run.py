"""Set up and run a simulated mission: scenario + parameters + seed + planner -> log and result."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TypeVar

from sat_replay.errors import PlannerError
from sat_replay.mission.loop import MissionLoop, MissionResult, Sink
from sat_replay.mission.recorder_process import open_recorder
from sat_replay.mission.world import World, rng_stream
from sat_replay.outputs import check_output, partial_path
from sat_replay.params import Params
from sat_replay.planning import registry
from sat_replay.provenance import software_versions
from sat_replay.scenarios import get_scenario
from sat_replay.sim.simulator import SimulatedSource
from sat_replay.types import Event, MissionConfig, ParamValue


@dataclass(frozen=True)
class PreparedMission:
    config: MissionConfig
    world: World
    planner: object
    oracle: bool


def prepare(
    scenario: str,
    planner_ref: str | None,
    seed: int,
    overrides: Mapping[str, str | ParamValue],
    planner_params: Mapping[str, str | ParamValue] | None = None,
    duration_s: float | None = None,
    source: str = "simulation",
    provenance: Mapping[str, str] | None = None,
) -> PreparedMission:
    """Resolve the scenario's parameters, build its world from ``seed`` and the planner."""
    spec = get_scenario(scenario)
    params = spec.resolve(overrides)
    if duration_s is not None:
        params = spec.params_type.parse({"duration_s": duration_s}, base=params)
    world = spec.build(params, rng_stream(seed, "world"))
    config = MissionConfig(
        scenario=scenario,
        seed=seed,
        duration_s=world.duration_s,
        planner="",
        planner_version="",
        origin=world.origin,
        params=params.as_dict(),
        software=software_versions(),
        source=source,
        provenance=dict(provenance or {}),
    )
    return prepare_planner(
        config, world, planner_ref or spec.default_planner, planner_params, source, provenance
    )


P = TypeVar("P", bound=Params)


def resolve_planner_params(
    params_type: type[P],
    suggested: Mapping[str, ParamValue],
    given: Mapping[str, str | ParamValue],
) -> P:
    """A planner's parameters: the scenario's ``suggested`` values for the keys the planner
    has, ``given`` (the user's) over them."""
    ours = {k: v for k, v in suggested.items() if params_type.spec(k) is not None}
    return params_type.parse(given, base=params_type.parse(ours))


def prepare_planner(
    config: MissionConfig,
    world: World,
    planner_ref: str,
    planner_params: Mapping[str, str | ParamValue] | None,
    source: str,
    provenance: Mapping[str, str] | None,
) -> PreparedMission:
    """The planner ``planner_ref`` for ``world``: the scenario's suggestions for the keys the
    planner's ``Params`` has, the user's parameters over them; ``config`` updated to name it
    and to record every resolved parameter. A bad parameter is a
    :class:`~sat_replay.errors.ParameterError`; anything else the factory raises is its bug."""
    try:
        info, factory = registry.get(planner_ref)
    except registry.UnknownPlannerError as exc:
        raise PlannerError(str(exc)) from None
    params_type = getattr(factory, "Params", None)
    if not (isinstance(params_type, type) and issubclass(params_type, Params)):
        raise PlannerError(f"planner {info.name!r} does not declare its parameters (Params)")
    params = resolve_planner_params(params_type, world.planner_params, planner_params or {})
    planner = factory(params, rng_stream(config.seed, "planner"))
    config = replace(
        config,
        planner=info.name,
        planner_version=info.version,
        planner_params=params.as_dict(),
        software=software_versions(),
        source=source,
        provenance=dict(provenance or {}),
    )
    return PreparedMission(config, world, planner, info.oracle)


def run_prepared(
    mission: PreparedMission,
    out_path: Path | None,
    on_progress: Callable[[float], None] | None = None,
    extra_sinks: tuple[Sink, ...] = (),
    events: tuple[Event, ...] = (),
) -> MissionResult:
    """Fly ``mission`` in simulation, recording to ``out_path`` when given; ``events`` go to
    the sinks first (what a replay says about its input), not to the planner.

    The log is written to ``NAME.partial`` and renamed to ``out_path`` when finished
    (:mod:`sat_replay.outputs`), also when a stop request cut the mission short (the log says
    so); a run that fails removes it and leaves an existing ``out_path`` as it was."""
    config, world = mission.config, mission.world
    source = SimulatedSource(world, config.seed)
    sinks: list[Sink] = list(extra_sinks)
    recorder = None
    if out_path is not None:
        check_output(out_path, what="mission log")
        recorder = open_recorder(partial_path(out_path), config, publish_to=out_path)
        sinks.append(recorder)
    try:
        for sink in sinks:
            for event in events:
                sink.event(event)
        loop = MissionLoop(
            world,
            source,
            mission.planner,
            sinks,
            config.planner,
            config.planner_version,
            oracle=mission.oracle,
        )
        result = loop.run(on_progress)
        if recorder is not None:
            recorder.close(loop.end)
            recorder = None
        return result
    finally:
        if recorder is not None:
            recorder.discard()
