"""Scenarios: the thesis's simulation set-ups as named parameter sets that build a world.

A scenario has typed defaults; ``--set key=value`` overrides are parsed to the default's type,
and unknown keys or bad values are :class:`~sat_replay.errors.ParameterError`s naming the key.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from sat_replay.errors import ParameterError
from sat_replay.types import Area, GeoOrigin, ParamValue


@dataclass(frozen=True)
class KnownTrack:
    """A track the mission starts with (the boat and Ny-Ålesund scenarios know their icebergs)."""

    target_id: int
    mean: np.ndarray
    covariance: np.ndarray


@dataclass(frozen=True)
class LateTarget:
    """A target that enters the mission at ``t_s`` (Ny-Ålesund's fifth iceberg at 100 s)."""

    t_s: float
    target_id: int
    state: np.ndarray
    known_covariance: np.ndarray | None = None


@dataclass(frozen=True)
class UavStart:
    x_m: float
    y_m: float
    heading_rad: float


@dataclass(frozen=True)
class World:
    """Everything the simulator and observers need, resolved from a scenario's parameters."""

    area: Area
    origin: GeoOrigin
    dt_s: float
    duration_s: float
    uavs: tuple[UavStart, ...]
    speed_mps: float
    max_turn_rate_rps: float
    fov_radius_m: float
    sensor_period_s: float
    r: np.ndarray
    q_truth: np.ndarray
    q_filter: np.ndarray
    v_range_mps: tuple[float, float]
    target_ids: tuple[int, ...]
    target_states: np.ndarray
    known_tracks: tuple[KnownTrack, ...] = ()
    late_targets: tuple[LateTarget, ...] = ()
    use_probability_map: bool = True
    k0_per_m2: float = 5e-4
    map_q: float = 0.01
    map_step_s: float = 0.5
    """The map (5.7) is integrated every ``map_step_s`` (a whole number of dt steps) with the
    UAV where it is then: its exponential-Euler step is exact for frozen coefficients, the UAV
    moves 11 m in 0.5 s against 200 m cells, and the map is 5x cheaper than at every dt."""
    nvp_probability: float = 0.85
    estimate_rate_hz: float = 1.0
    loiter_radius_m: float = 130.0
    planner_params: Mapping[str, ParamValue] = field(default_factory=dict)
    """Scenario facts a planner needs (e.g. eta_m, t_end_s), passed in the snapshot."""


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


def rng_stream(seed: int, stream: str) -> np.random.Generator:
    """An independent generator per named stream, so the world's draws (targets, noise) never
    depend on what the planner draws, and vice versa."""
    streams = {"world": 1, "target_noise": 2, "sensor_noise": 3, "planner": 4, "estimates": 5}
    return np.random.default_rng([seed, streams[stream]])
