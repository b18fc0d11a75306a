"""A small sample mission (every message type at its usual rate) and an exact comparison of
domain objects, shared by the log, view and CLI tests."""

from __future__ import annotations

import math
import struct
from dataclasses import fields, is_dataclass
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

ORIGIN = GeoOrigin(63.4305, 10.3951, 12.0)


def sample_config(**changes: Any) -> MissionConfig:
    values: dict[str, Any] = {
        "scenario": "sat",
        "seed": 11,
        "duration_s": 20.0,
        "planner": "sat",
        "planner_version": "1.2.0",
        "origin": ORIGIN,
        "params": {"area_x_m": 1400.0, "fov_radius_m": 200.0, "wrap": True, "cells": 56},
        "planner_params": {"horizon_s": 100.0, "solver": "ipopt"},
        "software": {"sat_replay": "0.1.0"},
        "provenance": {"host": "test"},
    }
    values.update(changes)
    return MissionConfig(**values)


def sample_objects(duration_s: float = 20.0, seed: int = 0, uavs: int = 1) -> list[Any]:
    """A small mission in time order: 10 Hz state, detections and truth, 1 Hz tracks, grid and
    NVP, a plan and an event every 10 s (the last plan with a NaN objective)."""
    rng = np.random.default_rng(seed)
    out: list[Any] = []
    targets = 4
    pos = rng.uniform(0, 1000, size=(targets, 2))
    for k in range(round(duration_s * 10)):
        t_s = k * 0.1
        for uav in range(uavs):
            x, y = rng.uniform(-500, 1500, size=2)
            out.append(UavState(uav, t_s, float(x), float(y), float(rng.uniform(-3, 3)), 22.0))
        seen = [i for i in range(targets) if rng.random() < 0.5]
        out.append(
            DetectionSet(
                t_s, 0, tuple(Detection(i, float(pos[i, 0]), float(pos[i, 1])) for i in seen)
            )
        )
        out.append(
            TruthSet(
                t_s,
                tuple(
                    TargetTruth(i, float(pos[i, 0]), float(pos[i, 1]), 0.25, -0.5)
                    for i in range(targets)
                ),
            )
        )
        if k % 10 == 0:
            cov = tuple(float(v) for v in rng.normal(size=16))
            out.append(
                TrackSet(t_s, tuple(TrackEstimate(i, (1.0, 2.0, 0.1, 0.2), cov, 0.5) for i in seen))
            )
            out.append(
                ProbabilityGrid(t_s, -100.0, 0.0, 200.0, 7, 4, tuple(rng.random(28).tolist()))
            )
            out.append(NvpSet(t_s, tuple(NvpWindow(i, 30.0, t_s + 30.0, 0.85) for i in seen)))
        if k % 100 == 0:
            objective = math.nan if k >= 100 else 12.5
            path = tuple((float(a), float(b)) for a, b in rng.uniform(0, 1000, size=(20, 2)))
            out.append(
                Plan(
                    t_s,
                    "sat",
                    "1.2.0",
                    (UavPlan(0, (Waypoint(1.0, 2.0, 30.0, 3),), path, (3, 1)),),
                    SolverStats("optimal", objective, 0.25, 40, 0.0, "ok"),
                    (PlanStage("mpctsp", path[:5], (0, 3, 1), SolverStats("time_limit")),),
                    (("F1", 1.5), ("F2", -0.5)),
                )
            )
            out.append(Event(t_s, "replan", f"plan at {t_s:.1f} s", "info"))
    return out


def write_sample(path: Path, objects: list[Any] | None = None, **writer_options: Any) -> list[Any]:
    """Write a sample mission to ``path``; returns the objects written."""
    objects = sample_objects() if objects is None else objects
    with MissionWriter(path, sample_config(), **writer_options) as writer:
        writer.write_all(objects)
    return objects


def float_bits(value: float) -> bytes:
    return struct.pack("<d", value)


def assert_identical(a: Any, b: Any, where: str = "value") -> None:
    """Equal, with floats compared bit for bit (so -0.0 != 0.0 and NaN == NaN) and types kept."""
    assert type(a) is type(b), f"{where}: {type(a).__name__} != {type(b).__name__}"
    if isinstance(a, float):
        assert float_bits(a) == float_bits(b), f"{where}: {a!r} != {b!r}"
    elif is_dataclass(a):
        for f in fields(a):
            assert_identical(getattr(a, f.name), getattr(b, f.name), f"{where}.{f.name}")
    elif isinstance(a, tuple | list):
        assert len(a) == len(b), f"{where}: lengths {len(a)} != {len(b)}"
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_identical(x, y, f"{where}[{i}]")
    elif isinstance(a, dict):
        assert a.keys() == b.keys(), f"{where}: keys differ"
        for k in a:
            assert_identical(a[k], b[k], f"{where}[{k!r}]")
    else:
        assert a == b, f"{where}: {a!r} != {b!r}"
