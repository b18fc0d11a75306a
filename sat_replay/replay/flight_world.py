"""The world of an imported real flight (``sat-replay import``), for open-loop replay.

An imported log has no scenario to rebuild: its sensor (FOV radius, R, scan period, dt) is in its
parameters, and the area, the UAV's speed and the number of targets come from the recorded data.
Filter noise follows the virtual targets' scenario: Ny-Ålesund's icebergs are stationary with
sigma growing 1 m^2/s (3.7.2); any other target set gets Table 5.1's Q and +-3 m/s.
Tracks start from the first detections (5.4), as a real trial would.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sat_replay.errors import ParameterError
from sat_replay.mission.world import UavStart, World
from sat_replay.params import DIMENSIONLESS, Params, param
from sat_replay.scenarios import SCENARIOS, fields, ny_alesund, sat
from sat_replay.types import Area, MissionConfig, ParamValue

DEFAULT_TURN_RADIUS_M = 105.0
MAX_TARGETS = 1000
"""Virtual targets of an imported flight at most: each is a Kalman track of every step."""
MAX_NOISE_M2 = 1e6
"""Measurement noise variances at most (a standard deviation of 1 km)."""
TARGETS_SCENARIO_PREFIX = "targets_scenario."
"""The keys of the targets' scenario's parameters in an imported flight's configuration."""


@dataclass(frozen=True)
class FlightParams(Params):
    """What an imported flight's configuration says about its sensor and its virtual targets,
    with the ranges a replay accepts. The configuration's other keys (the importer's counts,
    the targets' placement) describe the import and are not read."""

    owner = "imported flight"

    fov_radius_m: float = fields.fov_radius_m(150.0)
    r_xx_m2: float = param(
        5.0,
        "measurement noise R, x variance (5.3)",
        "m^2",
        min=0.0,
        min_open=True,
        max=MAX_NOISE_M2,
    )
    r_xy_m2: float = param(
        0.0,
        "measurement noise R, xy covariance (5.3)",
        "m^2",
        min=-MAX_NOISE_M2,
        max=MAX_NOISE_M2,
    )
    r_yy_m2: float = param(
        5.0,
        "measurement noise R, y variance (5.3)",
        "m^2",
        min=0.0,
        min_open=True,
        max=MAX_NOISE_M2,
    )
    sensor_period_s: float = fields.sensor_period_s(0.5)
    dt_s: float = fields.dt_s(0.1)
    duration_s: float = param(
        0.0,
        "the flight's length (the configuration's duration_s; +inf: a live flight recorded "
        "without --duration)",
        "s",
        min=0.0,
        max=fields.MAX_DURATION_S,
        allow_inf=True,
    )
    targets_count: int = param(0, "virtual targets", DIMENSIONLESS, min=0, max=MAX_TARGETS)
    targets_scenario: str = param(
        "", "the scenario the virtual targets come from (empty: a target file or none)"
    )

    def validate(self) -> None:
        if self.r_xy_m2**2 >= self.r_xx_m2 * self.r_yy_m2:
            self.fail(
                "r_xy_m2",
                f"must keep R positive definite (r_xy_m2^2 < r_xx_m2 r_yy_m2), got "
                f"{self.r_xy_m2:g} with {self.r_xx_m2:g} and {self.r_yy_m2:g}",
            )
        if self.targets_scenario and self.targets_scenario not in SCENARIOS:
            self.fail(
                "targets_scenario",
                f"must be one of {', '.join(sorted(SCENARIOS))} or empty, got "
                f"{self.targets_scenario!r}",
            )
        fields.check_time_steps(
            self, self.dt_s, self.sensor_period_s, max(self.duration_s, self.dt_s), 1.0
        )

    @property
    def r(self) -> np.ndarray:
        return np.array([[self.r_xx_m2, self.r_xy_m2], [self.r_xy_m2, self.r_yy_m2]])


def flight_params(config: MissionConfig) -> tuple[FlightParams, Params | None]:
    """An imported flight's sensor parameters, and its targets' scenario's parameters (None
    without one), each checked by its ``Params``; a bad value raises ParameterError."""
    known = {k: v for k, v in config.params.items() if FlightParams.spec(k) is not None}
    flight = FlightParams.parse({**known, "duration_s": config.duration_s})
    if not flight.targets_scenario:
        return flight, None
    prefix = TARGETS_SCENARIO_PREFIX
    recorded = {k[len(prefix) :]: v for k, v in config.params.items() if k.startswith(prefix)}
    try:
        return flight, SCENARIOS[flight.targets_scenario].resolve(recorded)
    except ParameterError as exc:
        raise ParameterError(f"{FlightParams.owner}, parameters {prefix}*: {exc}") from None


@dataclass(frozen=True)
class FlightExtent:
    """What the recorded flight says about the world: its bounding box and typical speed."""

    x_min_m: float
    y_min_m: float
    x_max_m: float
    y_max_m: float
    speed_mps: float
    start: UavStart


def imported_world(config: MissionConfig, extent: FlightExtent) -> World:
    """The world of the flight: raises ParameterError for a configuration out of its ranges
    and WorldError for a flight no world can hold (e.g. one too wide for the map)."""
    params, targets = flight_params(config)
    fov = params.fov_radius_m
    stationary = params.targets_scenario == "ny-alesund"
    q = ny_alesund.Q_FILTER if stationary else sat.Q_TABLE_5_1
    v = 0.0 if stationary else 3.0
    turn_radius = DEFAULT_TURN_RADIUS_M
    if targets is not None and targets.spec("turn_radius_m") is not None:
        turn_radius = float(targets["turn_radius_m"])
    n_targets = params.targets_count
    margin = fov
    area = Area(
        extent.x_min_m - margin,
        extent.y_min_m - margin,
        extent.x_max_m + margin,
        extent.y_max_m + margin,
        wrap=False,
    )
    speed = max(extent.speed_mps, 1.0)
    planner_params: dict[str, ParamValue] = {}
    if stationary and targets is not None:
        planner_params.update(loiter_s=targets["loiter_s"])
    return World(
        area=area,
        origin=config.origin,
        dt_s=params.dt_s,
        duration_s=config.duration_s,
        uavs=(extent.start,),
        speed_mps=speed,
        max_turn_rate_rps=speed / turn_radius,
        fov_radius_m=fov,
        sensor_period_s=params.sensor_period_s,
        r=params.r,
        q_truth=q,
        q_filter=q,
        v_range_mps=(-v, v),
        target_ids=tuple(range(n_targets)),
        target_states=np.zeros((n_targets, 4)),
        use_probability_map=n_targets > 0,
        loiter_radius_m=1.2 * turn_radius,
        planner_params=planner_params,
    )
