"""Tests of planners/dubins.py against independent references.

* Pose to pose: the reference table of ../shared/data/dubins (Walker's dubins library and OMPL),
  OMPL's DubinsStateSpace on random poses, hand-built tangencies under random rigid motions.
* Pose to point (free final heading): a sweep of 3600 fixed final headings (with our pose-to-pose
  distance, and with OMPL's), the lower bound against any fixed heading, exact hand cases.
* Sampling: integration of the vehicle model (3.1) with scipy, spacing and curvature of samples.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from hypothesis import Phase, assume, example, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from planners.geometry.dubins import (
    DubinsInputError,
    DubinsPath,
    dubins_distance,
    dubins_distance_to_point,
    dubins_distances_to_points,
    dubins_path,
    dubins_path_to_point,
    dubins_paths,
    sample_path,
)
from sat_replay.angles import wrap_pi

REL = 1e-9
RADII_M = (1e-2, 1.0, 105.8)
SWEEP_HEADINGS = 3600
SWEEP_STEP_RAD = 2.0 * math.pi / SWEEP_HEADINGS


def _close(a: float, b: float, scale: float = 1.0) -> bool:
    return math.isclose(a, b, rel_tol=REL, abs_tol=1e-12 * scale)


def _rigid(pose: tuple[float, float, float], x0: float, y0: float, th: float, k: float):
    """``pose`` given in units of k in a frame at (x0, y0) rotated by th, in world coordinates."""
    x, y, h = pose
    c, s = math.cos(th), math.sin(th)
    return (x0 + k * (c * x - s * y), y0 + k * (s * x + c * y), h + th)


def _ompl_distance() -> Callable[[tuple, tuple, float], float]:
    ob = pytest.importorskip(
        "ompl.base", reason="ompl is not importable (Linux wheel for Python 3.11 only)"
    )

    def distance(a: tuple, b: tuple, radius: float) -> float:
        space = ob.DubinsStateSpace(radius)
        sa, sb = space.allocState(), space.allocState()
        sa.setX(a[0]), sa.setY(a[1]), sa.setYaw(a[2])
        sb.setX(b[0]), sb.setY(b[1]), sb.setYaw(b[2])
        return float(space.distance(sa, sb))

    return distance


# --------------------------------------------------------------------------- reference table


def _reference_rows(shared_data: Path) -> list[dict[str, str]]:
    with (shared_data / "dubins" / "reference_cases.csv").open(newline="") as fh:
        return list(csv.DictReader(fh))


def test_reference_cases_lengths_words_segments(shared_data: Path) -> None:
    rows = _reference_rows(shared_data)
    assert len(rows) >= 100
    words_checked = 0
    for index, row in enumerate(rows):
        f = {k: float(v) for k, v in row.items() if k != "type_pydubins"}
        start, goal, rho = (f["x0"], f["y0"], f["th0"]), (f["x1"], f["y1"], f["th1"]), f["rho"]
        path = dubins_path(start, goal, rho)
        where = f"row {index + 2}: {row}"
        assert _close(path.length, f["len_pydubins"]), where
        assert _close(path.length, f["len_ompl"]), where
        assert _close(dubins_distance(start, goal, rho), f["len_pydubins"]), where
        end = path.end
        assert math.hypot(end[0] - goal[0], end[1] - goal[1]) <= 1e-9 * max(1.0, path.length)
        assert abs(wrap_pi(end[2] - goal[2])) <= 1e-9, where
        lengths = sorted(p.length for p in dubins_paths(start, goal, rho))
        if len(lengths) > 1 and lengths[1] > lengths[0] * (1 + 1e-9) + 1e-12:
            words_checked += 1
            assert path.word == row["type_pydubins"], where
            expected = (f["seg0"], f["seg1"], f["seg2"])
            for got, want in zip(path.segments, expected, strict=True):
                assert _close(got, want, scale=max(1.0, path.length)), where
    assert words_checked >= 90  # the word check is not vacuous (a handful of rows are ties)


# --------------------------------------------------------------------------- OMPL


def _random_pose_pairs(n_far: int, n_close: int, seed: int):
    rng = np.random.default_rng(seed)
    cases = []
    for i in range(n_far + n_close):
        rho = float(RADII_M[i % len(RADII_M)])
        a = (*(rng.uniform(-6, 6, 2) * rho), rng.uniform(-7, 7))
        if i < n_far:
            b = (*(rng.uniform(-6, 6, 2) * rho), rng.uniform(-7, 7))
        else:
            # Close poses, 1e-4 ρ .. ρ apart. Below 1e-6 ρ OMPL returns the straight-line
            # distance by construction (its DUBINS_EPS), so it is no reference there.
            offset = rng.uniform(-1, 1, 2) * rho * 10.0 ** rng.uniform(-4, 0)
            turn = 0.0 if i % 3 == 0 else rng.uniform(-1, 1) * 10.0 ** rng.uniform(-4, 0.5)
            b = (a[0] + offset[0], a[1] + offset[1], a[2] + turn)
        cases.append((a, b, rho))
    return cases


def test_matches_ompl_on_random_poses() -> None:
    # OMPL snaps headings within 5e-7 rad of the line of sight to it and returns the straight
    # distance below 1e-6 ρ (its DUBINS_EPS); random poses land there with probability ~1e-6.
    # Hypothesis, aimed at those edges, finds them: there OMPL's answer is our distance to its
    # snapped goal or, rarely, about the straight length where a loop is provably needed (see
    # test_sideways_cases_where_ompl_returns_the_straight_length).
    ompl_distance = _ompl_distance()
    for a, b, rho in _random_pose_pairs(n_far=300, n_close=300, seed=7):
        want = ompl_distance(a, b, rho)
        assert math.isclose(dubins_distance(a, b, rho), want, rel_tol=REL), (a, b, rho)


# --------------------------------------------------------------------------- exact edge cases


@pytest.mark.parametrize("rho", RADII_M)
def test_coincident_poses_have_zero_length(rho: float) -> None:
    rng = np.random.default_rng(1)
    for _ in range(50):
        pose = (*(rng.uniform(-1e3, 1e3, 2)), rng.uniform(-7, 7))
        same = (pose[0], pose[1], pose[2] + 2.0 * math.pi * rng.integers(-2, 3))
        path = dubins_path(pose, same, rho)
        assert path.length <= 1e-9 * rho, (pose, same, path)
        point_path = dubins_path_to_point(pose, pose[:2], rho)
        assert point_path.length == 0.0
        # Closer than the module's tolerance (1e-12 × coordinates): the start itself, never a
        # loop of 2πρ (the exact answer for a point 1e-13 m behind, beyond what floats resolve).
        scale_m = max(rho, 2.0 * (abs(pose[0]) + abs(pose[1])))
        r_m, bearing = 0.5e-12 * scale_m * rng.random(), rng.uniform(0, 7)
        near = (pose[0] + r_m * math.cos(bearing), pose[1] + r_m * math.sin(bearing))
        assert dubins_distance_to_point(pose, near, rho) == 0.0


def test_straight_ahead_is_the_euclidean_distance() -> None:
    rng = np.random.default_rng(2)
    for _ in range(200):
        rho = 10.0 ** rng.uniform(-3, 4)
        x0, y0, th = rng.uniform(-100, 100), rng.uniform(-100, 100), rng.uniform(-7, 7)
        dist_m = 10.0 ** rng.uniform(-3, 3)
        goal = (x0 + dist_m * math.cos(th), y0 + dist_m * math.sin(th), th)
        assert math.isclose(dubins_distance((x0, y0, th), goal, rho), dist_m, rel_tol=REL)
        assert math.isclose(
            dubins_distance_to_point((x0, y0, th), goal[:2], rho), dist_m, rel_tol=REL
        )


def test_tiny_radius_tends_to_euclidean() -> None:
    # Every word's arcs are < 2π each and its straight is within 2ρ of the distance.
    rng = np.random.default_rng(3)
    for _ in range(200):
        rho = 10.0 ** rng.uniform(-9, -4)
        a, b = (*rng.uniform(-50, 50, 2), rng.uniform(-7, 7)), (*rng.uniform(-50, 50, 2), 0.0)
        euclid = math.hypot(b[0] - a[0], b[1] - a[1])
        length = dubins_distance(a, b, rho)
        assert euclid - 1e-12 <= length <= euclid + (4.0 * math.pi + 2.0) * rho
        assert (
            euclid - 1e-12 <= dubins_distance_to_point(a, b[:2], rho) <= euclid + 2 * math.pi * rho
        )


@pytest.mark.parametrize("lateral_unit", [1e-7, -3e-6, 1e-5, -2e-3, 0.05])
def test_sideways_step_needs_a_loop_unless_there_is_room(lateral_unit: float) -> None:
    # Goal with the start's heading, δ to the side and f ahead (δ < 2ρ). An S-curve of two arcs
    # φ and a straight s gives f² − δ(4ρ − δ) = s² ≥ 0, so with f < √(δ(4ρ − δ)) every Dubins
    # word must loop: LSL / RSR turn 2π in all, LSR / RSL need φ > π, CCC has 2·middle > 2π.
    # With room, a path of arcs φ0 (2ρ(1 − cos φ0) = δ) and a straight f − √(δ(4ρ − δ)) exists.
    # (δ stays well above the 1e-12 × coordinates / ρ tolerance of planners/dubins.py.)
    rng = np.random.default_rng(11)
    for _ in range(100):
        rho = float(rng.choice([0.5, 1.0, 105.8]))
        x0, y0, th = rng.uniform(-300, 300), rng.uniform(-300, 300), rng.uniform(-7, 7)
        delta = abs(lateral_unit) * rho
        room = math.sqrt(delta * (4 * rho - delta))
        side = math.copysign(1.0, lateral_unit)
        for f_m, loops in ((0.5 * room, True), (3.0 * room, False)):
            goal = _rigid((f_m / rho, side * delta / rho, 0.0), x0, y0, th, rho)
            length = dubins_distance((x0, y0, th), goal, rho)
            if loops:
                assert 2 * math.pi * rho * (1 - 1e-12) <= length <= 2 * math.pi * rho + f_m + delta
            else:
                phi0 = math.acos(1.0 - delta / (2.0 * rho))
                upper = 2.0 * rho * phi0 + f_m - room
                assert math.hypot(f_m, delta) * (1 - 1e-12) <= length <= upper * (1 + 1e-9)


@pytest.mark.parametrize(
    ("start", "goal", "rho"),
    [
        (
            (-24.0413217661888, -12.558130419121724, 6.103515625e-05),
            (-24.034864246657552, -12.558130419121724, 6.103515625e-05),
            105.8,
        ),
        (
            (-28.26223552696557, 0.0, 0.00012321910198690993),
            (-28.262112307863582, 0.0, 0.00012321910198690993),
            1.0,
        ),
    ],
)
def test_sideways_cases_where_ompl_returns_the_straight_length(start, goal, rho) -> None:
    # Found by hypothesis against OMPL, which returns about the straight distance here.
    c, s = math.cos(start[2]), math.sin(start[2])
    dx, dy = goal[0] - start[0], goal[1] - start[1]
    f_m, delta = c * dx + s * dy, abs(-s * dx + c * dy)
    assert goal[2] == start[2] and f_m < math.sqrt(delta * (4 * rho - delta))  # must loop
    assert dubins_distance(start, goal, rho) >= 2 * math.pi * rho


# Hand-built tangencies, in units of ρ from a start pose (0, 0, 0), moved by random rigid motions
# so that rounding lands on both sides of the square-root / inverse-cosine domain ends.
POSE_TANGENCIES = [
    # L π/2 to (1, 1) then R π/2 on the circle centred (2, 1): LSR with a zero straight.
    pytest.param((2.0, 2.0, 0.0), math.pi, id="LSR-zero-straight"),
    # Circles L at (0, 1) and L at (4, 1) are 4 apart: LRL with middle arc exactly π (ties LSR).
    pytest.param((3.0, 1.0, -0.5 * math.pi), 1.5 * math.pi, id="CCC-circles-4-apart"),
    # Goal on the start's own left circle: LSL with a zero straight.
    pytest.param((1.0, 1.0, 0.5 * math.pi), 0.5 * math.pi, id="same-left-circle"),
    # Three-quarter right turn: RSR, LSR, RSL and LRL all touch a tangency and tie.
    pytest.param((-1.0, -1.0, 0.5 * math.pi), 1.5 * math.pi, id="right-three-quarters"),
    pytest.param((1.0, -1.0, -0.5 * math.pi), 0.5 * math.pi, id="right-quarter"),
]


@pytest.mark.parametrize(("goal_unit", "length_unit"), POSE_TANGENCIES)
def test_pose_tangencies_under_rigid_motions(goal_unit, length_unit) -> None:
    rng = np.random.default_rng(4)
    for _ in range(300):
        k = float(rng.choice([1e-3, 1.0, 105.8, 1e4]))
        x0, y0, th = rng.uniform(-10, 10) * k, rng.uniform(-10, 10) * k, rng.uniform(-7, 7)
        start, goal = _rigid((0.0, 0.0, 0.0), x0, y0, th, k), _rigid(goal_unit, x0, y0, th, k)
        assert math.isclose(dubins_distance(start, goal, k), length_unit * k, rel_tol=REL)


POINT_CASES = [
    pytest.param((1.0, 1.0), 0.5 * math.pi, id="on-left-circle"),
    pytest.param((0.0, 2.0), math.pi, id="top-of-left-circle"),  # also RL at distance 3
    pytest.param((0.0, -2.0), math.pi, id="bottom-of-right-circle"),
    pytest.param((math.sqrt(0.5), 1.0 - math.sqrt(0.5)), 0.25 * math.pi, id="eighth-of-circle"),
    pytest.param((3.0, 0.0), 3.0, id="ahead"),
    pytest.param((1.0, 3.0), 0.5 * math.pi + 2.0, id="quarter-then-straight"),
]


@pytest.mark.parametrize(("point_unit", "length_unit"), POINT_CASES)
def test_point_edge_cases_under_rigid_motions(point_unit, length_unit) -> None:
    rng = np.random.default_rng(5)
    for _ in range(300):
        k = float(rng.choice([1e-3, 1.0, 105.8, 1e4]))
        x0, y0, th = rng.uniform(-10, 10) * k, rng.uniform(-10, 10) * k, rng.uniform(-7, 7)
        start = _rigid((0.0, 0.0, 0.0), x0, y0, th, k)
        point = _rigid((*point_unit, 0.0), x0, y0, th, k)[:2]
        got = dubins_distance_to_point(start, point, k)
        assert math.isclose(got, length_unit * k, rel_tol=REL), (start, point, k)


def test_headings_are_taken_modulo_two_pi() -> None:
    a, b = (3.0, -2.0, 0.7), (-40.0, 12.0, -2.1)
    want = dubins_distance(a, b, 9.0)
    for turns in (-3, -1, 1, 4):
        shift = 2.0 * math.pi * turns
        got = dubins_distance((a[0], a[1], a[2] + shift), (b[0], b[1], b[2] - shift), 9.0)
        assert math.isclose(got, want, rel_tol=REL)


@pytest.mark.parametrize(
    ("call", "args"),
    [
        pytest.param(dubins_distance, ((0, 0, 0), (1, 1, 0), 0.0), id="zero-radius"),
        pytest.param(dubins_distance, ((0, 0, 0), (1, 1, 0), -2.0), id="negative-radius"),
        pytest.param(dubins_distance, ((0, 0, 0), (1, 1, 0), math.inf), id="infinite-radius"),
        pytest.param(dubins_distance, ((0, 0), (1, 1, 0), 1.0), id="short-pose"),
        pytest.param(dubins_distance, ((0, 0, math.nan), (1, 1, 0), 1.0), id="nan-heading"),
        pytest.param(dubins_distance_to_point, ((0, 0, 0), (1, 1, 0), 1.0), id="point-as-pose"),
        pytest.param(dubins_distances_to_points, ((0, 0, 0), [1.0, 2.0], 1.0), id="points-1d"),
    ],
)
def test_bad_input_is_refused_with_a_clear_error(call, args) -> None:
    with pytest.raises(DubinsInputError, match=r"must"):
        call(*args)


def test_bad_input_is_also_a_value_error() -> None:
    with pytest.raises(ValueError, match="radius"):
        dubins_path((0, 0, 0), (1, 1, 0), 0.0)


# --------------------------------------------------------------------------- free final heading


def _sweep_min(distance: Callable[[tuple, tuple, float], float], start, point, rho) -> float:
    headings = np.arange(SWEEP_HEADINGS) * SWEEP_STEP_RAD
    return min(distance(start, (point[0], point[1], float(h)), rho) for h in headings)


def _check_against_sweep(distance, start, point, rho) -> None:
    free = dubins_distance_to_point(start, point, rho)
    swept = _sweep_min(distance, start, point, rho)
    # The free optimum is a lower bound of every fixed heading, and the best of the sweep is
    # at most one heading step's worth of turning (ρ·Δψ) above it.
    assert free <= swept * (1 + 1e-12) + 1e-12 * rho, (start, point, rho, free, swept)
    assert swept - free <= rho * SWEEP_STEP_RAD, (start, point, rho, free, swept)


def _inside_point(start, side: int, r_frac: float, angle: float, rho: float):
    """A point at r_frac·ρ from the centre of the start's left (side 1) or right (-1) circle."""
    cx = start[0] - side * rho * math.sin(start[2])
    cy = start[1] + side * rho * math.cos(start[2])
    return (cx + r_frac * rho * math.cos(angle), cy + r_frac * rho * math.sin(angle))


poses = st.tuples(st.floats(-500, 500), st.floats(-500, 500), st.floats(-7, 7, allow_nan=False))
radii = st.sampled_from([1.0, 105.8])
# A sweep costs 3600 distance calls, so shrinking a failure would take many minutes: report the
# failing example as found instead.
SWEEP_PHASES = (Phase.explicit, Phase.reuse, Phase.generate)


@settings(max_examples=25, deadline=None, phases=SWEEP_PHASES)
@given(
    start=poses,
    side=st.sampled_from([1, -1]),
    r_frac=st.floats(0.0, 0.999),
    angle=st.floats(0.0, 2 * math.pi),
    rho=radii,
)
def test_free_heading_inside_turning_circle_equals_sweep(start, side, r_frac, angle, rho) -> None:
    point = _inside_point(start, side, r_frac, angle, rho)
    # Within 0.01 ρ of the start a 3600-heading sweep cannot resolve the arrival heading.
    assume(math.hypot(point[0] - start[0], point[1] - start[1]) >= 0.01 * rho)
    _check_against_sweep(dubins_distance, start, point, rho)


@settings(max_examples=15, deadline=None, phases=SWEEP_PHASES)
@given(start=poses, dx=st.floats(-6, 6), dy=st.floats(-6, 6), rho=radii)
def test_free_heading_outside_equals_sweep(start, dx, dy, rho) -> None:
    point = (start[0] + dx * rho, start[1] + dy * rho)
    assume(math.hypot(dx, dy) >= 0.01)
    _check_against_sweep(dubins_distance, start, point, rho)


def test_free_heading_equals_ompl_sweep() -> None:
    ompl_distance = _ompl_distance()
    rng = np.random.default_rng(6)
    start = (12.0, -30.0, 0.9)
    rho = 105.8
    points = [
        _inside_point(start, side, 0.9 * rng.random(), rng.uniform(0, 6.3), rho)
        for side in (1, -1)
        for _ in range(3)
    ]
    points += [
        (start[0] + rng.uniform(-4, 4) * rho, start[1] + rng.uniform(-4, 4) * rho) for _ in range(3)
    ]
    for point in points:
        _check_against_sweep(ompl_distance, start, point, rho)


@settings(max_examples=200, deadline=None)
@given(
    start=poses,
    dx=st.floats(-8, 8),
    dy=st.floats(-8, 8),
    heading=st.floats(-7, 7),
    rho=st.floats(0.5, 200.0),
)
def test_free_heading_is_never_longer_than_a_fixed_heading(start, dx, dy, heading, rho) -> None:
    point = (start[0] + dx * rho, start[1] + dy * rho)
    free = dubins_distance_to_point(start, point, rho)
    fixed = dubins_distance(start, (point[0], point[1], heading), rho)
    assert free <= fixed * (1 + 1e-12) + 1e-12 * rho


@settings(max_examples=200, deadline=None)
@given(start=poses, dx=st.floats(-8, 8), dy=st.floats(-8, 8), rho=st.floats(0.5, 200.0))
# Found by hypothesis. A point 1.4e-11 m from the start, reached by a full right loop and a 5e-6
# m straight: the pose-to-pose RSR's last arc came out as 2π − 2e-11 instead of 0 (the short
# straight's direction is known only to 1e-16 / 5e-6 rad).
@example(start=(0.0, 0.0, 6.060938713801569), dx=0.0, dy=1.3781227653607649e-11, rho=1.0)
# A point 5e-11 m behind the start, within the precision of coordinates of 51 m: the start
# itself, for the pose-to-pose distance (one circle) as for the free-heading one.
@example(start=(0.0, 51.0, 0.0), dx=-5.0823043692226856e-11, dy=0.0, rho=1.0)
def test_free_path_reaches_the_point_and_its_heading_is_optimal(start, dx, dy, rho) -> None:
    point = (start[0] + dx * rho, start[1] + dy * rho)
    path = dubins_path_to_point(start, point, rho)
    end = path.end
    assert math.hypot(end[0] - point[0], end[1] - point[1]) <= 1e-9 * max(rho, path.length)
    # The pose-to-pose optimum to the arrival pose is this very path (CS and CC are CSC words
    # with a zero last arc or a zero straight), so the two distances agree.
    fixed = dubins_distance(start, (point[0], point[1], end[2]), rho)
    assert math.isclose(fixed, path.length, rel_tol=1e-9, abs_tol=1e-9 * rho)


def test_inside_points_need_cc_paths() -> None:
    # Points inside the start's right circle: RS is infeasible, and some optima are CC.
    rng = np.random.default_rng(8)
    start, rho = (0.0, 0.0, 0.0), 1.0
    words = {
        dubins_path_to_point(start, _inside_point(start, -1, 0.95 * rng.random(), a, rho), rho).word
        for a in rng.uniform(0, 2 * math.pi, 200)
    }
    assert "RS" not in words
    assert words & {"LR", "RL"}


def test_vectorised_distances_match_scalar_calls() -> None:
    rng = np.random.default_rng(9)
    start, rho = (100.0, -50.0, 2.2), 105.8
    points = rng.uniform(-600, 600, (19, 2))
    got = dubins_distances_to_points(start, points, rho)
    assert got.shape == (19,)
    want = [dubins_distance_to_point(start, p, rho) for p in points]
    assert np.array_equal(got, np.array(want))
    assert dubins_distances_to_points(start, np.empty((0, 2)), rho).shape == (0,)


# --------------------------------------------------------------------------- sampling


def _integrate(path: DubinsPath, s_m: np.ndarray) -> np.ndarray:
    """Integrate (3.1) per segment (ẋ = cos ψ, ẏ = sin ψ, ψ̇ = κ/ρ in arc length) at ``s_m``."""
    out = np.empty((len(s_m), 3))
    state = np.array(path.start, dtype=float)
    seg_start = 0.0
    for i, (letter, seg) in enumerate(zip(path.word, path.segments, strict=True)):
        kappa = {"L": 1.0, "S": 0.0, "R": -1.0}[letter] / path.radius
        last = i == len(path.word) - 1
        mask = (s_m >= seg_start) & ((s_m < seg_start + seg) | last)
        t_eval = np.clip(s_m[mask] - seg_start, 0.0, seg)
        if seg > 0.0:
            sol = solve_ivp(
                lambda _s, z, k=kappa: [math.cos(z[2]), math.sin(z[2]), k],
                (0.0, seg),
                state,
                dense_output=True,
                rtol=1e-11,
                atol=1e-11 * max(1.0, path.radius),
            )
            out[mask] = sol.sol(t_eval).T
            state = sol.y[:, -1]
        else:
            out[mask] = state
        seg_start += seg
    return out


def _sample_cases():
    rng = np.random.default_rng(10)
    cases = []
    for i in range(24):
        rho = float(rng.choice([1.0, 105.8]))
        start = (*(rng.uniform(-300, 300, 2)), rng.uniform(-7, 7))
        if i % 2:
            goal = (*(np.array(start[:2]) + rng.uniform(-5, 5, 2) * rho), rng.uniform(-7, 7))
            cases.append((dubins_path(start, goal, rho), goal))
        else:
            point = _inside_point(
                start, int(rng.choice([1, -1])), rng.random(), rng.uniform(0, 7), rho
            )
            if i % 4 == 2:
                point = tuple(np.array(start[:2]) + rng.uniform(-5, 5, 2) * rho)
            cases.append((dubins_path_to_point(start, point, rho), (*point, math.nan)))
    return cases


@pytest.mark.parametrize(("path", "goal"), _sample_cases())
def test_sampled_paths(path: DubinsPath, goal) -> None:
    step_m = path.radius * 0.07
    samples = sample_path(path, step_m)
    n = len(samples)
    assert n == max(1, math.ceil(path.length / step_m)) + 1
    assert np.allclose(samples[0], path.start, rtol=0, atol=1e-12 * max(1.0, path.radius))
    scale = max(path.radius, path.length)
    assert math.hypot(samples[-1, 0] - goal[0], samples[-1, 1] - goal[1]) <= 1e-9 * scale
    if not math.isnan(goal[2]):
        assert abs(wrap_pi(samples[-1, 2] - goal[2])) <= 1e-9
    chords = np.hypot(*np.diff(samples[:, :2], axis=0).T)
    assert np.all(chords <= step_m * (1 + 1e-12))
    # Curvature of each triple of consecutive samples (Menger): 2|cross| / (|a||b||c|).
    a, b = samples[1:-1, :2] - samples[:-2, :2], samples[2:, :2] - samples[1:-1, :2]
    c = samples[2:, :2] - samples[:-2, :2]
    cross = np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
    menger = 2.0 * cross / (np.hypot(*a.T) * np.hypot(*b.T) * np.hypot(*c.T))
    assert np.all(menger <= (1.0 + 1e-6) / path.radius)
    # Headings agree with the direction of motion, within the turning of one interval.
    ds = path.length / (n - 1)
    directions = np.arctan2(b[:, 1], b[:, 0])
    for heading in (samples[1:-1, 2], samples[2:, 2]):
        off = np.abs(wrap_pi(directions - heading))
        assert np.all(off <= ds / path.radius + 1e-9)
    # Positions and headings agree with an independent integration of the vehicle model.
    s_m = path.length * np.arange(n) / (n - 1)
    integrated = _integrate(path, s_m)
    assert np.allclose(samples[:, :2], integrated[:, :2], rtol=0, atol=1e-7 * scale)
    assert np.allclose(samples[:, 2], integrated[:, 2], rtol=0, atol=1e-8)


def test_sampling_a_zero_length_path_gives_both_ends() -> None:
    path = dubins_path((5.0, 6.0, 1.0), (5.0, 6.0, 1.0), 3.0)
    samples = sample_path(path, 1.0)
    assert samples.shape == (2, 3)
    assert np.array_equal(samples[0], samples[1])


def test_sampling_step_must_be_positive() -> None:
    path = dubins_path((0.0, 0.0, 0.0), (10.0, 0.0, 0.0), 1.0)
    for step in (0.0, -1.0, math.nan):
        with pytest.raises(DubinsInputError, match="step"):
            sample_path(path, step)


def test_pose_at_matches_samples() -> None:
    path = dubins_path((0.0, 0.0, 0.3), (-20.0, 7.0, 2.0), 4.0)
    samples = sample_path(path, 0.5)
    s_m = path.length * np.arange(len(samples)) / (len(samples) - 1)
    for s, row in zip(s_m[::7], samples[::7], strict=True):
        assert np.allclose(path.pose_at(float(s)), row, rtol=0, atol=1e-12 * path.length)
