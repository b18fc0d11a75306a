"""Parameter fields every scenario has (UAV, sensor, time steps, geodetic origin), each with its
range written once, and the checks that join them."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from sat_replay.mission.limits import MAX_STEPS
from sat_replay.types import ASSOCIATIONS

if TYPE_CHECKING:
    import numpy as np

    from sat_replay.models.sensor import SensorErrors
    from sat_replay.observers.tracker import TrackerSettings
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


Q_SOURCES = ("scenario", "params")


def _q_entry(entry: str, unit: str, diagonal: bool = False) -> Any:
    return param(
        0.0,
        f"entry ({entry}) of the filters' Q when q_source=params",
        unit,
        min=0.0 if diagonal else -100.0,
        max=100.0,
    )


@dataclass(frozen=True)
class PerceptionParams(Params):
    """The sensor's errors, the tracker's rules and the filters' process noise, which every
    scenario has: the defaults are the thesis's sensor (every target in the FOV detected, no
    false alarms, identities known) and the scenario's own Q."""

    p_detect: float = param(
        1.0,
        "probability of detecting a target at the FOV centre",
        DIMENSIONLESS,
        min=0.0,
        min_open=True,
        max=1.0,
    )
    detect_edge_falloff: float = param(
        0.0,
        "fraction of p_detect lost at the FOV edge (quadratic in the distance)",
        DIMENSIONLESS,
        min=0.0,
        max=1.0,
        max_open=True,
    )
    clutter_per_scan: float = param(
        0.0,
        "mean number of false alarms per scan (Poisson, uniform in the FOV)",
        "1/scan",
        min=0.0,
        max=1000.0,
    )
    outlier_probability: float = param(
        0.0, "probability that a detection is an outlier", DIMENSIONLESS, min=0.0, max=1.0
    )
    outlier_scale: float = param(
        10.0,
        "an outlier's noise, in multiples of the measurement noise",
        DIMENSIONLESS,
        min=1.0,
        max=1000.0,
    )
    labelled: bool = param(True, "detections carry their target's identity (5.3)")
    association: str = param(
        "gnn", "data association of unlabelled detections", choices=ASSOCIATIONS
    )
    gate_probability: float = param(
        0.99,
        "chi-square gate: probability of keeping a true detection",
        DIMENSIONLESS,
        min=0.0,
        min_open=True,
        max=1.0,
        max_open=True,
    )
    confirm_hits: int = param(
        3, "M of the M-of-N rule: hits that confirm a track", DIMENSIONLESS, min=2, max=62
    )
    confirm_window: int = param(
        5, "N of the M-of-N rule: scans a tentative track has", DIMENSIONLESS, min=1, max=62
    )
    delete_misses: int = param(
        6,
        "consecutive misses in the FOV that delete a confirmed track",
        DIMENSIONLESS,
        min=1,
        max=100000,
    )
    delete_trace_m2: float = param(
        1e6,
        "position covariance trace that deletes a track (lost)",
        "m^2",
        min=0.0,
        min_open=True,
        max=1e12,
    )
    q_source: str = param(
        "scenario",
        "the filters' process noise Q (5.1): the scenario's, or the q_* parameters",
        choices=Q_SOURCES,
    )
    q_xx: float = _q_entry("x, x", "m^2/s", diagonal=True)
    q_xy: float = _q_entry("x, y", "m^2/s")
    q_xvx: float = _q_entry("x, vx", "m^2/s^2")
    q_xvy: float = _q_entry("x, vy", "m^2/s^2")
    q_yy: float = _q_entry("y, y", "m^2/s", diagonal=True)
    q_yvx: float = _q_entry("y, vx", "m^2/s^2")
    q_yvy: float = _q_entry("y, vy", "m^2/s^2")
    q_vxvx: float = _q_entry("vx, vx", "m^2/s^3", diagonal=True)
    q_vxvy: float = _q_entry("vx, vy", "m^2/s^3")
    q_vyvy: float = _q_entry("vy, vy", "m^2/s^3", diagonal=True)
    q_filter_scale: float = param(
        1.0, "factor on the filters' Q", DIMENSIONLESS, min=0.0, min_open=True, max=1e6
    )

    def validate(self) -> None:
        if self.confirm_hits > self.confirm_window:
            self.fail(
                "confirm_hits",
                f"must be at most confirm_window ({self.confirm_window}), got {self.confirm_hits}",
            )
        if self.q_source == "params":
            import numpy as np

            q = q_of_entries(self)
            if np.linalg.eigvalsh(q).min() < -1e-12 * max(1e-300, float(np.abs(q).max())):
                self.fail("q_xx", "and the other q_* must make a positive semi-definite Q")


Q_KEYS = (
    ("q_xx", "q_xy", "q_xvx", "q_xvy"),
    ("q_xy", "q_yy", "q_yvx", "q_yvy"),
    ("q_xvx", "q_yvx", "q_vxvx", "q_vxvy"),
    ("q_xvy", "q_yvy", "q_vxvy", "q_vyvy"),
)
"""The keys of Q's entries, row by row (Q is symmetric: each off-diagonal key twice)."""


def q_of_entries(p: PerceptionParams) -> np.ndarray:
    import numpy as np

    return np.array([[float(getattr(p, key)) for key in row] for row in Q_KEYS])


def q_assignments(q: np.ndarray) -> list[str]:
    """The ``--set`` assignments that make the filters use ``q``."""
    out = ["q_source=params"]
    seen = set()
    for i, row in enumerate(Q_KEYS):
        for j, key in enumerate(row):
            if key not in seen:
                seen.add(key)
                out.append(f"{key}={0.5 * (q[i, j] + q[j, i]):.6g}")
    return out


def sensor_errors(p: PerceptionParams) -> SensorErrors:
    from sat_replay.models.sensor import SensorErrors

    return SensorErrors(
        p_detect=p.p_detect,
        edge_falloff=p.detect_edge_falloff,
        clutter_per_scan=p.clutter_per_scan,
        outlier_probability=p.outlier_probability,
        outlier_scale=p.outlier_scale,
        labelled=p.labelled,
    )


def tracker(p: PerceptionParams) -> TrackerSettings:
    """The tracker's rules; it assumes the sensor's p_detect and clutter (JPDA's weights)."""
    from sat_replay.observers.tracker import TrackerSettings

    return TrackerSettings(
        association=p.association,
        gate_probability=p.gate_probability,
        confirm_hits=p.confirm_hits,
        confirm_window=p.confirm_window,
        delete_misses=p.delete_misses,
        delete_trace_m2=p.delete_trace_m2,
        p_detect=p.p_detect,
        clutter_per_scan=p.clutter_per_scan,
    )


def q_filter(p: PerceptionParams, scenario_q: np.ndarray) -> np.ndarray:
    """The filters' Q: the q_* entries or the scenario's, times ``q_filter_scale``."""
    import numpy as np

    q = q_of_entries(p) if p.q_source == "params" else np.asarray(scenario_q, dtype=float)
    return q if p.q_filter_scale == 1.0 else p.q_filter_scale * q


def perception(p: PerceptionParams, scenario_q: np.ndarray) -> dict[str, Any]:
    """The World arguments the perception parameters set."""
    return {
        "sensor_errors": sensor_errors(p),
        "tracker": tracker(p),
        "q_filter": q_filter(p, scenario_q),
    }
