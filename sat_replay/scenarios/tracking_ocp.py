"""``tracking-ocp``: the chapter 4 tracking case, Table 4.1.

One UAV from z0 = (0, -500, pi/2) at 22 m/s with u_max = g/U tan(25 deg) (about 0.208 rad/s, the
105.8 m turn radius of Table 5.1; ERRATA); N icebergs with xi0 uniform in [-500, 500] m,
v uniform in [-0.2, 0.2] m/s, initial uncertainty p0 uniform in [100, 300] m^2, q0 = 1 m^2,
r = 5e3 m^2, k0 = 3.3e-5; the area is +-500 m.

Choices: the icebergs' truth follows (4.6a), a position random walk of density q0 per axis on top
of the constant drift, and the tracks start at the truth plus an N(0, p0 I) error with covariance
p0 I (p of (4.5a) is a per-axis variance). The simulated sensor is a circular FOV of 150 m (where
the kernel exp(-k0 d^2) of (4.5b) falls to a half), measuring at 1 Hz with R = r I.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from sat_replay.mission.world import KnownTrack, UavStart, World
from sat_replay.scenarios.base import Scenario, require
from sat_replay.types import Area, GeoOrigin, ParamValue

G_MPS2 = 9.81

DEFAULTS: dict[str, ParamValue] = {
    "icebergs": 5,
    "half_size_m": 500.0,
    "speed_mps": 22.0,
    "bank_deg": 25.0,
    "fov_radius_m": 150.0,
    "v_max_mps": 0.2,
    "p0_min_m2": 100.0,
    "p0_max_m2": 300.0,
    "q0_m2": 1.0,
    "r_m2": 5e3,
    "k0": 3.3e-5,
    "dt_s": 0.1,
    "sensor_period_s": 1.0,
    "duration_s": 300.0,
    "estimate_rate_hz": 1.0,
    "latitude_deg": 69.65,
    "longitude_deg": 18.96,
}


def build(params: Mapping[str, ParamValue], rng: np.random.Generator) -> World:
    n = int(params["icebergs"])
    half = float(params["half_size_m"])
    require(1 <= n <= 30, "icebergs", "must be between 1 and 30")
    v_max = float(params["v_max_mps"])
    truth = np.column_stack(
        [
            rng.uniform(-half, half, n),
            rng.uniform(-half, half, n),
            rng.uniform(-v_max, v_max, n),
            rng.uniform(-v_max, v_max, n),
        ]
    )
    p0 = rng.uniform(float(params["p0_min_m2"]), float(params["p0_max_m2"]), n)
    known = []
    for i in range(n):
        mean = truth[i].copy()
        mean[:2] += rng.normal(0.0, math.sqrt(p0[i]), 2)
        known.append(KnownTrack(i, mean, np.diag([p0[i], p0[i], 1e-4, 1e-4])))
    q0 = float(params["q0_m2"])
    speed = float(params["speed_mps"])
    u_max = G_MPS2 / speed * math.tan(math.radians(float(params["bank_deg"])))  # Table 4.1
    q = np.diag([q0, q0, 0.0, 0.0])
    return World(
        area=Area(-half, -half, half, half, wrap=False),
        origin=GeoOrigin(float(params["latitude_deg"]), float(params["longitude_deg"]), 0.0),
        dt_s=float(params["dt_s"]),
        duration_s=float(params["duration_s"]),
        uavs=(UavStart(0.0, -half, math.pi / 2),),
        speed_mps=speed,
        max_turn_rate_rps=u_max,
        fov_radius_m=float(params["fov_radius_m"]),
        sensor_period_s=float(params["sensor_period_s"]),
        r=float(params["r_m2"]) * np.eye(2),
        q_truth=q,
        q_filter=q,
        v_range_mps=(-v_max, v_max),
        target_ids=tuple(range(n)),
        target_states=truth,
        known_tracks=tuple(known),
        use_probability_map=False,
        estimate_rate_hz=float(params["estimate_rate_hz"]),
        loiter_radius_m=1.2 * speed / u_max,
        planner_params={
            "k0": float(params["k0"]),
            "q0_m2": q0,
            "r_m2": float(params["r_m2"]),
            "turn_radius_m": speed / u_max,
            "fov_radius_m": float(params["fov_radius_m"]),
        },
    )


SCENARIO = Scenario(
    name="tracking-ocp",
    description="Chapter 4 tracking case, Table 4.1: 1 UAV, N icebergs in a 1 km square",
    defaults=DEFAULTS,
    build=build,
    default_planner="tracking-ocp",
)
