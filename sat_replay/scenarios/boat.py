"""``boat``: a boat crossing an iceberg field with 3 (or 1) UAVs, Table 3.2 (3.6).

Ten icebergs with x0, y0 uniform in [0, 1500] m and velocities uniform in [-3, 3] m/s, known at the
start (3.6: "we know the position and velocity of the 10 icebergs"), so tracks start at the truth
with P0 = Q (3.7; docs/thesis-notes.md). UAVs launch from the boat at (1500, 0) with headings 0,
pi/2, pi; 22 m/s, minimum turn radius 105 m, FOV 150 m; measurements at 2 Hz; T = 200 s; the planner
replans every 5 s.

Choice: Table 3.2 gives Q in m^2/s units, so it is taken as the continuous process noise of
(3.3), discretised as dt*Q like chapter 5 (the same convention throughout the project).
The boat's hard-coded straight track (10 m/s at 2.0246 rad) is illustrative only and not logged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sat_replay.mission.world import KnownTrack, UavStart, World
from sat_replay.models.uav import turn_rate_limit
from sat_replay.params import DIMENSIONLESS, param
from sat_replay.scenarios import fields
from sat_replay.scenarios.base import Scenario
from sat_replay.types import Area, GeoOrigin

Q_TABLE_3_2 = np.diag([0.0, 0.0, 0.01, 0.01])
R_TABLE_3_2 = 5.0 * np.eye(2)
UAV_HEADINGS = (0.0, math.pi / 2, math.pi)


@dataclass(frozen=True)
class BoatScenarioParams(fields.PerceptionParams):
    owner = "scenario 'boat'"

    uavs: int = param(
        3, "UAVs launched from the boat (Table 3.2: 3, or 1)", DIMENSIONLESS, choices=(1, 3)
    )
    icebergs: int = param(10, "icebergs in the field", DIMENSIONLESS, min=1, max=60)
    speed_mps: float = fields.speed_mps(22.0)
    turn_radius_m: float = fields.turn_radius_m(105.0)
    fov_radius_m: float = fields.fov_radius_m(150.0)
    v_max_mps: float = fields.v_max_mps(3.0)
    field_m: float = param(
        1500.0,
        "side of the square iceberg field; the boat is at (field_m, 0)",
        "m",
        min=100.0,
        max=10000.0,
    )
    dt_s: float = fields.dt_s(0.1)
    sensor_period_s: float = fields.sensor_period_s(0.5)
    duration_s: float = fields.duration_s(200.0)
    replan_period_s: float = param(
        5.0, "suggested replanning period (Table 3.2)", "s", min=0.0, min_open=True, max=3600.0
    )
    estimate_rate_hz: float = fields.estimate_rate_hz(1.0)
    latitude_deg: float = fields.latitude_deg(74.50)
    longitude_deg: float = fields.longitude_deg(30.00)

    def validate(self) -> None:
        super().validate()
        fields.check_time_steps(
            self, self.dt_s, self.sensor_period_s, self.duration_s, self.estimate_rate_hz
        )


def build(params: BoatScenarioParams, rng: np.random.Generator) -> World:
    p = params
    n, side, v_max = p.icebergs, p.field_m, p.v_max_mps
    states = np.column_stack(
        [
            rng.uniform(0, side, n),
            rng.uniform(0, side, n),
            rng.uniform(-v_max, v_max, n),
            rng.uniform(-v_max, v_max, n),
        ]
    )
    known = tuple(KnownTrack(i, states[i].copy(), Q_TABLE_3_2.copy()) for i in range(n))  # (3.7)
    return World(
        area=Area(0.0, 0.0, side, side, wrap=False),
        origin=GeoOrigin(p.latitude_deg, p.longitude_deg, 0.0),
        dt_s=p.dt_s,
        duration_s=p.duration_s,
        uavs=tuple(UavStart(side, 0.0, h) for h in UAV_HEADINGS[: p.uavs]),
        speed_mps=p.speed_mps,
        max_turn_rate_rps=turn_rate_limit(p.speed_mps, p.turn_radius_m),
        fov_radius_m=p.fov_radius_m,
        sensor_period_s=p.sensor_period_s,
        r=R_TABLE_3_2,
        q_truth=Q_TABLE_3_2,
        **fields.perception(p, Q_TABLE_3_2),
        v_range_mps=(-v_max, v_max),
        target_ids=tuple(range(n)),
        target_states=states,
        known_tracks=known,
        use_probability_map=False,
        estimate_rate_hz=p.estimate_rate_hz,
        loiter_radius_m=1.2 * p.turn_radius_m,
        planner_params={"replan_period_s": p.replan_period_s},
    )


SCENARIO = Scenario(
    name="boat",
    description="Boat crossing an iceberg field, Table 3.2: 3 or 1 UAVs, 10 icebergs, 200 s",
    params_type=BoatScenarioParams,
    build=build,
    default_planner="visitation",
)
