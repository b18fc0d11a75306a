"""``tracking-ocp``: the chapter 4 tracking case, Table 4.1.

One UAV from z0 = (0, -500, pi/2) at 22 m/s with u_max = g/U tan(25 deg) (about 0.208 rad/s, the
105.8 m turn radius of Table 5.1; docs/thesis-notes.md); N icebergs with xi0 uniform in
[-500, 500] m, v uniform in [-0.2, 0.2] m/s, initial uncertainty p0 uniform in [100, 300] m^2,
q0 = 1 m^2, r = 5e3 m^2, k0 = 3.3e-5; the area is +-500 m.

Choices: the icebergs' truth follows (4.6a), a position random walk of density q0 per axis on top
of the constant drift, and the tracks start at the truth plus an N(0, p0 I) error with covariance
p0 I (p of (4.5a) is a per-axis variance). The simulated sensor is a circular FOV of 150 m (where
the kernel exp(-k0 d^2) of (4.5b) falls to a half), measuring at 1 Hz with R = r I.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sat_replay.mission.world import KnownTrack, UavStart, World
from sat_replay.params import DIMENSIONLESS, param
from sat_replay.scenarios import fields
from sat_replay.scenarios.base import Scenario
from sat_replay.types import Area, GeoOrigin

G_MPS2 = 9.81


@dataclass(frozen=True)
class TrackingOcpScenarioParams(fields.PerceptionParams):
    owner = "scenario 'tracking-ocp'"

    icebergs: int = param(5, "icebergs to track", DIMENSIONLESS, min=1, max=30)
    half_size_m: float = param(
        500.0, "half the side of the square area (Table 4.1)", "m", min=50.0, max=5000.0
    )
    speed_mps: float = fields.speed_mps(22.0)
    bank_deg: float = param(
        25.0,
        "bank angle of u_max = g/U tan(phi) (Table 4.1)",
        "deg",
        min=0.0,
        min_open=True,
        max=80.0,
    )
    fov_radius_m: float = fields.fov_radius_m(150.0)
    v_max_mps: float = fields.v_max_mps(0.2)
    p0_min_m2: float = param(
        100.0,
        "initial uncertainty p0 is drawn in [p0_min, p0_max] (Table 4.1)",
        "m^2",
        min=0.0,
        max=1e6,
    )
    p0_max_m2: float = param(
        300.0,
        "initial uncertainty p0 is drawn in [p0_min, p0_max] (Table 4.1)",
        "m^2",
        min=0.0,
        max=1e6,
    )
    q0_m2: float = param(
        1.0,
        "icebergs' random walk and the filter's process noise q0 (4.6a)",
        "m^2",
        min=0.0,
        max=1e6,
    )
    r_m2: float = param(
        5e3, "measurement noise r, R = r I (Table 4.1)", "m^2", min=0.0, min_open=True, max=1e9
    )
    k0: float = param(
        3.3e-5,
        "sensor kernel constant k0 of exp(-k0 d^2) (4.5b)",
        "1/m^2",
        min=0.0,
        min_open=True,
        max=1.0,
    )
    dt_s: float = fields.dt_s(0.1)
    sensor_period_s: float = fields.sensor_period_s(1.0)
    duration_s: float = fields.duration_s(300.0)
    estimate_rate_hz: float = fields.estimate_rate_hz(1.0)
    latitude_deg: float = fields.latitude_deg(69.65)
    longitude_deg: float = fields.longitude_deg(18.96)

    def validate(self) -> None:
        super().validate()
        fields.check_time_steps(
            self, self.dt_s, self.sensor_period_s, self.duration_s, self.estimate_rate_hz
        )
        if self.p0_min_m2 > self.p0_max_m2:
            self.fail(
                "p0_min_m2",
                f"must be at most p0_max_m2 ({self.p0_max_m2:g}), got {self.p0_min_m2:g}",
            )


def build(params: TrackingOcpScenarioParams, rng: np.random.Generator) -> World:
    p = params
    n, half, v_max = p.icebergs, p.half_size_m, p.v_max_mps
    truth = np.column_stack(
        [
            rng.uniform(-half, half, n),
            rng.uniform(-half, half, n),
            rng.uniform(-v_max, v_max, n),
            rng.uniform(-v_max, v_max, n),
        ]
    )
    p0 = rng.uniform(p.p0_min_m2, p.p0_max_m2, n)
    known = []
    for i in range(n):
        mean = truth[i].copy()
        mean[:2] += rng.normal(0.0, math.sqrt(p0[i]), 2)
        known.append(KnownTrack(i, mean, np.diag([p0[i], p0[i], 1e-4, 1e-4])))
    u_max = G_MPS2 / p.speed_mps * math.tan(math.radians(p.bank_deg))  # Table 4.1
    q = np.diag([p.q0_m2, p.q0_m2, 0.0, 0.0])
    return World(
        area=Area(-half, -half, half, half, wrap=False),
        origin=GeoOrigin(p.latitude_deg, p.longitude_deg, 0.0),
        dt_s=p.dt_s,
        duration_s=p.duration_s,
        uavs=(UavStart(0.0, -half, math.pi / 2),),
        speed_mps=p.speed_mps,
        max_turn_rate_rps=u_max,
        fov_radius_m=p.fov_radius_m,
        sensor_period_s=p.sensor_period_s,
        r=p.r_m2 * np.eye(2),
        q_truth=q,
        **fields.perception(p, q),
        v_range_mps=(-v_max, v_max),
        target_ids=tuple(range(n)),
        target_states=truth,
        known_tracks=tuple(known),
        use_probability_map=False,
        estimate_rate_hz=p.estimate_rate_hz,
        loiter_radius_m=1.2 * p.speed_mps / u_max,
        planner_params={
            "k0_per_m2": p.k0,
            "q0_m2": p.q0_m2,
            "r_m2": p.r_m2,
            "max_bank_deg": p.bank_deg,
        },
    )


SCENARIO = Scenario(
    name="tracking-ocp",
    description="Chapter 4 tracking case, Table 4.1: 1 UAV, N icebergs in a 1 km square",
    params_type=TrackingOcpScenarioParams,
    build=build,
    default_planner="tracking-ocp",
)
