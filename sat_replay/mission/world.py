"""The world a mission flies in: area, UAVs, sensor, noise, targets, observer settings.

Every source builds the observers from a :class:`World`: the simulator flies it, a replay
rebuilds it from a log's configuration, an imported flight derives it from the flight.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from sat_replay.errors import SatReplayError
from sat_replay.mission.limits import MAX_MAP_CELLS, MAX_STEPS
from sat_replay.models.sensor import SensorErrors
from sat_replay.observers.tracker import TrackerSettings
from sat_replay.types import Area, GeoOrigin, ObserverModel, ParamValue, Platform, SensorModel


class WorldError(SatReplayError):
    """A world that no mission can fly: a value no scenario's parameters allow."""


@dataclass(frozen=True)
class KnownTrack:
    """A track the mission starts with (the boat and Ny-Ålesund scenarios know their icebergs)."""

    target_id: int
    mean: np.ndarray
    covariance: np.ndarray


@dataclass(frozen=True)
class LateTarget:
    """A target that enters the mission at ``t_s`` (Ny-Ålesund's fifth iceberg at 100 s)."""

    t_s: float
    target_id: int
    state: np.ndarray
    known_covariance: np.ndarray | None = None


@dataclass(frozen=True)
class UavStart:
    x_m: float
    y_m: float
    heading_rad: float


@dataclass(frozen=True)
class World:
    """Everything the simulator and observers need, resolved from a scenario's parameters."""

    area: Area
    origin: GeoOrigin
    dt_s: float
    duration_s: float
    uavs: tuple[UavStart, ...]
    speed_mps: float
    max_turn_rate_rps: float
    fov_radius_m: float
    sensor_period_s: float
    r: np.ndarray
    q_truth: np.ndarray
    q_filter: np.ndarray
    v_range_mps: tuple[float, float]
    target_ids: tuple[int, ...]
    target_states: np.ndarray
    known_tracks: tuple[KnownTrack, ...] = ()
    late_targets: tuple[LateTarget, ...] = ()
    use_probability_map: bool = True
    k0_per_m2: float = 5e-4
    map_q: float = 0.01
    map_step_s: float = 0.5
    """The map (5.7) is integrated every ``map_step_s`` (a whole number of dt steps) with the
    UAV where it is then: its exponential-Euler step is exact for frozen coefficients, the UAV
    moves 11 m in 0.5 s against 200 m cells, and the map is 5x cheaper than at every dt."""
    nvp_probability: float = 0.85
    sensor_errors: SensorErrors = field(default_factory=SensorErrors)
    """Misses, false alarms, outliers and unlabelled detections (none: the thesis's sensor)."""
    tracker: TrackerSettings = field(default_factory=TrackerSettings)
    """Data association and track management for detections without identity."""
    estimate_rate_hz: float = 1.0
    loiter_radius_m: float = 130.0
    planner_params: Mapping[str, ParamValue] = field(default_factory=dict)
    """The scenario's suggestions for planner parameters (e.g. Table 5.1's eta_m, t_end_s),
    applied to the keys a planner's ``Params`` has; the user's ``--planner-param`` wins."""

    def __post_init__(self) -> None:
        """The last guard before a loop runs: every source builds its loop from a World, so a
        world that passes here is one whose work is bounded (steps, map cells) and whose
        numbers the observers accept. Scenarios check their parameters with messages of
        their own first; this catches what a caller builds by hand."""
        why = _world_problem(self)
        if why:
            raise WorldError(f"world: {why}")

    @property
    def platform(self) -> Platform:
        return Platform(self.speed_mps, self.max_turn_rate_rps)

    @property
    def sensor(self) -> SensorModel:
        r = tuple(float(v) for v in np.asarray(self.r, dtype=float).ravel())
        return SensorModel(self.fov_radius_m, self.sensor_period_s, (r[0], r[1], r[2], r[3]))

    def observer_model(self, n_objects: int) -> ObserverModel:
        """The observers' model as the estimator builds it from this world (Q_k = dt Q)."""
        return ObserverModel(
            q=tuple(float(v) for v in np.asarray(self.q_filter, dtype=float).ravel()),
            dt_s=self.dt_s,
            nvp_probability=self.nvp_probability,
            k0_per_m2=self.k0_per_m2,
            map_q_per_s=self.map_q,
            n_objects=n_objects,
        )


def _world_problem(w: World) -> str:
    # duration_s = +inf is a live mission recorded until stopped: it keeps no per-step arrays
    if not (_positive(w.dt_s) and w.duration_s >= 0):  # also refuses NaN
        return f"dt_s must be > 0 and duration_s >= 0, got {w.dt_s!r} and {w.duration_s!r}"
    if math.isfinite(w.duration_s) and w.duration_s / w.dt_s > MAX_STEPS:
        return (
            f"duration_s / dt_s must be at most {MAX_STEPS} steps, got "
            f"{w.duration_s:g} / {w.dt_s:g}"
        )
    for name in ("speed_mps", "max_turn_rate_rps", "fov_radius_m", "sensor_period_s"):
        if not _positive(getattr(w, name)):
            return f"{name} must be a positive number, got {getattr(w, name)!r}"
    if not (_positive(w.estimate_rate_hz) and _positive(w.map_step_s)):
        return "estimate_rate_hz and map_step_s must be positive numbers"
    a = w.area
    if not all(map(math.isfinite, (a.x_min_m, a.y_min_m, a.x_max_m, a.y_max_m))) or not (
        a.width_m > 0 and a.height_m > 0
    ):
        return f"the area must be a finite rectangle of positive size, got {a}"
    cells = (a.width_m / w.fov_radius_m) * (a.height_m / w.fov_radius_m)  # float: no overflow
    if w.use_probability_map and cells > MAX_MAP_CELLS:
        return (
            f"the probability map of {a.width_m:.0f} x {a.height_m:.0f} m in cells of "
            f"{w.fov_radius_m:g} m would have {cells:.3g} cells (at most {MAX_MAP_CELLS})"
        )
    noise = (w.r, w.q_truth, w.q_filter, w.target_states)
    if not all(np.all(np.isfinite(np.asarray(m, dtype=float))) for m in noise):
        return "R, Q and the targets' states must be finite"
    if np.linalg.eigvalsh(np.asarray(w.r, dtype=float)).min() <= 0:
        return "the measurement noise R must be positive definite (5.3)"
    return ""


def _positive(x: float) -> bool:
    return math.isfinite(x) and x > 0


def rng_stream(seed: int, stream: str) -> np.random.Generator:
    """An independent generator per named stream, so the world's draws (targets, noise) never
    depend on what the planner draws, and vice versa."""
    streams = {
        "world": 1,
        "target_noise": 2,
        "sensor_noise": 3,
        "planner": 4,
        "estimates": 5,
        "detection": 6,
        "clutter": 7,
    }
    return np.random.default_rng([seed, streams[stream]])
