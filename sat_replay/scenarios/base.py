"""Scenarios: the thesis's simulation set-ups as named parameter sets that build a world.

A scenario has typed defaults; ``--set key=value`` overrides are parsed to the default's type,
and unknown keys or bad values are :class:`~sat_replay.errors.ParameterError`s naming the key.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from sat_replay.errors import ParameterError
from sat_replay.mission.world import World
from sat_replay.types import ParamValue


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    defaults: Mapping[str, ParamValue]
    build: Callable[[Mapping[str, ParamValue], np.random.Generator], World]
    default_planner: str

    def resolve(self, overrides: Mapping[str, str | ParamValue]) -> dict[str, ParamValue]:
        """Defaults with ``overrides`` applied, each parsed to its default's type."""
        params = dict(self.defaults)
        for key, raw in overrides.items():
            if key not in self.defaults:
                known = ", ".join(sorted(self.defaults))
                raise ParameterError(
                    f"scenario {self.name!r} has no parameter {key!r} (known: {known})"
                )
            params[key] = parse_value(key, raw, self.defaults[key])
        return params


def parse_value(key: str, raw: str | ParamValue, default: ParamValue) -> ParamValue:
    """Parse ``raw`` to the type of ``default``; a bad value names the key."""
    try:
        if isinstance(default, bool):
            if isinstance(raw, bool):
                return raw
            text = str(raw).strip().lower()
            if text in ("1", "true", "yes", "on"):
                return True
            if text in ("0", "false", "no", "off"):
                return False
            raise ValueError(raw)
        if isinstance(default, int):
            value_i = int(str(raw), 10) if isinstance(raw, str) else int(raw)
            if isinstance(raw, float) and raw != value_i:
                raise ValueError(raw)
            return value_i
        if isinstance(default, float):
            value_f = float(raw)
            if not math.isfinite(value_f):
                raise ValueError(raw)
            return value_f
        return str(raw)
    except (TypeError, ValueError):
        kind = type(default).__name__
        raise ParameterError(f"parameter {key!r} must be {kind}, got {raw!r}") from None


def parse_assignments(items: list[str]) -> dict[str, str]:
    """``["k=v", ...]`` from the command line -> {k: v}; a malformed item is an error."""
    out: dict[str, str] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ParameterError(f"--set expects key=value, got {item!r}")
        out[key.strip()] = value.strip()
    return out


def require(condition: bool, key: str, message: str) -> None:
    if not condition:
        raise ParameterError(f"parameter {key!r}: {message}")
