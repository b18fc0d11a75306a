"""The world of an imported real flight (``sat-replay import``), for open-loop replay.

An imported log has no scenario to rebuild: its sensor (FOV radius, R, scan period, dt) is in its
parameters, and the area, the UAV's speed and the number of targets come from the recorded data.
Filter noise follows the virtual targets' scenario: Ny-Ålesund's icebergs are stationary with
sigma growing 1 m^2/s (3.7.2); any other target set gets Table 5.1's Q and +-3 m/s.
Tracks start from the first detections (5.4), as a real trial would.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from sat_replay.mission.world import UavStart, World
from sat_replay.scenarios import ny_alesund, sat
from sat_replay.types import Area, MissionConfig, ParamValue

DEFAULT_TURN_RADIUS_M = 105.0


@dataclass(frozen=True)
class FlightExtent:
    """What the recorded flight says about the world: its bounding box and typical speed."""

    x_min_m: float
    y_min_m: float
    x_max_m: float
    y_max_m: float
    speed_mps: float
    start: UavStart


def _param(params: Mapping[str, ParamValue], key: str, default: float) -> float:
    value = params.get(key, default)
    return float(value) if isinstance(value, int | float) else default


def imported_world(config: MissionConfig, extent: FlightExtent) -> World:
    params = config.params
    fov = _param(params, "fov_radius_m", 150.0)
    r = np.array(
        [
            [_param(params, "r_xx_m2", 5.0), _param(params, "r_xy_m2", 0.0)],
            [_param(params, "r_xy_m2", 0.0), _param(params, "r_yy_m2", 5.0)],
        ]
    )
    stationary = params.get("targets_scenario") == "ny-alesund"
    q = ny_alesund.Q_FILTER if stationary else sat.Q_TABLE_5_1
    v = 0.0 if stationary else 3.0
    turn_radius = _param(params, "targets_scenario.turn_radius_m", DEFAULT_TURN_RADIUS_M)
    n_targets = int(_param(params, "targets_count", 0))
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
    if stationary:
        planner_params.update(loiter_s=_param(params, "targets_scenario.loiter_s", 30.0))
    return World(
        area=area,
        origin=config.origin,
        dt_s=_param(params, "dt_s", 0.1),
        duration_s=config.duration_s,
        uavs=(extent.start,),
        speed_mps=speed,
        max_turn_rate_rps=speed / turn_radius,
        fov_radius_m=fov,
        sensor_period_s=_param(params, "sensor_period_s", 0.5),
        r=r,
        q_truth=q,
        q_filter=q,
        v_range_mps=(-v, v),
        target_ids=tuple(range(n_targets)),
        target_states=np.zeros((n_targets, 4)),
        use_probability_map=n_targets > 0,
        loiter_radius_m=1.2 * turn_radius,
        planner_params=planner_params,
    )
