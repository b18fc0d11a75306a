"""A synthetic ``sat``-like mission log, for the tests and the benchmark of the views.

It has the topics and message rates of a simulated ``sat`` mission (UAV state, truth and
detections every ``dt_s``; tracks, grid and NVP once a second; a plan every ``replan_s``; events
at each replan and at each first detection) but none of its physics: the UAV flies a fixed
lawnmower circuit, the targets drift in straight lines over the periodic area, the "tracks" are
the truth plus an error that grows with the time since the last detection, and the "probability
map" is a simple decay near the UAV. Use it to exercise a viewer, never to judge a planner.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sat_replay.log.writer import MissionWriter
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


@dataclass(frozen=True)
class SampleMission:
    """Parameters of the synthetic mission (units in the names)."""

    duration_s: float = 300.0
    dt_s: float = 0.1
    estimate_period_s: float = 1.0
    replan_s: float = 40.0
    area_x_m: float = 2000.0
    area_y_m: float = 1600.0
    cell_size_m: float = 200.0
    objects: int = 5
    speed_mps: float = 22.0
    fov_radius_m: float = 200.0
    nvp_horizon_s: float = 180.0
    seed: int = 7

    def config(self) -> MissionConfig:
        return MissionConfig(
            scenario="sat",
            seed=self.seed,
            duration_s=self.duration_s,
            planner="synthetic",
            planner_version="0",
            origin=GeoOrigin(71.29, 22.30, 0.0),
            params={
                "area_x": self.area_x_m,
                "area_y": self.area_y_m,
                "fov_radius_m": self.fov_radius_m,
                "speed_mps": self.speed_mps,
                "dt_s": self.dt_s,
                "wrap": True,
            },
            source="simulation",
        )


def _circuit(m: SampleMission) -> np.ndarray:
    """Closed lawnmower circuit (k, 2), lanes two FOV radii apart, inset one FOV radius."""
    x0, x1 = m.fov_radius_m, m.area_x_m - m.fov_radius_m
    ys = np.arange(m.fov_radius_m, m.area_y_m, 2 * m.fov_radius_m)
    points = []
    for i, y in enumerate(ys):
        a, b = (x0, x1) if i % 2 == 0 else (x1, x0)
        points += [(a, y), (b, y)]
    points.append(points[0])
    return np.asarray(points, dtype=float)


def _uav_states(m: SampleMission, times_s: np.ndarray) -> np.ndarray:
    """(n, 3) x, y, heading of a UAV flying the circuit at constant speed."""
    circuit = _circuit(m)
    legs = np.diff(circuit, axis=0)
    lengths = np.hypot(legs[:, 0], legs[:, 1])
    cum = np.concatenate([[0.0], np.cumsum(lengths)])
    s = (m.speed_mps * times_s) % cum[-1]
    leg = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(legs) - 1)
    frac = (s - cum[leg]) / lengths[leg]
    xy = circuit[leg] + frac[:, None] * legs[leg]
    heading = np.arctan2(legs[leg, 1], legs[leg, 0])
    return np.column_stack([xy, heading])


def write_sample_log(path: str | Path, mission: SampleMission | None = None) -> SampleMission:
    """Write the synthetic mission log to ``path``; returns the parameters used."""
    m = mission or SampleMission()
    rng = np.random.default_rng(m.seed)
    steps = round(m.duration_s / m.dt_s) + 1
    times = np.round(np.arange(steps) * m.dt_s, 9)
    uav = _uav_states(m, times)
    start = np.column_stack(
        [rng.uniform(0, m.area_x_m, m.objects), rng.uniform(0, m.area_y_m, m.objects)]
    )
    vel = rng.uniform(-3.0, 3.0, (m.objects, 2))
    size = np.array([m.area_x_m, m.area_y_m])
    nx, ny = int(m.area_x_m // m.cell_size_m), int(m.area_y_m // m.cell_size_m)
    grid = np.full((ny, nx), 0.5)
    centres = (np.stack(np.meshgrid(np.arange(nx), np.arange(ny)), -1) + 0.5) * m.cell_size_m
    last_seen = np.full(m.objects, -np.inf)
    every_estimate = round(m.estimate_period_s / m.dt_s)
    every_plan = round(m.replan_s / m.dt_s)
    with MissionWriter(path, m.config(), write_foxglove_grid=False) as writer:
        for k, t in enumerate(times):
            t = float(t)
            x, y, h = uav[k]
            writer.write_uav_state(UavState(0, t, float(x), float(y), float(h), m.speed_mps))
            pos = (start + vel * t) % size
            writer.write_truth(
                TruthSet(
                    t,
                    tuple(
                        TargetTruth(i, float(p[0]), float(p[1]), float(v[0]), float(v[1]))
                        for i, (p, v) in enumerate(zip(pos, vel, strict=True))
                    ),
                )
            )
            d = pos - np.array([x, y])
            d -= size * np.round(d / size)  # periodic distance (5.7.1)
            seen = np.hypot(d[:, 0], d[:, 1]) <= m.fov_radius_m
            for i in np.flatnonzero(seen & ~np.isfinite(last_seen)):
                writer.write_event(Event(t, "target_detected", f"target {i} first detected"))
            last_seen[seen] = t
            noise = rng.normal(0.0, 2.0, (m.objects, 2))
            writer.write_detections(
                DetectionSet(
                    t,
                    0,
                    tuple(
                        Detection(
                            int(i), float(pos[i, 0] + noise[i, 0]), float(pos[i, 1] + noise[i, 1])
                        )
                        for i in np.flatnonzero(seen)
                    ),
                )
            )
            if k % every_estimate == 0:
                dist2 = np.sum((centres - np.array([x, y])) ** 2, axis=-1)
                grid = np.clip(grid * (1 - np.exp(-5e-5 * dist2)) + 0.002, 0.0, 1.0)
                _write_estimates(writer, m, t, pos, vel, last_seen, grid, rng)
            if k % every_plan == 0:
                _write_plan(writer, m, t, (float(x), float(y)), pos, last_seen, rng)
    return m


def _write_estimates(
    writer: MissionWriter,
    m: SampleMission,
    t: float,
    pos: np.ndarray,
    vel: np.ndarray,
    last_seen: np.ndarray,
    grid: np.ndarray,
    rng: np.random.Generator,
) -> None:
    tracks, windows = [], []
    for i in np.flatnonzero(np.isfinite(last_seen)):
        age = t - last_seen[i]
        sx, sy, rho = 3.0 + 1.5 * age, 3.0 + 0.8 * age, 0.6 * math.tanh(age / 30.0)
        err = rng.normal(0.0, 1.0, 2) * np.array([sx, sy]) * 0.5
        cov = np.diag([sx * sx, sy * sy, 0.1 + 0.01 * age, 0.1 + 0.01 * age])
        cov[0, 1] = cov[1, 0] = rho * sx * sy
        mean = (
            float(pos[i, 0] + err[0]),
            float(pos[i, 1] + err[1]),
            float(vel[i, 0]),
            float(vel[i, 1]),
        )
        tracks.append(TrackEstimate(int(i), mean, tuple(float(v) for v in cov.ravel()), float(age)))
        nvp = max(0.0, m.nvp_horizon_s - age)
        windows.append(NvpWindow(int(i), nvp, t + nvp, 0.85))
    writer.write_tracks(TrackSet(t, tuple(tracks)))
    ny, nx = grid.shape
    writer.write_grid(
        ProbabilityGrid(t, 0.0, 0.0, m.cell_size_m, nx, ny, tuple(float(v) for v in grid.ravel()))
    )
    writer.write_nvp(NvpSet(t, tuple(windows)))


def _write_plan(
    writer: MissionWriter,
    m: SampleMission,
    t: float,
    uav_xy: tuple[float, float],
    pos: np.ndarray,
    last_seen: np.ndarray,
    rng: np.random.Generator,
) -> None:
    known = np.flatnonzero(np.isfinite(last_seen))
    order = tuple(int(i) for i in known[np.argsort(last_seen[known])])
    waypoints = tuple(Waypoint(float(pos[i, 0]), float(pos[i, 1]), 0.0, i) for i in order)
    corner = Waypoint(m.area_x_m / 2, m.area_y_m / 2)
    path = (uav_xy, *((w.x_m, w.y_m) for w in waypoints), (corner.x_m, corner.y_m))
    cycle = (*path, uav_xy)
    wall = float(rng.uniform(0.05, 0.5))
    stages = (
        PlanStage("mpctsp", cycle, (), SolverStats("optimal", 1.0, wall * 0.6, 10)),
        PlanStage("traversal", path, (), SolverStats("heuristic", 2.0, wall * 0.1)),
        PlanStage("trail", path[:2], (), SolverStats("heuristic", 3.0, wall * 0.1)),
        PlanStage("ocp", path[:2], (), SolverStats("optimal", 4.0, wall * 0.2, 30)),
    )
    plan = Plan(
        t,
        "synthetic",
        "0",
        (UavPlan(0, (*waypoints, corner), path, order),),
        SolverStats("optimal", 1.0, wall, 10),
        stages,
    )
    writer.write_plan(plan)
    writer.write_event(Event(t, "replan", f"plan with {len(order)} targets", "info"))
