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

from dataclasses import dataclass
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np

from sat_replay.errors import ParameterError
from sat_replay.params import Params as ParamsBase
from sat_replay.types import Plan, WorldSnapshot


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


class PlannerParameterError(ParameterError):
    """A planner parameter is unknown or has a bad value."""


@dataclass(frozen=True)
class PlannerParams(ParamsBase):
    """Base of a planner's parameters: its errors are :class:`PlannerParameterError`."""

    owner: ClassVar[str] = "planner"
    error: ClassVar[type[ParameterError]] = PlannerParameterError


class PlannerFactory(Protocol):
    """What an entry point names: called with the planner's parameters (an instance of its
    ``Params``, checked) and its own seeded generator (kept apart from the world's random
    streams). ``Params`` lists every parameter the planner takes; a scenario's suggestions
    (e.g. Table 3.2's 5 s replanning period) are applied to the keys found there, and the
    user's ``--planner-param`` over them. A bad parameter raises
    :class:`PlannerParameterError`; any other exception is the planner's bug."""

    name: ClassVar[str]
    version: ClassVar[str]
    description: ClassVar[str]
    oracle: ClassVar[bool]
    Params: ClassVar[type[ParamsBase]]

    def __call__(self, params: Any, rng: np.random.Generator) -> Planner: ...
