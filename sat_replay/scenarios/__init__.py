"""The thesis's scenarios, by name.

The index, :data:`MODULES`, is light: naming the scenarios (a help text) imports none of them.
:func:`get_scenario` imports the one it is asked for; ``SCENARIOS`` (name -> Scenario) imports
them all, on first use.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from sat_replay.errors import ScenarioError

if TYPE_CHECKING:
    from sat_replay.mission.world import World
    from sat_replay.scenarios.base import Scenario

    SCENARIOS: dict[str, Scenario[Any]]

MODULES: dict[str, str] = {
    "sat": "sat",
    "boat": "boat",
    "ny-alesund": "ny_alesund",
    "tracking-ocp": "tracking_ocp",
}
"""Each scenario's name and the module of this package that defines it as ``SCENARIO``."""

NAMES: tuple[str, ...] = tuple(sorted(MODULES))


def get_scenario(name: str) -> Scenario[Any]:
    module = MODULES.get(name)
    if module is None:
        raise ScenarioError(f"unknown scenario {name!r} (known: {', '.join(NAMES)})")
    scenario: Scenario[Any] = importlib.import_module(f"{__name__}.{module}").SCENARIO
    return scenario


def __getattr__(name: str) -> Any:
    if name == "SCENARIOS":
        found = {n: get_scenario(n) for n in MODULES}
        globals()["SCENARIOS"] = found  # built once: later reads find it directly
        return found
    if name == "Scenario":
        from sat_replay.scenarios.base import Scenario

        return Scenario
    if name == "World":
        from sat_replay.mission.world import World

        return World
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["MODULES", "NAMES", "SCENARIOS", "Scenario", "World", "get_scenario"]
