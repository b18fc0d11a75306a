"""``sat``: the search-and-track scenario of Table 5.1 (5.7.1).

One UAV at (150, 200, 0), 22 m/s, minimum turn radius 105.8 m, FOV radius 200 m; 5 objects with
velocities uniform in [-3, 3] m/s; Q, R, dt from Table 5.1; area X by ``area_x`` (1000..2200 m),
Y = 1600 m, periodic boundary (objects wrap, the sensor sees across the edges), T = 1800 s.

Several UAVs (``uavs``, not in the thesis; its first future work): the area's height is split
into ``uavs`` equal bands and UAV k starts in band k at the same x and heading as the single
UAV, at the single UAV's height above the band's lower edge (at most the band's middle), so one
UAV starts exactly as Table 5.1 says and N UAVs start Y/N apart, each at the foot of its own
band. A count whose starts would be closer than ``start_separation_m`` is refused.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sat_replay.mission.world import UavStart, World
from sat_replay.models.uav import turn_rate_limit
from sat_replay.params import DIMENSIONLESS, param
from sat_replay.scenarios import fields
from sat_replay.scenarios.base import Scenario
from sat_replay.types import Area, GeoOrigin

# Table 5.1: process noise variance Q (continuous, (5.1)) and measurement noise R.
Q_TABLE_5_1 = 1e-4 * np.array(
    [[10.0, 1.0, 1.0, 1.0], [1.0, 10.0, 1.0, 1.0], [1.0, 1.0, 50.0, 1.0], [1.0, 1.0, 1.0, 50.0]]
)
R_TABLE_5_1 = np.array([[5.0, 2.5], [2.5, 5.0]])


@dataclass(frozen=True)
class SatScenarioParams(fields.PerceptionParams):
    owner = "scenario 'sat'"

    area_x: float = param(2000.0, "width X of the area (Table 5.1)", "m", min=1000.0, max=2200.0)
    area_y: float = param(1600.0, "height Y of the area (Table 5.1)", "m", min=100.0, max=5000.0)
    objects: int = param(5, "objects to search for and track", DIMENSIONLESS, min=0, max=100)
    uavs: int = param(1, "UAVs, one band of the area's height each", DIMENSIONLESS, min=1, max=8)
    start_separation_m: float = param(
        200.0, "least distance between two UAVs' starts", "m", min=0.0, max=5000.0
    )
    uav_x_m: float = param(150.0, "UAV start, x (inside the area)", "m", min=0.0, max=5000.0)
    uav_y_m: float = param(200.0, "UAV start, y (inside the area)", "m", min=0.0, max=5000.0)
    uav_heading_rad: float = param(
        0.0, "UAV start heading from the x axis", "rad", min=-math.pi, max=math.pi
    )
    speed_mps: float = fields.speed_mps(22.0)
    turn_radius_m: float = fields.turn_radius_m(105.8)
    fov_radius_m: float = param(
        200.0, "sensor FOV radius, also the map's cell size (5.7)", "m", min=20.0, max=1000.0
    )
    v_max_mps: float = fields.v_max_mps(3.0)
    dt_s: float = fields.dt_s(0.1)
    sensor_period_s: float = fields.sensor_period_s(0.1)
    duration_s: float = fields.duration_s(1800.0)
    wrap: bool = param(True, "periodic boundary: objects leave one side and enter the other")
    k0_per_m2: float = param(
        5e-4, "the map's sensor constant k0 (5.30)", "1/m^2", min=0.0, min_open=True, max=1.0
    )
    map_q: float = param(
        0.01, "the map's diffusion rate q (5.31)", "1/s", min=0.0, min_open=True, max=1.0
    )
    eta_m: float = param(150.0, "suggested margin eta (Table 5.1)", "m", min=0.0, max=2000.0)
    t_end_s: float = param(
        100.0, "suggested OCP horizon t_end (Table 5.1)", "s", min=0.0, min_open=True, max=600.0
    )
    dt_sim_s: float = param(
        40.0, "suggested replanning period (Table 5.1)", "s", min=0.0, min_open=True, max=3600.0
    )
    nvp_probability: float = param(
        0.85,
        "probability p of Theorem 1's visitation periods",
        DIMENSIONLESS,
        min=0.0,
        min_open=True,
        max=1.0,
        max_open=True,
    )
    estimate_rate_hz: float = fields.estimate_rate_hz(1.0)
    latitude_deg: float = fields.latitude_deg(71.29)
    longitude_deg: float = fields.longitude_deg(22.30)

    def validate(self) -> None:
        super().validate()
        fields.check_time_steps(
            self, self.dt_s, self.sensor_period_s, self.duration_s, self.estimate_rate_hz
        )
        if self.uav_x_m > self.area_x:
            self.fail(
                "uav_x_m", f"must be inside the area (<= {self.area_x:g} m), got {self.uav_x_m:g}"
            )
        if self.uav_y_m > self.area_y:
            self.fail(
                "uav_y_m", f"must be inside the area (<= {self.area_y:g} m), got {self.uav_y_m:g}"
            )
        fits = max_uavs(self.area_y, self.start_separation_m)
        if self.uavs > fits:
            self.fail(
                "uavs",
                f"must fit the area: its {self.area_y:g} m height places at most {fits} UAVs "
                f"{self.start_separation_m:g} m apart, got {self.uavs}",
            )


def max_uavs(area_y_m: float, separation_m: float) -> int:
    """How many bands of the height are at least ``separation_m`` tall (at least one)."""
    if separation_m <= 0.0:
        return 8
    return max(1, math.floor(area_y_m / separation_m + 1e-9))


def uav_starts(p: SatScenarioParams) -> tuple[UavStart, ...]:
    """UAV k at the single UAV's x, heading and height above band k's foot (module docstring)."""
    band = p.area_y / p.uavs
    lift = min(p.uav_y_m, band / 2.0) if p.uavs > 1 else p.uav_y_m
    return tuple(UavStart(p.uav_x_m, k * band + lift, p.uav_heading_rad) for k in range(p.uavs))


def build(params: SatScenarioParams, rng: np.random.Generator) -> World:
    p = params
    n = p.objects
    area = Area(0.0, 0.0, p.area_x, p.area_y, wrap=p.wrap)
    states = np.column_stack(
        [
            rng.uniform(0, p.area_x, n),
            rng.uniform(0, p.area_y, n),
            rng.uniform(-p.v_max_mps, p.v_max_mps, n),
            rng.uniform(-p.v_max_mps, p.v_max_mps, n),
        ]
    )
    return World(
        area=area,
        origin=GeoOrigin(p.latitude_deg, p.longitude_deg, 0.0),
        dt_s=p.dt_s,
        duration_s=p.duration_s,
        uavs=uav_starts(p),
        speed_mps=p.speed_mps,
        max_turn_rate_rps=turn_rate_limit(p.speed_mps, p.turn_radius_m),
        fov_radius_m=p.fov_radius_m,
        sensor_period_s=p.sensor_period_s,
        r=R_TABLE_5_1,
        q_truth=Q_TABLE_5_1,
        **fields.perception(p, Q_TABLE_5_1),
        v_range_mps=(-p.v_max_mps, p.v_max_mps),
        target_ids=tuple(range(n)),
        target_states=states,
        use_probability_map=True,
        k0_per_m2=p.k0_per_m2,
        map_q=p.map_q,
        nvp_probability=p.nvp_probability,
        estimate_rate_hz=p.estimate_rate_hz,
        loiter_radius_m=1.2 * p.turn_radius_m,
        planner_params={
            "eta_m": p.eta_m,
            "t_end_s": p.t_end_s,
            "dt_sim_s": p.dt_sim_s,
            "k0_per_m2": p.k0_per_m2,  # the sensor kernel of a planner's own model (4.5b)
        },
    )


SCENARIO = Scenario(
    name="sat",
    description="Search and track, Table 5.1: 1 UAV (or up to 8), 5 objects, X x 1600 m periodic "
    "area, 1800 s",
    params_type=SatScenarioParams,
    build=build,
    default_planner="lawnmower",
)
