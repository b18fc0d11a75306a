"""Synthetic missions for the tests, the benchmarks and the views: every message type of a
mission log, in time order, from a few knobs.

A mission has the topics and rates of a simulated ``sat`` mission: each UAV's state and its
detections every ``dt_s``, the truth every ``truth_period_s``, tracks, grid and NVP every
``estimate_period_s``, a plan (four stages, two objective terms) and a replan event every
``replan_s``, an event at each target's first detection. It has none of the physics: the UAVs
fly one lawnmower circuit (lanes two FOV radii apart, inset one), spread evenly along it; the
targets drift in straight lines over the periodic area, target 0 starting under UAV 0, so every
mission detects from its first step; a UAV detects the targets within its FOV radius (2 m
noise); the tracks are those of the targets detected so far, the truth plus an error growing
with the time since the last detection; the probability map decays near the UAVs; every second
plan stopped at its time limit, with a NaN objective. Use it to exercise the log, the views and
the benchmarks, never to judge a planner. The same knobs give the same objects.

Named missions: :data:`SMALL` (the log tests' sample; also the defaults), :data:`SAT_LIKE`
(the views: the area and target count of Table 5.1), :data:`BENCH_LOG` (``tools/bench_log``:
30 minutes as the mission loop records them, the truth at the estimate times).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from sat_replay.log import MissionWriter
from sat_replay.types import (
    Detection,
    DetectionSet,
    Event,
    GeoOrigin,
    MissionConfig,
    NvpSet,
    NvpWindow,
    Plan,
    PlanStage,
    ProbabilityGrid,
    SolverStats,
    TargetTruth,
    TrackEstimate,
    TrackSet,
    TruthSet,
    UavPlan,
    UavState,
    Waypoint,
)

DETECTION_NOISE_M = 2.0
TARGET_SPEED_MPS = 3.0
"""Largest target velocity component, m/s."""


@dataclass(frozen=True)
class SyntheticMission:
    """The knobs of a synthetic mission (units in the names); the defaults are :data:`SMALL`."""

    duration_s: float = 20.0
    dt_s: float = 0.1
    truth_period_s: float = 0.1
    estimate_period_s: float = 1.0
    replan_s: float = 10.0
    uavs: int = 1
    targets: int = 4
    area_x_m: float = 1400.0
    area_y_m: float = 800.0
    cell_size_m: float = 200.0
    fov_radius_m: float = 200.0
    speed_mps: float = 22.0
    path_points: int = 20
    """Points of each plan's path (at least its corners: the UAV and the waypoints)."""
    nvp_horizon_s: float = 180.0
    seed: int = 0
    origin: GeoOrigin = field(default_factory=lambda: GeoOrigin(63.4305, 10.3951, 12.0))

    @property
    def grid_shape(self) -> tuple[int, int]:
        """(ny, nx) cells of the probability grid."""
        return int(self.area_y_m // self.cell_size_m), int(self.area_x_m // self.cell_size_m)

    def config(self, **changes: Any) -> MissionConfig:
        """The mission's configuration, with ``changes`` to its fields."""
        values: dict[str, Any] = {
            "scenario": "sat",
            "seed": self.seed,
            "duration_s": self.duration_s,
            "planner": "sat",
            "planner_version": "1.2.0",
            "origin": self.origin,
            "params": {
                "area_x": self.area_x_m,
                "area_y": self.area_y_m,
                "fov_radius_m": self.fov_radius_m,
                "speed_mps": self.speed_mps,
                "dt_s": self.dt_s,
                "wrap": True,
                "objects": self.targets,
            },
            "planner_params": {"horizon_s": 100.0, "solver": "ipopt"},
            "software": {"sat_replay": "0.1.0"},
            "provenance": {"host": "test"},
        }
        values.update(changes)
        return MissionConfig(**values)

    def objects(self) -> list[Any]:
        """The mission's domain objects in time order (the writer's typed-method order)."""
        return _Generator(self).run()


SMALL = SyntheticMission()
"""The log tests' sample: 20 s, one UAV, four targets on 1400 x 800 m, a plan every 10 s (the
second with a NaN objective): 200 states, 200 detection and truth sets, 20 tracks, grids and NVP
sets, 2 plans."""
SAT_LIKE = SyntheticMission(
    duration_s=300.0, replan_s=40.0, targets=5, area_x_m=2000.0, area_y_m=1600.0, seed=7
)
"""The views' mission: the ``sat`` area and rates, five targets."""
BENCH_LOG = SyntheticMission(
    duration_s=1800.0,
    truth_period_s=1.0,
    replan_s=40.0,
    targets=10,
    area_x_m=2000.0,
    area_y_m=1600.0,
    path_points=200,
    seed=7,
    origin=GeoOrigin(63.44, 10.40, 0.0),
)
"""``tools/bench_log``'s 30 minutes: ten targets, an 80-cell grid, 200-point plan paths, the
truth at the estimate times as the mission loop records it."""


def write_mission(
    path: str | Path,
    mission: SyntheticMission = SMALL,
    objects: list[Any] | None = None,
    **writer_options: Any,
) -> list[Any]:
    """Write ``objects`` (by default the mission's) under the mission's configuration to
    ``path`` with :class:`MissionWriter` (``writer_options`` passed on); returns them."""
    objects = mission.objects() if objects is None else objects
    with MissionWriter(path, mission.config(), **writer_options) as writer:
        writer.write_all(objects)
    return objects


class _Generator:
    """One pass over the mission's steps, keeping each target's last detection time (-inf
    before its first) and the probability map."""

    def __init__(self, m: SyntheticMission) -> None:
        self.m = m
        self.rng = np.random.default_rng(m.seed)
        self.circuit = _circuit(m)
        self.size = np.array([m.area_x_m, m.area_y_m])
        start = self.rng.uniform(0.0, 1.0, (m.targets, 2)) * self.size
        start[0] = self.circuit[0]  # under UAV 0 at t = 0
        self.start = start
        self.velocity = self.rng.uniform(-TARGET_SPEED_MPS, TARGET_SPEED_MPS, (m.targets, 2))
        self.last_seen = np.full(m.targets, -np.inf)
        self.grid = np.full(m.grid_shape, 0.5)
        ny, nx = m.grid_shape
        cells = np.stack(np.meshgrid(np.arange(nx), np.arange(ny)), -1) + 0.5
        self.centres = cells * m.cell_size_m
        self.plans = 0
        self.out: list[Any] = []

    def run(self) -> list[Any]:
        m = self.m
        every = {
            name: max(1, round(period / m.dt_s))
            for name, period in (
                ("truth", m.truth_period_s),
                ("estimate", m.estimate_period_s),
                ("plan", m.replan_s),
            )
        }
        for k in range(round(m.duration_s / m.dt_s)):
            t = round(k * m.dt_s, 9)
            poses = _uav_poses(m, self.circuit, t)
            pos = (self.start + self.velocity * t) % self.size
            self.out += [UavState(u, t, x, y, h, m.speed_mps) for u, (x, y, h) in enumerate(poses)]
            self._detect(t, poses, pos)
            if k % every["truth"] == 0:
                self.out.append(TruthSet(t, self._truth(pos)))
            if k % every["estimate"] == 0:
                self._estimate(t, poses, pos)
            if k % every["plan"] == 0:
                self._plan(t, poses[0], pos)
        return self.out

    def _detect(self, t: float, poses: list[tuple[float, float, float]], pos: np.ndarray) -> None:
        first: list[int] = []
        for u, (x, y, _) in enumerate(poses):
            d = pos - (x, y)
            d -= self.size * np.round(d / self.size)  # periodic distance (5.7.1)
            seen = np.flatnonzero(np.hypot(d[:, 0], d[:, 1]) <= self.m.fov_radius_m)
            noise = self.rng.normal(0.0, DETECTION_NOISE_M, (len(seen), 2))
            detections = tuple(
                Detection(int(i), float(pos[i, 0] + e[0]), float(pos[i, 1] + e[1]))
                for i, e in zip(seen, noise, strict=True)
            )
            self.out.append(DetectionSet(t, u, detections))
            first += [int(i) for i in seen if not np.isfinite(self.last_seen[i])]
            self.last_seen[seen] = t
        for i in sorted(set(first)):
            self.out.append(Event(t, "target_detected", f"target {i} first detected"))

    def _truth(self, pos: np.ndarray) -> tuple[TargetTruth, ...]:
        return tuple(
            TargetTruth(i, float(p[0]), float(p[1]), float(v[0]), float(v[1]))
            for i, (p, v) in enumerate(zip(pos, self.velocity, strict=True))
        )

    def _estimate(self, t: float, poses: list[tuple[float, float, float]], pos: np.ndarray) -> None:
        m = self.m
        for x, y, _ in poses:
            dist2 = np.sum((self.centres - (x, y)) ** 2, axis=-1)
            self.grid *= 1.0 - np.exp(-5e-5 * dist2)
        self.grid = np.clip(self.grid + 0.002, 0.0, 1.0)
        tracks, windows = [], []
        for i in np.flatnonzero(np.isfinite(self.last_seen)):
            age = t - float(self.last_seen[i])
            sx, sy, rho = 3.0 + 1.5 * age, 3.0 + 0.8 * age, 0.6 * math.tanh(age / 30.0)
            err = self.rng.normal(0.0, 0.5, 2) * (sx, sy)
            cov = np.diag([sx * sx, sy * sy, 0.1 + 0.01 * age, 0.1 + 0.01 * age])
            cov[0, 1] = cov[1, 0] = rho * sx * sy
            v = self.velocity[i]
            mean = (float(pos[i, 0] + err[0]), float(pos[i, 1] + err[1]), float(v[0]), float(v[1]))
            tracks.append(TrackEstimate(int(i), mean, tuple(cov.ravel().tolist()), age))
            nvp = max(0.0, m.nvp_horizon_s - age)
            windows.append(NvpWindow(int(i), nvp, t + nvp, 0.85))
        self.out.append(TrackSet(t, tuple(tracks)))
        ny, nx = self.grid.shape
        cells = tuple(self.grid.ravel().tolist())
        self.out.append(ProbabilityGrid(t, 0.0, 0.0, m.cell_size_m, nx, ny, cells))
        self.out.append(NvpSet(t, tuple(windows)))

    def _plan(self, t: float, pose: tuple[float, float, float], pos: np.ndarray) -> None:
        """Visit the known targets, the longest unseen first, then loiter at the centre."""
        m = self.m
        known = np.flatnonzero(np.isfinite(self.last_seen))
        order = tuple(int(i) for i in known[np.argsort(self.last_seen[known], kind="stable")])
        waypoints = [Waypoint(float(pos[i, 0]), float(pos[i, 1]), 0.0, i) for i in order]
        waypoints.append(Waypoint(m.area_x_m / 2, m.area_y_m / 2, 30.0))
        corners = np.array([pose[:2], *((w.x_m, w.y_m) for w in waypoints)])
        path = _densified(corners, m.path_points)
        length = float(np.sum(np.hypot(*np.diff(corners, axis=0).T)))
        wall = float(self.rng.uniform(0.05, 0.5))
        if self.plans % 2 == 0:
            stats = SolverStats("optimal", length, wall, 10, 0.0)
        else:
            stats = SolverStats("time_limit", math.nan, wall, 40, math.nan, "time limit")
        cycle = (*_points(corners), _points(corners)[0])
        stages = (
            PlanStage("mpctsp", cycle, order, SolverStats("optimal", length, wall * 0.6, 10)),
            PlanStage("traversal", path, (), SolverStats("heuristic", 2.0, wall * 0.1)),
            PlanStage("trail", path[:2], (), SolverStats("heuristic", 3.0, wall * 0.1)),
            PlanStage("ocp", path[:2], (), SolverStats("time_limit", math.nan, wall * 0.2, 30)),
        )
        terms = (("F1", length), ("F2", -float(len(order))))
        uav = UavPlan(0, tuple(waypoints), path, order)
        self.out.append(Plan(t, "sat", "1.2.0", (uav,), stats, stages, terms))
        self.out.append(Event(t, "replan", f"plan with {len(order)} targets", "info"))
        self.plans += 1


def _circuit(m: SyntheticMission) -> np.ndarray:
    """Closed lawnmower circuit (k, 2), lanes two FOV radii apart, inset one FOV radius."""
    x0, x1 = m.fov_radius_m, m.area_x_m - m.fov_radius_m
    ys = np.arange(m.fov_radius_m, m.area_y_m, 2 * m.fov_radius_m)
    points: list[tuple[float, float]] = []
    for i, y in enumerate(ys):
        a, b = (x0, x1) if i % 2 == 0 else (x1, x0)
        points += [(a, float(y)), (b, float(y))]
    points.append(points[0])
    return np.asarray(points, dtype=float)


def _uav_poses(
    m: SyntheticMission, circuit: np.ndarray, t: float
) -> list[tuple[float, float, float]]:
    """(x, y, heading) of each UAV at ``t``: constant speed along the circuit, UAV u a u-th of
    the circuit ahead of UAV 0."""
    legs = np.diff(circuit, axis=0)
    lengths = np.hypot(legs[:, 0], legs[:, 1])
    cum = np.concatenate([[0.0], np.cumsum(lengths)])
    poses = []
    for u in range(m.uavs):
        s = (m.speed_mps * t + cum[-1] * u / m.uavs) % cum[-1]
        leg = min(int(np.searchsorted(cum, s, side="right")) - 1, len(legs) - 1)
        x, y = circuit[leg] + (s - cum[leg]) / lengths[leg] * legs[leg]
        poses.append((float(x), float(y), math.atan2(legs[leg, 1], legs[leg, 0])))
    return poses


def _densified(corners: np.ndarray, n: int) -> tuple[tuple[float, float], ...]:
    """The polyline through ``corners`` with points added evenly along its legs (by length), ``n``
    in all, or just the corners when they are as many: every corner stays a point of the path
    (the views measure a waypoint's distance along the path)."""
    lengths = np.hypot(*np.diff(corners, axis=0).T)
    extra = max(0, n - len(corners))
    share = extra * lengths / max(float(lengths.sum()), 1e-9)
    counts = np.floor(share).astype(int)
    counts[np.argsort(counts - share, kind="stable")[: extra - int(counts.sum())]] += 1
    points = [corners[0]]
    for a, b, k in zip(corners[:-1], corners[1:], counts, strict=True):
        fractions = np.arange(1, k + 1) / (k + 1)  # k points inside the leg
        points += [*(a + fractions[:, None] * (b - a)), b]
    return _points(np.array(points))


def _points(xy: np.ndarray) -> tuple[tuple[float, float], ...]:
    return tuple((float(x), float(y)) for x, y in xy)
