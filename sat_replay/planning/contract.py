"""The planner plug-in contract.

A planner turns a :class:`~sat_replay.types.WorldSnapshot` into a :class:`~sat_replay.types.Plan`.
Planners are found through the ``sat_replay.planners`` entry-point group (see
:mod:`sat_replay.planning.registry`); an entry point is named after its planner and names an
object that satisfies :class:`PlannerFactory`; what the factory builds satisfies
:class:`Planner`.

Listing the planners (``sat-replay planners``) loads every entry point, and running a mission
loads the one it flies, so a factory's module should import no solver: :class:`LazyFactory`
declares a planner (name, version, description, oracle, ``Params``) and imports the planner's
class, named as ``"package.module:Class"``, only when it is called. A planner class whose
constructor takes ``(params, rng)`` and that carries the same five attributes is a factory too
and may be named directly; it works the same, only every listing then imports its module.

The loop asks for a new plan when ``replan_period_s`` has passed since the last one, when an
event named in ``replan_on`` happened (e.g. ``waypoint_reached``, ``loiter_started``), or when a
UAV has run out of plan. A planner never sees the truth unless it declares ``oracle = True``.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar, Protocol, runtime_checkable

from sat_replay.errors import ParameterError
from sat_replay.params import Params as ParamsBase

if TYPE_CHECKING:
    import numpy as np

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

    @property
    def name(self) -> str: ...
    @property
    def version(self) -> str: ...
    @property
    def description(self) -> str: ...
    @property
    def oracle(self) -> bool: ...
    @property
    def Params(self) -> type[ParamsBase]: ...

    def __call__(self, params: Any, rng: np.random.Generator) -> Planner: ...


@dataclass(frozen=True)
class LazyFactory:
    """A :class:`PlannerFactory` that imports its planner only when called.

    ``planner`` is the planner's class as ``"package.module:Class"``, constructed with
    ``(params, rng)``; the class takes its name, version, description and oracle from here
    (``name = FACTORY.name``), so they are written once. The factory's own module imports only
    ``Params``: listing planners and their parameters loads no solver.
    """

    name: str
    version: str
    description: str
    Params: type[ParamsBase]
    planner: str
    oracle: bool = False

    def __call__(self, params: Any, rng: np.random.Generator) -> Planner:
        module, _, attr = self.planner.partition(":")
        planner_class = getattr(importlib.import_module(module), attr)
        planner: Planner = planner_class(params, rng)
        return planner
