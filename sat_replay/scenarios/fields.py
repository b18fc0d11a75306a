"""Parameter fields every scenario has (UAV, sensor, time steps, geodetic origin), each with its
range written once, and the checks that join them."""

from __future__ import annotations

import math
from typing import Any

from sat_replay.mission.world import MAX_STEPS
from sat_replay.params import DIMENSIONLESS, Params, param

MAX_DURATION_S = 86400.0
"""A day of mission: the loop keeps per-step data, so the length is bounded."""
MAX_SEED = 2**63 - 1
"""Seeds are non-negative (numpy's seed sequences take no sign) and fit 64 bits."""


def speed_mps(default: float) -> Any:
    return param(default, "UAV airspeed U", "m/s", min=0.0, min_open=True, max=100.0)


def turn_radius_m(default: float) -> Any:
    return param(default, "UAV minimum turn radius (1.3)", "m", min=0.0, min_open=True, max=5000.0)


def fov_radius_m(default: float) -> Any:
    return param(
        default,
        "radius of the sensor's circular field of view",
        "m",
        min=0.0,
        min_open=True,
        max=5000.0,
    )


def v_max_mps(default: float) -> Any:
    return param(
        default, "targets' velocities are drawn uniform in +-v_max", "m/s", min=0.0, max=50.0
    )


def dt_s(default: float) -> Any:
    return param(default, "simulation step", "s", min=0.0, min_open=True, max=1.0)


def sensor_period_s(default: float) -> Any:
    return param(default, "time between sensor scans", "s", min=0.0, min_open=True, max=60.0)


def duration_s(default: float) -> Any:
    return param(default, "mission length T", "s", min=0.0, min_open=True, max=MAX_DURATION_S)


def estimate_rate_hz(default: float) -> Any:
    return param(
        default,
        "rate of recorded estimates and of the score's samples",
        "Hz",
        min=0.0,
        min_open=True,
        max=10.0,
    )


def latitude_deg(default: float) -> Any:
    return param(
        default, "latitude of the local frame's origin (WGS-84)", "deg", min=-90.0, max=90.0
    )


def longitude_deg(default: float) -> Any:
    return param(
        default, "longitude of the local frame's origin (WGS-84)", "deg", min=-180.0, max=180.0
    )


def seed(default: int = 0) -> Any:
    return param(default, "world seed (same seed, same log)", DIMENSIONLESS, min=0, max=MAX_SEED)


def altitude_m(default: float) -> Any:
    return param(
        default,
        "altitude of the local frame's origin (WGS-84), from below the lowest to above the "
        "highest ground",
        "m",
        min=-1000.0,
        max=10000.0,
    )


def check_time_steps(
    params: Params, dt_s: float, sensor_period_s: float, duration_s: float, estimate_rate_hz: float
) -> None:
    """The sensor scans, the estimates and the mission end fall on whole steps: none of them
    can be shorter than one step, and a mission has at most ``MAX_STEPS`` of them."""
    if sensor_period_s < dt_s:
        params.fail(
            "sensor_period_s", f"must be at least dt_s ({dt_s:g} s), got {sensor_period_s:g}"
        )
    if duration_s < dt_s:
        params.fail("duration_s", f"must be at least dt_s ({dt_s:g} s), got {duration_s:g}")
    if math.isfinite(duration_s) and duration_s / dt_s > MAX_STEPS:  # +inf: a live flight
        params.fail(
            "dt_s",
            f"must be at least duration_s / {MAX_STEPS} ({duration_s / MAX_STEPS:g} s for "
            f"duration_s {duration_s:g} s: at most {MAX_STEPS} steps), got {dt_s:g}",
        )
    if estimate_rate_hz * dt_s > 1.0 + 1e-9:
        params.fail(
            "estimate_rate_hz",
            f"must be at most 1 / dt_s ({1.0 / dt_s:g} Hz), got {estimate_rate_hz:g}",
        )
