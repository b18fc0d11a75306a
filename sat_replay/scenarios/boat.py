"""``boat``: a boat crossing an iceberg field with 3 (or 1) UAVs, Table 3.2 (3.6).

Ten icebergs with x0, y0 uniform in [0, 1500] m and velocities uniform in [-3, 3] m/s, known at
the start (3.6: "we know the position and velocity of the 10 icebergs"), so tracks start at the
truth with P0 = Q (3.7; ERRATA). UAVs launch from the boat at (1500, 0) with headings 0, pi/2,
pi; 22 m/s, minimum turn radius 105 m, FOV 150 m; measurements at 2 Hz; T = 200 s; the planner
replans every 5 s.

Choice: Table 3.2 gives Q in m^2/s units, so it is taken as the continuous process noise of
(3.3), discretised as dt*Q like chapter 5 (the same convention throughout the project).
The boat's hard-coded straight track (10 m/s at 2.0246 rad) is illustrative only and not logged.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from sat_replay.mission.world import KnownTrack, UavStart, World
from sat_replay.models.uav import turn_rate_limit
from sat_replay.scenarios.base import Scenario, require
from sat_replay.types import Area, GeoOrigin, ParamValue

Q_TABLE_3_2 = np.diag([0.0, 0.0, 0.01, 0.01])
R_TABLE_3_2 = 5.0 * np.eye(2)
UAV_HEADINGS = (0.0, math.pi / 2, math.pi)

DEFAULTS: dict[str, ParamValue] = {
    "uavs": 3,
    "icebergs": 10,
    "speed_mps": 22.0,
    "turn_radius_m": 105.0,
    "fov_radius_m": 150.0,
    "v_max_mps": 3.0,
    "field_m": 1500.0,
    "dt_s": 0.1,
    "sensor_period_s": 0.5,
    "duration_s": 200.0,
    "replan_period_s": 5.0,
    "estimate_rate_hz": 1.0,
    "latitude_deg": 74.50,
    "longitude_deg": 30.00,
}


def build(params: Mapping[str, ParamValue], rng: np.random.Generator) -> World:
    n_uav = int(params["uavs"])
    n = int(params["icebergs"])
    field = float(params["field_m"])
    v_max = float(params["v_max_mps"])
    require(n_uav in (1, 2, 3), "uavs", "must be 1, 2 or 3 (Table 3.2 launches up to 3)")
    require(1 <= n <= 60, "icebergs", "must be between 1 and 60")
    states = np.column_stack(
        [
            rng.uniform(0, field, n),
            rng.uniform(0, field, n),
            rng.uniform(-v_max, v_max, n),
            rng.uniform(-v_max, v_max, n),
        ]
    )
    speed = float(params["speed_mps"])
    known = tuple(KnownTrack(i, states[i].copy(), Q_TABLE_3_2.copy()) for i in range(n))  # (3.7)
    return World(
        area=Area(0.0, 0.0, field, field, wrap=False),
        origin=GeoOrigin(float(params["latitude_deg"]), float(params["longitude_deg"]), 0.0),
        dt_s=float(params["dt_s"]),
        duration_s=float(params["duration_s"]),
        uavs=tuple(UavStart(field, 0.0, h) for h in UAV_HEADINGS[:n_uav]),
        speed_mps=speed,
        max_turn_rate_rps=turn_rate_limit(speed, float(params["turn_radius_m"])),
        fov_radius_m=float(params["fov_radius_m"]),
        sensor_period_s=float(params["sensor_period_s"]),
        r=R_TABLE_3_2,
        q_truth=Q_TABLE_3_2,
        q_filter=Q_TABLE_3_2,
        v_range_mps=(-v_max, v_max),
        target_ids=tuple(range(n)),
        target_states=states,
        known_tracks=known,
        use_probability_map=False,
        estimate_rate_hz=float(params["estimate_rate_hz"]),
        loiter_radius_m=1.2 * float(params["turn_radius_m"]),
        planner_params={
            "replan_period_s": float(params["replan_period_s"]),
            "turn_radius_m": float(params["turn_radius_m"]),
            "fov_radius_m": float(params["fov_radius_m"]),
        },
    )


SCENARIO = Scenario(
    name="boat",
    description="Boat crossing an iceberg field, Table 3.2: 3 or 1 UAVs, 10 icebergs, 200 s",
    defaults=DEFAULTS,
    build=build,
    default_planner="visitation",
)
