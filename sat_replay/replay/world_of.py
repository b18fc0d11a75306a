"""Rebuild a mission's world from its recorded configuration (scenario, parameters, seed)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from sat_replay.errors import ScenarioError
from sat_replay.mission.world import UavStart, World, rng_stream
from sat_replay.replay.flight_world import FlightExtent, imported_world
from sat_replay.scenarios import SCENARIOS
from sat_replay.types import MissionConfig, UavState


def world_of(config: MissionConfig, flight: Sequence[UavState] = ()) -> World:
    """The world the mission flew in: the scenario's builder on the recorded parameters and the
    recorded seed's world stream; for an imported flight, built from its parameters and the
    recorded ``flight``; for a live recording, from its parameters."""
    if config.source.startswith("live:"):
        from sat_replay.live.world import live_world

        return live_world(config)
    if config.source.startswith("import:") or config.scenario == "import":
        if not flight:
            raise ScenarioError("an imported flight's world needs its recorded UAV states")
        return imported_world(config, flight_extent(flight))
    spec = SCENARIOS.get(config.scenario)
    if spec is None:
        raise ScenarioError(
            f"the log's scenario {config.scenario!r} is not one this version knows "
            f"({', '.join(sorted(SCENARIOS))})"
        )
    return spec.build(spec.resolve(dict(config.params)), rng_stream(config.seed, "world"))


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
