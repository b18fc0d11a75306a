"""Sample missions and hypothesis strategies shared by the tests/test_log_*.py files, and the
tests of the samples themselves (a seeded mission gives a byte-identical log)."""

from __future__ import annotations

import math
import struct
from dataclasses import fields, is_dataclass
from pathlib import Path
from typing import Any

import numpy as np
from hypothesis import strategies as st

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


# --- hypothesis strategies ---------------------------------------------------------------

any_float = st.floats(allow_nan=True, allow_infinity=True)
finite = st.floats(allow_nan=False, allow_infinity=False)
times = st.floats(min_value=0.0, max_value=1e9, allow_nan=False)
"""Mission times a log can hold (the writer refuses negative or huge ones)."""
uav_ids = st.integers(min_value=0, max_value=2**32 - 1)
target_ids = st.integers(min_value=-(2**63), max_value=2**63 - 1)
int64s = target_ids
text = st.text(st.characters(exclude_categories=["Cs"]), max_size=20)
"""Strings protobuf can store (UTF-8: no lone surrogates)."""


def floats_strategy(nan: bool) -> st.SearchStrategy[float]:
    return any_float if nan else st.floats(allow_nan=False)


def uav_states(nan: bool = True, t: st.SearchStrategy[float] = times) -> st.SearchStrategy:
    f = floats_strategy(nan)
    return st.builds(UavState, uav_ids, t, f, f, f, f, f)


def detection_sets(nan: bool = True, t: st.SearchStrategy[float] = times) -> st.SearchStrategy:
    f = floats_strategy(nan)
    det = st.builds(Detection, target_ids, f, f)
    return st.builds(DetectionSet, t, uav_ids, st.lists(det, max_size=12).map(tuple))


def truth_sets(nan: bool = True, t: st.SearchStrategy[float] = times) -> st.SearchStrategy:
    f = floats_strategy(nan)
    target = st.builds(TargetTruth, target_ids, f, f, f, f)
    return st.builds(TruthSet, t, st.lists(target, max_size=12).map(tuple))


def track_sets(nan: bool = True, t: st.SearchStrategy[float] = times) -> st.SearchStrategy:
    f = floats_strategy(nan)
    track = st.builds(
        TrackEstimate,
        target_ids,
        st.tuples(f, f, f, f),
        st.lists(f, min_size=16, max_size=16).map(tuple),
        f,
    )
    return st.builds(TrackSet, t, st.lists(track, max_size=5).map(tuple))


@st.composite
def grids(draw: Any, nan: bool = True, t: st.SearchStrategy[float] = times) -> ProbabilityGrid:
    f = floats_strategy(nan)
    nx, ny = draw(st.integers(1, 6)), draw(st.integers(1, 6))
    values = tuple(draw(st.lists(f, min_size=nx * ny, max_size=nx * ny)))
    return ProbabilityGrid(draw(t), draw(f), draw(f), draw(f), nx, ny, values)


def nvp_sets(nan: bool = True, t: st.SearchStrategy[float] = times) -> st.SearchStrategy:
    f = floats_strategy(nan)
    window = st.builds(NvpWindow, target_ids, f, f, f)
    return st.builds(NvpSet, t, st.lists(window, max_size=8).map(tuple))


def solver_stats() -> st.SearchStrategy[SolverStats]:
    statuses = st.sampled_from(
        ["optimal", "feasible", "time_limit", "infeasible", "failed", "fallback", "heuristic"]
    )
    return st.builds(SolverStats, statuses, any_float, any_float, int64s, any_float, text)


def plans(nan: bool = True, t: st.SearchStrategy[float] = times) -> st.SearchStrategy[Plan]:
    """Plans with UAV plans, stages (solver statistics with NaN objectives and gaps) and
    terms; ``nan`` also puts NaN in coordinates."""
    f = floats_strategy(nan)
    path = st.lists(st.tuples(f, f), max_size=30).map(tuple)
    ids = st.lists(target_ids, max_size=6).map(tuple)
    waypoint = st.builds(Waypoint, f, f, f, target_ids)
    uav = st.builds(UavPlan, uav_ids, st.lists(waypoint, max_size=4).map(tuple), path, ids)
    stage = st.builds(PlanStage, text, path, ids, solver_stats())
    terms = st.lists(st.tuples(text, f), max_size=4).map(tuple)
    return st.builds(
        Plan,
        t,
        text,
        text,
        st.lists(uav, max_size=3).map(tuple),
        solver_stats(),
        st.lists(stage, max_size=4).map(tuple),
        terms,
    )


def events(t: st.SearchStrategy[float] = times) -> st.SearchStrategy[Event]:
    levels = st.one_of(st.sampled_from(["info", "warning", "error", "debug", "fatal"]), text)
    return st.builds(Event, t, text, text, levels)


def domain_objects(nan: bool = True, t: st.SearchStrategy[float] = times) -> st.SearchStrategy:
    """Any domain object a topic carries."""
    return st.one_of(
        uav_states(nan, t),
        detection_sets(nan, t),
        truth_sets(nan, t),
        track_sets(nan, t),
        grids(nan, t),
        nvp_sets(nan, t),
        plans(nan, t),
        events(t),
    )


# --- tests of the samples ----------------------------------------------------------------


def test_same_mission_gives_byte_identical_logs(tmp_path: Path) -> None:
    """DESIGN: the same seed gives the same log (no wall-clock time, no random ids inside)."""
    write_sample(tmp_path / "a.mcap", sample_objects(seed=3))
    write_sample(tmp_path / "b.mcap", sample_objects(seed=3))
    write_sample(tmp_path / "c.mcap", sample_objects(seed=4))
    a, b, c = ((tmp_path / n).read_bytes() for n in ("a.mcap", "b.mcap", "c.mcap"))
    assert a == b
    assert a != c


def test_assert_identical_tells_signed_zeros_and_nans_apart() -> None:
    state = UavState(0, 0.0, math.nan, 1.0, 2.0, 3.0)
    assert_identical(state, UavState(0, 0.0, math.nan, 1.0, 2.0, 3.0))
    for a, b in [(0.0, -0.0), (1.0, math.nan)]:
        try:
            assert_identical(UavState(0, 0.0, a, 1.0, 2.0, 3.0), UavState(0, 0.0, b, 1.0, 2.0, 3.0))
        except AssertionError:
            continue
        raise AssertionError(f"{a} and {b} compared identical")
