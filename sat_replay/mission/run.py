"""Set up and run a simulated mission: scenario + parameters + seed + planner -> log and result."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from pathlib import Path

from sat_replay.errors import ParameterError, PlannerError
from sat_replay.mission.loop import MissionLoop, MissionResult, Sink
from sat_replay.mission.recorder_process import open_recorder
from sat_replay.mission.world import World, rng_stream
from sat_replay.planning import registry
from sat_replay.provenance import software_versions
from sat_replay.scenarios import get_scenario
from sat_replay.sim.simulator import SimulatedSource
from sat_replay.types import MissionConfig, ParamValue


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
        if duration_s <= 0:
            raise ParameterError(f"--duration must be positive, got {duration_s}")
        params["duration_s"] = float(duration_s)
    world = spec.build(params, rng_stream(seed, "world"))
    config = MissionConfig(
        scenario=scenario,
        seed=seed,
        duration_s=world.duration_s,
        planner="",
        planner_version="",
        origin=world.origin,
        params=params,
        software=software_versions(),
        source=source,
        provenance=dict(provenance or {}),
    )
    return prepare_planner(
        config, world, planner_ref or spec.default_planner, planner_params, source, provenance
    )


def prepare_planner(
    config: MissionConfig,
    world: World,
    planner_ref: str,
    planner_params: Mapping[str, str | ParamValue] | None,
    source: str,
    provenance: Mapping[str, str] | None,
) -> PreparedMission:
    """The planner ``planner_ref`` for ``world``: the scenario's suggestions for the keys the
    planner takes, the user's parameters over them; ``config`` updated to name it."""
    try:
        info, factory = registry.get(planner_ref)
    except registry.UnknownPlannerError as exc:
        raise PlannerError(str(exc)) from None
    known = getattr(factory, "defaults", {})
    pparams = {k: v for k, v in world.planner_params.items() if k in known}
    pparams.update(_parse_planner_params(planner_params or {}))
    try:
        planner = factory(pparams, rng_stream(config.seed, "planner"))
    except ValueError as exc:
        raise ParameterError(str(exc)) from None
    config = replace(
        config,
        planner=info.name,
        planner_version=info.version,
        planner_params=pparams,
        software=software_versions(),
        source=source,
        provenance=dict(provenance or {}),
    )
    return PreparedMission(config, world, planner, info.oracle)


def _parse_planner_params(raw: Mapping[str, str | ParamValue]) -> dict[str, ParamValue]:
    """Command-line strings to numbers or booleans where they read as such."""
    out: dict[str, ParamValue] = {}
    for key, value in raw.items():
        if not isinstance(value, str):
            out[key] = value
            continue
        low = value.lower()
        if low in ("true", "false"):
            out[key] = low == "true"
            continue
        try:
            out[key] = int(value)
        except ValueError:
            try:
                out[key] = float(value)
            except ValueError:
                out[key] = value
    return out


def run_prepared(
    mission: PreparedMission,
    out_path: Path | None,
    on_progress: Callable[[float], None] | None = None,
    extra_sinks: tuple[Sink, ...] = (),
) -> MissionResult:
    """Fly ``mission`` in simulation, recording to ``out_path`` when given."""
    config, world = mission.config, mission.world
    source = SimulatedSource(world, config.seed)
    sinks: list[Sink] = list(extra_sinks)
    recorder = open_recorder(out_path, config) if out_path is not None else None
    if recorder is not None:
        sinks.append(recorder)
    try:
        loop = MissionLoop(
            world,
            source,
            mission.planner,
            sinks,
            config.planner,
            config.planner_version,
            oracle=mission.oracle,
        )
        return loop.run(on_progress)
    finally:
        if recorder is not None:
            recorder.close()
