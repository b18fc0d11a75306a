"""Rebuild a mission's world from its recorded configuration (scenario, parameters, seed), and
the bounds its messages must keep; both check the configuration first."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np

from sat_replay.errors import ParameterError, ScenarioError
from sat_replay.log.config_json import check_config_fields
from sat_replay.log.errors import LogContentError
from sat_replay.mission.world import UavStart, World, WorldError, rng_stream
from sat_replay.replay.contents import Bounds
from sat_replay.replay.flight_world import (
    MAX_TARGETS,
    FlightExtent,
    flight_params,
    imported_world,
)
from sat_replay.scenarios import SCENARIOS, fields
from sat_replay.types import MissionConfig, UavState


def is_imported(config: MissionConfig) -> bool:
    return config.source.startswith("import:") or config.scenario == "import"


def is_live(config: MissionConfig) -> bool:
    return config.source.startswith("live:")


def world_of(config: MissionConfig, flight: Sequence[UavState] = ()) -> World:
    """The world the mission flew in: the scenario's builder on the recorded parameters and the
    recorded seed's world stream; for an imported flight, built from its parameters and the
    recorded ``flight``; for a live recording, from its parameters."""
    if is_live(config):
        from sat_replay.live.world import live_world

        return live_world(config)
    if is_imported(config):
        if not flight:
            raise ScenarioError("an imported flight's world needs UAV states, and none was read")
        return imported_world(config, flight_extent(flight))
    spec = SCENARIOS.get(config.scenario)
    if spec is None:
        raise ScenarioError(
            f"the log's scenario {config.scenario!r} is not one this version knows "
            f"({', '.join(sorted(SCENARIOS))})"
        )
    return spec.build(spec.resolve(dict(config.params)), rng_stream(config.seed, "world"))


def log_world(path: Path, config: MissionConfig, flight: Sequence[UavState] = ()) -> World:
    """:func:`world_of` the log at ``path``, its configuration checked as strictly as the
    command line's: its own fields (seed, duration, origin), then the scenario's parameters
    with the configured duration (an imported flight's parameters) through their ``Params``,
    then the world. A value out of its range raises LogContentError naming the file and the
    field."""
    check_config_fields(config, path)
    spec = SCENARIOS.get(config.scenario)
    if not is_imported(config) and spec is not None and spec.params_type.spec("duration_s"):
        config = replace(config, params={**config.params, "duration_s": config.duration_s})
    try:
        return world_of(config, flight)
    except ParameterError as exc:
        raise LogContentError(path, f"mission configuration: {exc}") from None
    except (ScenarioError, WorldError) as exc:
        raise LogContentError(path, str(exc)) from None


def log_bounds(path: Path, config: MissionConfig) -> Bounds:
    """Where and when the messages of the log at ``path`` may lie, from its configuration
    alone (checked as :func:`log_world` does): an imported flight's area is its flight's, so
    its bounds are around the origin."""
    if is_live(config):  # real vehicles, by system id; recorded until stopped when +inf
        log_world(path, config)
        end_s = (
            config.duration_s
            if config.duration_s <= fields.MAX_DURATION_S
            else fields.MAX_DURATION_S
        )
        return Bounds.of_flight(end_s, MAX_TARGETS)
    if not is_imported(config):
        return Bounds.of_world(log_world(path, config), config.duration_s)
    check_config_fields(config, path)
    try:
        params, _ = flight_params(config)
    except ParameterError as exc:
        raise LogContentError(path, f"mission configuration: {exc}") from None
    # virtual targets are counted; a real flight's own detections may name any (bounded) set
    return Bounds.of_flight(config.duration_s, params.targets_count or MAX_TARGETS)


def view_bounds(path: Path, config: MissionConfig) -> tuple[Bounds, str]:
    """:func:`log_bounds` for a tool that only shows the log (``view``): a configuration out of
    its ranges is no reason not to show the messages, which are then checked against the
    bounds of any flight around the origin; the second item says why ("" when the
    configuration is valid)."""
    try:
        return log_bounds(path, config), ""
    except LogContentError as exc:
        end_s = config.duration_s
        if not 0 <= end_s <= fields.MAX_DURATION_S:  # also NaN
            end_s = fields.MAX_DURATION_S
        note = f"{exc.detail}; its messages are checked against the bounds of any flight"
        return Bounds.of_flight(end_s, MAX_TARGETS), note


def flight_extent(flight: Sequence[UavState]) -> FlightExtent:
    xy = np.array([(s.x_m, s.y_m) for s in flight])
    first = flight[0]
    return FlightExtent(
        float(xy[:, 0].min()),
        float(xy[:, 1].min()),
        float(xy[:, 0].max()),
        float(xy[:, 1].max()),
        float(np.median([s.speed_mps for s in flight])),
        UavStart(first.x_m, first.y_m, first.heading_rad),
    )
