"""Hypothesis strategies for every domain object a mission log holds."""

from __future__ import annotations

from typing import Any

from hypothesis import strategies as st

from sat_replay.types import (
    Detection,
    DetectionSet,
    Event,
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
