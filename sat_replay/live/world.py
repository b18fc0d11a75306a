"""The world of a live recording, built from the mission parameters alone, so that a live log
replays (``sat-replay replay --mode open``) in the world it was recorded in.

* With virtual targets of a scenario (``--targets ny-alesund``): the scenario's world (its
  sensor, noise, filter, known tracks, late targets, planner suggestions, area), its target
  positions placed as recorded (``targets_scale``, ``targets_offset_*``,
  ``targets_set_centre_*``: the scenario's own frame unless the set had to be fitted into the
  fence), the UAV speed and turn radius the scenario's unless set.
* Otherwise (a target file, real detections, nothing): the world of an imported flight
  (:func:`sat_replay.replay.flight_world.imported_world`) over the operating area: tracks start
  at the first detections, the sensor is the target set's or the parameters' (``fov_radius_m``,
  ``r_m2``), a probability map for ``objects`` (or the target file's count) objects.

The operating area (``area_*_m``) is the scenario's area, else the fence's bounding box, else
the square of half-width ``area_half_width_m`` about the origin.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from sat_replay.errors import ParameterError
from sat_replay.mission.world import KnownTrack, LateTarget, UavStart, World, rng_stream
from sat_replay.params import DIMENSIONLESS, Params, param
from sat_replay.replay.flight_world import FlightExtent, imported_world
from sat_replay.scenarios import SCENARIOS, fields
from sat_replay.types import Area, MissionConfig, ParamValue

SCENARIO = "live"
SOURCE = "live:mavlink"


@dataclass(frozen=True)
class LiveParams(Params):
    """The live world's parameters (``--set key=value``) where no target scenario gives them:
    the Ny-Ålesund trial's UAV (3.7.2), Table 3.2's sensor."""

    owner = "record"

    speed_mps: float = fields.speed_mps(22.0)
    turn_radius_m: float = fields.turn_radius_m(105.0)
    dt_s: float = param(
        0.04,
        "the loop's step: a real detection waits at most this long for the observers",
        "s",
        min=0.0,
        min_open=True,
        max=1.0,
    )
    fov_radius_m: float = fields.fov_radius_m(150.0)
    r_m2: float = param(
        5.0,
        "measurement noise variance of a detection on each axis, R = r I (5.3)",
        "m^2",
        min=0.0,
        min_open=True,
        max=1e6,
    )
    sensor_period_s: float = fields.sensor_period_s(0.5)
    objects: int = param(
        0,
        "unknown objects the probability map (5.6) expects; 0: no map",
        DIMENSIONLESS,
        min=0,
        max=10_000,
    )
    area_half_width_m: float = param(
        1000.0,
        "the operating area without a fence: a square of this half-width about the origin",
        "m",
        min=0.0,
        min_open=True,
        max=100_000.0,
    )
    estimate_rate_hz: float = fields.estimate_rate_hz(1.0)


MAX_EXTENT_M = 1.0e7
"""How far a live log's local coordinates may reach from its origin: a quarter of the Earth's
circumference (a local frame is only meaningful much closer in)."""


def _coordinate_m(default: float, doc: str) -> Any:
    return param(default, doc, "m", min=-MAX_EXTENT_M, max=MAX_EXTENT_M)


@dataclass(frozen=True)
class LiveLogParams(LiveParams):
    """A live log's configuration as the world reads it: :class:`LiveParams` and the placement
    of the targets and the operating area the recorder wrote, each checked as strictly as
    ``--set`` (a log is input like any other)."""

    owner = "live log"

    targets_scale: float = param(
        1.0,
        "scale of the virtual targets' placement",
        DIMENSIONLESS,
        min=0.0,
        min_open=True,
        max=1000.0,
    )
    targets_offset_x_m: float = _coordinate_m(0.0, "east offset of the targets' placement")
    targets_offset_y_m: float = _coordinate_m(0.0, "north offset of the targets' placement")
    targets_set_centre_x_m: float = _coordinate_m(0.0, "east centre of the target set")
    targets_set_centre_y_m: float = _coordinate_m(0.0, "north centre of the target set")
    area_x_min_m: float = _coordinate_m(-1000.0, "west edge of the operating area")
    area_y_min_m: float = _coordinate_m(-1000.0, "south edge of the operating area")
    area_x_max_m: float = _coordinate_m(1000.0, "east edge of the operating area")
    area_y_max_m: float = _coordinate_m(1000.0, "north edge of the operating area")

    def validate(self) -> None:
        if not self.area_x_max_m > self.area_x_min_m:
            self.fail("area_x_max_m", f"must be above area_x_min_m ({self.area_x_min_m:g} m)")
        if not self.area_y_max_m > self.area_y_min_m:
            self.fail("area_y_max_m", f"must be above area_y_min_m ({self.area_y_min_m:g} m)")


def check_live_params(params: Mapping[str, ParamValue]) -> None:
    """Refuse a live log's configuration with a number out of its range (ParameterError naming
    the parameter); keys the world does not read are left to their readers."""
    LiveLogParams.parse({k: v for k, v in params.items() if LiveLogParams.spec(k) is not None})


def resolve(overrides: Mapping[str, str | ParamValue]) -> tuple[dict[str, ParamValue], set[str]]:
    """The defaults with ``overrides`` parsed and checked, and the keys that were set."""
    return LiveParams.parse(overrides).as_dict(), set(overrides)


def area_params(area: Area) -> dict[str, ParamValue]:
    return {
        "area_x_min_m": area.x_min_m,
        "area_y_min_m": area.y_min_m,
        "area_x_max_m": area.x_max_m,
        "area_y_max_m": area.y_max_m,
    }


def scenario_area(name: str, placement: tuple[float, tuple[float, float], tuple[float, float]]):
    """The area of target scenario ``name`` with its targets' placement applied."""
    spec = SCENARIOS[name]
    world = spec.build(spec.resolve({}), rng_stream(0, "world"))
    return _placed_area(world.area, placement)


def live_world(config: MissionConfig) -> World:
    """The world of a live recording from its configuration (see the module docstring)."""
    params = config.params
    check_live_params(params)
    name = params.get("targets_scenario")
    if isinstance(name, str) and name in SCENARIOS:
        return _scenario_world(config, name)
    return _flight_world(config)


def _number(params: Mapping[str, ParamValue], key: str) -> float:
    value = params.get(key)
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ParameterError(f"the live log's parameter {key!r} is missing or not a number")
    return float(value)


def _placement(params: Mapping[str, ParamValue]):
    return (
        _number(params, "targets_scale"),
        (_number(params, "targets_offset_x_m"), _number(params, "targets_offset_y_m")),
        (_number(params, "targets_set_centre_x_m"), _number(params, "targets_set_centre_y_m")),
    )


def _place(xy: np.ndarray, placement) -> np.ndarray:
    """offset + scale * (xy - centre), for (n, 2) points (the importer's placement)."""
    scale, offset, centre = placement
    return np.asarray(offset) + scale * (np.asarray(xy, dtype=float) - np.asarray(centre))


def _placed_state(state: np.ndarray, placement) -> np.ndarray:
    out = np.array(state, dtype=float)
    out[:2] = _place(out[None, :2], placement)[0]
    return out


def _placed_area(area: Area, placement) -> Area:
    corners = _place(
        np.array([[area.x_min_m, area.y_min_m], [area.x_max_m, area.y_max_m]]), placement
    )
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    return Area(float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]), area.wrap)


def _scenario_world(config: MissionConfig, name: str) -> World:
    params = config.params
    spec = SCENARIOS[name]
    world = spec.build(spec.resolve({}), rng_stream(config.seed, "world"))
    placement = _placement(params)
    speed = _number(params, "speed_mps")
    turn_radius = _number(params, "turn_radius_m")
    fov = _number(params, "fov_radius_m")
    planner_params = dict(world.planner_params)
    for key, value in (("turn_radius_m", turn_radius), ("fov_radius_m", fov)):
        if key in planner_params:
            planner_params[key] = value
    states = np.array(world.target_states, dtype=float).reshape(-1, 4)
    if len(states):
        states[:, :2] = _place(states[:, :2], placement)
    return replace(
        world,
        area=_placed_area(world.area, placement),
        origin=config.origin,
        duration_s=config.duration_s,
        uavs=(),
        speed_mps=speed,
        max_turn_rate_rps=speed / turn_radius,
        fov_radius_m=fov,
        target_states=states,
        known_tracks=tuple(
            KnownTrack(k.target_id, _placed_state(k.mean, placement), k.covariance)
            for k in world.known_tracks
        ),
        late_targets=tuple(
            LateTarget(
                lt.t_s, lt.target_id, _placed_state(lt.state, placement), lt.known_covariance
            )
            for lt in world.late_targets
        ),
        planner_params=planner_params,
    )


def _flight_world(config: MissionConfig) -> World:
    params = config.params
    fov = _number(params, "fov_radius_m")
    area = Area(
        _number(params, "area_x_min_m"),
        _number(params, "area_y_min_m"),
        _number(params, "area_x_max_m"),
        _number(params, "area_y_max_m"),
    )
    speed = _number(params, "speed_mps")
    turn_radius = _number(params, "turn_radius_m")
    # imported_world grows the flight's extent by the FOV radius: hand it the area shrunk by it
    extent = FlightExtent(
        area.x_min_m + fov,
        area.y_min_m + fov,
        area.x_max_m - fov,
        area.y_max_m - fov,
        speed,
        UavStart(0.0, 0.0, 0.0),
    )
    world = imported_world(config, extent)
    planner_params = dict(world.planner_params, turn_radius_m=turn_radius)
    return replace(
        world,
        area=area,
        uavs=(),
        max_turn_rate_rps=speed / turn_radius,
        loiter_radius_m=1.2 * turn_radius,
        estimate_rate_hz=_number(params, "estimate_rate_hz"),
        planner_params=planner_params,
    )
