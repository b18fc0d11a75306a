"""The planner plug-in contract.

A planner turns a :class:`~sat_replay.types.WorldSnapshot` into a :class:`~sat_replay.types.Plan`.
Planners are found through the ``sat_replay.planners`` entry-point group (see
:mod:`sat_replay.planning.registry`); the entry point names a class that satisfies
:class:`PlannerFactory`, and what it builds satisfies :class:`Planner`.

The loop asks for a new plan when ``replan_period_s`` has passed since the last one, when an
event named in ``replan_on`` happened (e.g. ``waypoint_reached``, ``loiter_started``), or when a
UAV has run out of plan. A planner never sees the truth unless it declares ``oracle = True``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import ClassVar, Protocol, runtime_checkable

import numpy as np

from sat_replay.errors import ParameterError
from sat_replay.types import ParamValue, Plan, WorldSnapshot


@runtime_checkable
class Planner(Protocol):
    name: ClassVar[str]
    version: ClassVar[str]
    description: ClassVar[str]
    oracle: ClassVar[bool]
    replan_period_s: float
    replan_on: frozenset[str]

    def plan(self, snapshot: WorldSnapshot) -> Plan:
        """Return a plan for every UAV in ``snapshot``; must not raise for a feasible world
        (fall back and say so in ``Plan.stats`` instead)."""
        ...


class PlannerFactory(Protocol):
    """What an entry point names: called with the planner's parameters and its own seeded
    generator (kept apart from the world's random streams). ``defaults`` lists every parameter
    the planner takes; a scenario's suggestions (e.g. Table 3.2's 5 s replanning period) are
    applied to the keys found there, and the user's ``--planner-param`` over them. A bad
    parameter raises :class:`PlannerParameterError`; any other exception is the planner's bug."""

    name: ClassVar[str]
    version: ClassVar[str]
    description: ClassVar[str]
    oracle: ClassVar[bool]
    defaults: ClassVar[Mapping[str, ParamValue]]

    def __call__(self, params: Mapping[str, ParamValue], rng: np.random.Generator) -> Planner: ...


class PlannerParameterError(ParameterError):
    """A planner parameter is unknown or has a bad value."""


def take_params(
    name: str, given: Mapping[str, ParamValue], defaults: Mapping[str, ParamValue]
) -> dict[str, ParamValue]:
    """Merge ``given`` over ``defaults``, refusing unknown keys and values of the wrong type."""
    unknown = sorted(set(given) - set(defaults))
    if unknown:
        raise PlannerParameterError(
            f"planner {name!r} has no parameter {unknown[0]!r} "
            f"(known: {', '.join(sorted(defaults))})"
        )
    merged = dict(defaults)
    for key, value in given.items():
        default = defaults[key]
        if isinstance(default, bool) and not isinstance(value, bool):
            raise PlannerParameterError(
                f"planner {name!r}: {key} must be true or false, got {value!r}"
            )
        if isinstance(default, (int, float)) and not isinstance(default, bool):
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise PlannerParameterError(
                    f"planner {name!r}: {key} must be a number, got {value!r}"
                )
            value = type(default)(value) if isinstance(default, float) else value
        merged[key] = value
    return merged
