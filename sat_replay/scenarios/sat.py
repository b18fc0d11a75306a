"""``sat``: the search-and-track scenario of Table 5.1 (5.7.1).

One UAV at (150, 200, 0), 22 m/s, minimum turn radius 105.8 m, FOV radius 200 m; 5 objects with
velocities uniform in [-3, 3] m/s; Q, R, dt from Table 5.1; area X by ``area_x`` (1000..2200 m),
Y = 1600 m, periodic boundary (objects wrap, the sensor sees across the edges), T = 1800 s.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from sat_replay.mission.world import UavStart, World
from sat_replay.models.uav import turn_rate_limit
from sat_replay.scenarios.base import Scenario, require
from sat_replay.types import Area, GeoOrigin, ParamValue

# Table 5.1: process noise variance Q (continuous, (5.1)) and measurement noise R.
Q_TABLE_5_1 = 1e-4 * np.array(
    [[10.0, 1.0, 1.0, 1.0], [1.0, 10.0, 1.0, 1.0], [1.0, 1.0, 50.0, 1.0], [1.0, 1.0, 1.0, 50.0]]
)
R_TABLE_5_1 = np.array([[5.0, 2.5], [2.5, 5.0]])

DEFAULTS: dict[str, ParamValue] = {
    "area_x": 2000.0,
    "area_y": 1600.0,
    "objects": 5,
    "uav_x_m": 150.0,
    "uav_y_m": 200.0,
    "uav_heading_rad": 0.0,
    "speed_mps": 22.0,
    "turn_radius_m": 105.8,
    "fov_radius_m": 200.0,
    "v_max_mps": 3.0,
    "dt_s": 0.1,
    "sensor_period_s": 0.1,
    "duration_s": 1800.0,
    "wrap": True,
    "k0_per_m2": 5e-4,
    "map_q": 0.01,
    "eta_m": 150.0,
    "t_end_s": 100.0,
    "dt_sim_s": 40.0,
    "nvp_probability": 0.85,
    "estimate_rate_hz": 1.0,
    "latitude_deg": 71.29,
    "longitude_deg": 22.30,
}


def build(params: Mapping[str, ParamValue], rng: np.random.Generator) -> World:
    area_x, area_y = float(params["area_x"]), float(params["area_y"])
    n = int(params["objects"])
    v_max = float(params["v_max_mps"])
    require(area_x > 0 and area_y > 0, "area_x", "the area must have positive size")
    require(0 <= n <= 100, "objects", "must be between 0 and 100")
    require(float(params["dt_s"]) > 0, "dt_s", "must be positive")
    area = Area(0.0, 0.0, area_x, area_y, wrap=bool(params["wrap"]))
    states = np.column_stack(
        [
            rng.uniform(0, area_x, n),
            rng.uniform(0, area_y, n),
            rng.uniform(-v_max, v_max, n),
            rng.uniform(-v_max, v_max, n),
        ]
    )
    speed = float(params["speed_mps"])
    return World(
        area=area,
        origin=GeoOrigin(float(params["latitude_deg"]), float(params["longitude_deg"]), 0.0),
        dt_s=float(params["dt_s"]),
        duration_s=float(params["duration_s"]),
        uavs=(
            UavStart(
                float(params["uav_x_m"]), float(params["uav_y_m"]), float(params["uav_heading_rad"])
            ),
        ),
        speed_mps=speed,
        max_turn_rate_rps=turn_rate_limit(speed, float(params["turn_radius_m"])),
        fov_radius_m=float(params["fov_radius_m"]),
        sensor_period_s=float(params["sensor_period_s"]),
        r=R_TABLE_5_1,
        q_truth=Q_TABLE_5_1,
        q_filter=Q_TABLE_5_1,
        v_range_mps=(-v_max, v_max),
        target_ids=tuple(range(n)),
        target_states=states,
        use_probability_map=True,
        k0_per_m2=float(params["k0_per_m2"]),
        map_q=float(params["map_q"]),
        nvp_probability=float(params["nvp_probability"]),
        estimate_rate_hz=float(params["estimate_rate_hz"]),
        loiter_radius_m=1.2 * float(params["turn_radius_m"]),
        planner_params={
            "eta_m": float(params["eta_m"]),
            "t_end_s": float(params["t_end_s"]),
            "dt_sim_s": float(params["dt_sim_s"]),
            "fov_radius_m": float(params["fov_radius_m"]),
            "turn_radius_m": float(params["turn_radius_m"]),
            "k0_per_m2": float(params["k0_per_m2"]),
            "map_q": float(params["map_q"]),
        },
    )


SCENARIO = Scenario(
    name="sat",
    description="Search and track, Table 5.1: 1 UAV, 5 objects, X x 1600 m periodic area, 1800 s",
    defaults=DEFAULTS,
    build=build,
    default_planner="lawnmower",
)
