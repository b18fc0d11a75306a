"""Scenarios: the thesis's simulation set-ups as named, typed parameter sets that build a world.

A scenario's parameters are a :class:`~sat_replay.params.Params` dataclass (default, unit,
range and doc per field); ``--set key=value`` overrides are parsed and checked by it, and unknown
keys or bad values are :class:`~sat_replay.errors.ParameterError`s naming the key.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Generic, TypeVar

import numpy as np

from sat_replay.errors import ParameterError
from sat_replay.mission.world import World
from sat_replay.params import Params
from sat_replay.types import ParamValue

P = TypeVar("P", bound=Params)


@dataclass(frozen=True)
class Scenario(Generic[P]):
    name: str
    description: str
    params_type: type[P]
    build: Callable[[P, np.random.Generator], World]
    default_planner: str

    def resolve(self, overrides: Mapping[str, str | ParamValue]) -> P:
        """The defaults with ``overrides`` (command-line strings or recorded values) applied
        and checked."""
        return self.params_type.parse(overrides)


def parse_assignments(items: list[str]) -> dict[str, str]:
    """``["k=v", ...]`` from the command line -> {k: v}; a malformed item is an error."""
    out: dict[str, str] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ParameterError(f"--set expects key=value, got {item!r}")
        out[key.strip()] = value.strip()
    return out
