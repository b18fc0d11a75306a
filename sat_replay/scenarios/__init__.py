"""The thesis's scenarios, by name."""

from __future__ import annotations

from sat_replay.errors import ScenarioError
from sat_replay.mission.world import World
from sat_replay.scenarios import boat, ny_alesund, sat, tracking_ocp
from sat_replay.scenarios.base import Scenario

SCENARIOS: dict[str, Scenario] = {
    s.name: s for s in (sat.SCENARIO, boat.SCENARIO, ny_alesund.SCENARIO, tracking_ocp.SCENARIO)
}


def get_scenario(name: str) -> Scenario:
    try:
        return SCENARIOS[name]
    except KeyError:
        raise ScenarioError(
            f"unknown scenario {name!r} (known: {', '.join(sorted(SCENARIOS))})"
        ) from None


__all__ = ["SCENARIOS", "Scenario", "World", "get_scenario"]
