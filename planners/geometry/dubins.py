"""Dubins paths: shortest curves of bounded curvature for the UAV model (3.1)-(3.2).

A Dubins vehicle flies at constant speed with turn rate |u| ≤ u_max, so its path has curvature at
most 1/ρ with ρ = U / u_max (105.8 m in Tables 4.1 and 5.1). The thesis text calls u in (3.1) a
bank angle, but (3.1) uses it as the heading rate ψ̇ = u and Table 4.1 gives u_max = (g/U)·tan 25°
in rad/s, so it is read here as a turn rate. Two problems are solved here in closed
form, both in metres and radians (heading from the x axis, counter-clockwise positive):

* pose to pose (Dubins 1957): the shortest path is one of the six words LSL, RSR, LSR, RSL, RLR,
  LRL (L = left arc, S = straight, R = right arc); every word is computed and the shortest kept.
* pose to point with free final heading (Bui, Souères, Boissonnat, Laumond 1994): the shortest path
  is of type CS (LS, RS) or CC (LR, RL). The thesis uses it for the distance from a UAV to its first
  iceberg (3.5.4) and for the nearest iceberg of an idle UAV (3.5.7).

Both return a :class:`DubinsPath` (one type: its word has three letters for pose-to-pose paths,
two for pose-to-point paths) that :func:`sample_path` turns into dense (x, y, heading) waypoints.

Numerics. All geometry is done in the start frame scaled by 1/ρ (start at the origin, heading
along +x, turning circles of radius 1 centred at (0, ±1)), so the formulas are scale-free and tiny
radii only make the normalised distances large.

Floating-point edges. Normalised coordinates carry rounding of about 1e-16 times the problem's
scale (its largest coordinate over ρ, at least 1), so one tolerance, tol = ``_POSITION_TOL`` ×
scale (about 1e4 ulps), decides every degenerate case, each time as "the path misses the goal by
less than tol·ρ, or its heading by less than tol rad":

* tangencies (a square root of a quantity that is zero in exact arithmetic) are accepted when the
  circles miss tangency by less than tol, and the square root is clamped to zero;
* an arc computed as 2π − ε with ε ≤ tol is the rounding image of a zero arc, and is 0;
* the Dubins distance jumps by 2πρ where a first or last arc of LSL / RSR goes through zero; when
  the straight is short its direction is poorly known (to rounding / its length), so an arc is
  made exactly zero when re-aiming the straight along the start or goal heading misses the goal by
  less than tol: the short side of the jump is returned;
* a goal within tol of the start is the start (for the free-heading problem; for pose to pose the
  same-circle case of LSL / RSR does this);
* inverse cosines are replaced by ``atan2`` of factored expressions, which keep full relative
  accuracy near the domain ends (the geometry itself is ill-conditioned at tangencies, no formula
  can remove that).

Where the exact distance is discontinuous (a jump of up to 2πρ), an input within tol of the jump
may therefore get either side's value; any returned path ends within a few tol·ρ of its goal.

References: L. E. Dubins, Amer. J. Math. 79 (1957); A. M. Shkel, V. Lumelsky, Comput. Aided Des.
33 (2001); X.-N. Bui, P. Souères, J.-D. Boissonnat, J.-P. Laumond, ICRA 1994.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from sat_replay.errors import ParameterError

Pose = tuple[float, float, float]
Point = tuple[float, float]
_Solution = tuple[float, ...]  # segment lengths in units of the radius

TWO_PI = 2.0 * math.pi
# Tolerance in units of ρ (and in rad for headings), relative to the problem's scale (its largest
# coordinate over ρ, at least 1): about 1e4 ulps, far below any distance a UAV cares about.
_POSITION_TOL = 1e-12
_MAX_SAMPLES = 10_000_000

POSE_WORDS = ("LSL", "LSR", "RSL", "RSR", "RLR", "LRL")  # tie-break order (Walker's library)
POINT_WORDS = ("LS", "RS", "LR", "RL")
_CURVATURE_SIGN = {"L": 1.0, "S": 0.0, "R": -1.0}


class DubinsInputError(ParameterError, ValueError):
    """A pose, point, radius or step given to the Dubins functions is malformed."""


@dataclass(frozen=True)
class DubinsPath:
    """A path of arcs of radius ``radius`` (m) and straight segments, flown forward from ``start``.

    ``word`` names the segments in order (``L`` left arc, ``S`` straight, ``R`` right arc);
    ``segments`` are their lengths in metres (arc length for arcs, so an arc turns
    ``segment / radius`` rad); ``length`` is the total in metres. Pose-to-pose paths have three
    letters, pose-to-point paths (free final heading) two.
    """

    word: str
    segments: tuple[float, ...]
    length: float
    start: Pose
    radius: float

    def __post_init__(self) -> None:
        if len(self.word) != len(self.segments) or set(self.word) - set(_CURVATURE_SIGN):
            raise DubinsInputError(
                f"Dubins word {self.word!r} must use the letters L, S, R, one per segment "
                f"(got {len(self.segments)} segments)"
            )
        if any(not (seg >= 0.0 and math.isfinite(seg)) for seg in self.segments):
            raise DubinsInputError(
                f"Dubins segment lengths must be finite and ≥ 0 m, got {self.segments}"
            )

    @property
    def end(self) -> Pose:
        """The pose (x_m, y_m, heading_rad) reached at the end; heading is not wrapped."""
        pose = self.start
        for letter, seg in zip(self.word, self.segments, strict=True):
            pose = _advance(pose, letter, seg, self.radius)
        return pose

    def pose_at(self, s_m: float) -> Pose:
        """The pose after flying ``s_m`` metres along the path (clamped to [0, length])."""
        remaining = min(max(float(s_m), 0.0), self.length)
        pose = self.start
        for letter, seg in zip(self.word, self.segments, strict=True):
            step = min(seg, remaining)
            pose = _advance(pose, letter, step, self.radius)
            remaining -= step
        return pose


# --------------------------------------------------------------------------- input checking


def _as_pose(value: Sequence[float] | np.ndarray, name: str) -> Pose:
    x_m, y_m, heading_rad = _as_floats(value, 3, name, "(x_m, y_m, heading_rad)")
    return (x_m, y_m, heading_rad)


def _as_point(value: Sequence[float] | np.ndarray, name: str) -> Point:
    x_m, y_m = _as_floats(value, 2, name, "(x_m, y_m)")
    return (x_m, y_m)


def _as_floats(
    value: Sequence[float] | np.ndarray, size: int, name: str, meaning: str
) -> tuple[float, ...]:
    try:
        if isinstance(value, (tuple, list)):  # the common case, without numpy's overhead
            numbers = tuple(map(float, value))
        else:
            numbers = tuple(float(v) for v in np.asarray(value, dtype=float).reshape(-1))
    except (TypeError, ValueError):
        numbers = ()
    if len(numbers) != size or not all(math.isfinite(v) for v in numbers):
        raise DubinsInputError(f"{name} must be {size} finite numbers {meaning}, got {value!r}")
    return numbers


def _check_radius(radius: float) -> float:
    r = float(radius)
    if not (r > 0.0 and math.isfinite(r)):
        raise DubinsInputError(f"Dubins turning radius must be finite and > 0 m, got {radius!r}")
    return r


# --------------------------------------------------------------------------- small geometry


def _mod2pi(angle_rad: float, tol: float) -> float:
    """``angle_rad`` wrapped to [0, 2π), with 2π − ε (ε ≤ tol) taken as 0: an arc of 2π − ε ends
    within ε (units of ρ) of where the zero arc does, so it is the rounding image of that."""
    wrapped = angle_rad % TWO_PI
    return 0.0 if wrapped >= TWO_PI - tol else wrapped


def _is_zero_turn(angle_rad: float, slack_rad: float) -> bool:
    """Whether ``angle_rad`` is within ``slack_rad`` of a multiple of 2π."""
    wrapped = angle_rad % TWO_PI
    return min(wrapped, TWO_PI - wrapped) <= slack_rad


def _tolerance(start: Pose, x_m: float, y_m: float, radius: float) -> float:
    """tol in units of ρ: ``_POSITION_TOL`` times the problem's size in units of ρ (at least 1),
    which sets the precision of its normalised coordinates."""
    scale = max(1.0, (abs(start[0]) + abs(start[1]) + abs(x_m) + abs(y_m)) / radius)
    return _POSITION_TOL * scale


def _to_start_frame(start: Pose, x_m: float, y_m: float, radius: float) -> Point:
    """(x_m, y_m) in the frame of ``start`` (origin there, +x along its heading), divided by ρ."""
    dx, dy = (x_m - start[0]) / radius, (y_m - start[1]) / radius
    c, s = math.cos(start[2]), math.sin(start[2])
    return (c * dx + s * dy, -s * dx + c * dy)


def _advance(pose: Pose, letter: str, seg_m: float, radius: float) -> Pose:
    """Fly ``seg_m`` metres of one segment: the chord form of (3.1) with u = κ·U/ρ, κ ∈ {1, 0, -1}.

    Integrating ẋ = cos ψ, ẏ = sin ψ, ψ̇ = κ/ρ over arc length s gives a chord of length
    s·sinc(Δψ/2) in direction ψ + Δψ/2 with Δψ = κs/ρ; this form has no cancellation for short arcs.
    """
    x, y, heading = pose
    turn = _CURVATURE_SIGN[letter] * seg_m / radius
    chord = seg_m * float(np.sinc(turn / TWO_PI))  # np.sinc(z) = sin(πz)/(πz)
    mid = heading + 0.5 * turn
    return (x + chord * math.cos(mid), y + chord * math.sin(mid), heading + turn)


# --------------------------------------------------------------------------- pose to pose
#
# Start frame, ρ = 1: start (0, 0, 0), goal (gx, gy, gh). Left circles are centred at
# pose + (−sin ψ, cos ψ), right circles at pose + (sin ψ, −cos ψ). Only the left-first words are
# written out; a right-first word is the left-first one of the goal mirrored in the x axis
# (gx, −gy, −gh), with the same segment lengths.


def _lsl(gx: float, gy: float, gh: float, tol: float) -> _Solution | None:
    # Outer tangent between the start and goal left circles: it runs parallel to v = c1 − c0.
    vx, vy = gx - math.sin(gh), gy + math.cos(gh) - 1.0
    p = math.hypot(vx, vy)
    if p <= tol:  # same circle: one left arc (the tangent direction is undefined)
        return (_mod2pi(gh, tol), 0.0, 0.0)
    h = math.atan2(vy, vx)
    # A straight re-aimed by δ misses the goal by p·δ: within tol it is aimed along the start
    # (first arc 0) or goal (last arc 0) heading, the short side of the 2π jump.
    if _is_zero_turn(h, tol / p):
        h = 0.0
    elif _is_zero_turn(gh - h, tol / p):
        h = gh
    return (_mod2pi(h, tol), p, _mod2pi(gh - h, tol))


def _lsr(gx: float, gy: float, gh: float, tol: float) -> _Solution | None:
    # Inner tangent from the start left circle c0 to the goal right circle c1. With h the heading
    # of the straight, c1 − c0 = Rot(h)·(p, −2), so |c1 − c0| ≥ 2 and p = √(|c1 − c0|² − 4).
    vx, vy = gx + math.sin(gh), gy - math.cos(gh) - 1.0
    dist = math.hypot(vx, vy)
    if dist < 2.0 - tol:
        return None
    p = math.sqrt(max(0.0, (dist - 2.0) * (dist + 2.0)))
    h = math.atan2(vy, vx) - math.atan2(-2.0, p)
    return (_mod2pi(h, tol), p, _mod2pi(h - gh, tol))


def _lrl(gx: float, gy: float, gh: float, tol: float) -> _Solution | None:
    # Left circles c0, c1 and a right circle m tangent to both: |m − c0| = |m − c1| = 2, so
    # D = |c1 − c0| ≤ 4. The triangle (c0, m, c1) has apex angle γ with sin(γ/2) = D/4; Dubins
    # showed the middle arc of an optimal CCC exceeds π, which picks the m with middle arc 2π − γ:
    # m on the left of c1 − c0, seen from c0 at angle φ + (π − γ)/2 (φ the direction of c1 − c0).
    # The first switch point is c0 + (m − c0)/2, where the heading is that angle + π/2.
    vx, vy = gx - math.sin(gh), gy + math.cos(gh) - 1.0
    dist = math.hypot(vx, vy)
    if dist > 4.0 + tol:
        return None
    half_gamma = math.atan2(dist, math.sqrt(max(0.0, (4.0 - dist) * (4.0 + dist))))
    phi = math.atan2(vy, vx)
    h1 = phi + (0.5 * math.pi - half_gamma) + 0.5 * math.pi  # heading at the first switch
    middle = TWO_PI - 2.0 * half_gamma
    return (_mod2pi(h1, tol), middle, _mod2pi(gh - (h1 - middle), tol))


_LEFT_FIRST: dict[str, Callable[[float, float, float, float], _Solution | None]] = {
    "LSL": _lsl,
    "LSR": _lsr,
    "LRL": _lrl,
}
_MIRROR = str.maketrans("LR", "RL")


def _pose_solution(word: str, gx: float, gy: float, gh: float, tol: float) -> _Solution | None:
    if word in _LEFT_FIRST:
        return _LEFT_FIRST[word](gx, gy, gh, tol)
    return _LEFT_FIRST[word.translate(_MIRROR)](gx, -gy, -gh, tol)


def _make_path(word: str, solution: _Solution, start: Pose, radius: float) -> DubinsPath:
    return DubinsPath(
        word=word,
        segments=tuple(radius * seg for seg in solution),
        length=radius * math.fsum(solution),
        start=start,
        radius=radius,
    )


def _pose_candidates(start: Pose, goal: Pose, radius: float) -> list[tuple[str, _Solution]]:
    gx, gy = _to_start_frame(start, goal[0], goal[1], radius)
    gh = goal[2] - start[2]
    tol = _tolerance(start, goal[0], goal[1], radius)
    candidates = []
    for word in POSE_WORDS:
        solution = _pose_solution(word, gx, gy, gh, tol)
        if solution is not None:
            candidates.append((word, solution))
    return candidates


def _shortest(candidates: list[tuple[str, _Solution]]) -> tuple[str, _Solution]:
    """The first candidate of least total length (``min`` keeps the first of equal keys)."""
    return min(candidates, key=lambda candidate: math.fsum(candidate[1]))


def dubins_paths(
    start: Sequence[float] | np.ndarray, goal: Sequence[float] | np.ndarray, radius: float
) -> tuple[DubinsPath, ...]:
    """Every feasible word's path from ``start`` to ``goal`` (poses x_m, y_m, heading_rad), in the
    order LSL, LSR, RSL, RSR, RLR, LRL; ``radius`` is the minimum turning radius in metres."""
    start_pose, rho = _as_pose(start, "start"), _check_radius(radius)
    candidates = _pose_candidates(start_pose, _as_pose(goal, "goal"), rho)
    return tuple(_make_path(word, sol, start_pose, rho) for word, sol in candidates)


def dubins_path(
    start: Sequence[float] | np.ndarray, goal: Sequence[float] | np.ndarray, radius: float
) -> DubinsPath:
    """The shortest Dubins path from ``start`` to ``goal`` (poses x_m, y_m, heading_rad) with
    turning radius ``radius`` (m). Ties go to the first word in LSL, LSR, RSL, RSR, RLR, LRL.
    Coincident poses give length 0 (word LSL, zero segments)."""
    start_pose, rho = _as_pose(start, "start"), _check_radius(radius)
    # LSL and RSR exist for every pair of poses, so the candidate list is never empty.
    word, solution = _shortest(_pose_candidates(start_pose, _as_pose(goal, "goal"), rho))
    return _make_path(word, solution, start_pose, rho)


def dubins_distance(
    start: Sequence[float] | np.ndarray, goal: Sequence[float] | np.ndarray, radius: float
) -> float:
    """Length in metres of the shortest Dubins path from ``start`` to ``goal``."""
    rho = _check_radius(radius)
    _, solution = _shortest(_pose_candidates(_as_pose(start, "start"), _as_pose(goal, "goal"), rho))
    return rho * math.fsum(solution)


# --------------------------------------------------------------------------- pose to point
#
# Free final heading (Bui, Souères, Boissonnat, Laumond 1994). In the start frame with ρ = 1 the
# turning circles are centred at cL = (0, 1) and cR = (0, −1); the target point is P.
#
# LS: arc on cL, then the tangent from the circle to P. With h the heading of the straight,
#     P − cL = Rot(h)·(s, −1), so s = √(|P − cL|² − 1) (P outside or on cL) and
#     h = atan2(P − cL) − atan2(−1, s); the arc is h mod 2π.
# LR: arc on cL up to a switch point, then a right arc on a circle c' tangent to cL (|c' − cL| = 2)
#     passing through P (|P − c'| = 1). c' is an intersection of those two circles: it exists when
#     1 ≤ D = |P − cL| ≤ 3 and lies at angle φ = atan2(P − cL) ± β from cL, where the triangle
#     (cL, c', P) with sides 2, D, 1 gives cos β = (3 + D²)/(4D), i.e. (Heron)
#     tan β = √((D+3)(D+1)(D−1)(3−D)) / (3 + D²). The switch point cL + (cos φ, sin φ) has heading
#     φ + π/2, so the left arc is (φ + π/2) mod 2π and the right arc, clockwise from the switch
#     point (seen from c' at φ + π) to P (seen at ψ = atan2(P − c')), is (φ + π − ψ) mod 2π.
# RS, RL: the same for the mirrored point (x, −y).


def _ls(px: float, py: float, tol: float) -> _Solution | None:
    wx, wy = px, py - 1.0
    s_sq = px * px + py * (py - 2.0)  # |P − cL|² − 1 without cancellation near the start
    if s_sq < -tol:
        return None
    s = math.sqrt(max(0.0, s_sq))
    return (_mod2pi(math.atan2(wy, wx) - math.atan2(-1.0, s), tol), s)


def _lr_both(px: float, py: float, tol: float) -> list[_Solution]:
    wx, wy = px, py - 1.0
    dist = math.hypot(wx, wy)
    if dist < 1.0 - tol or dist > 3.0 + tol:
        return []
    heron = max(0.0, (dist + 3.0) * (dist + 1.0) * (dist - 1.0) * (3.0 - dist))
    beta = math.atan2(math.sqrt(heron), 3.0 + dist * dist)
    base = math.atan2(wy, wx)
    solutions: list[_Solution] = []
    for phi in (base + beta, base - beta):
        cx, cy = 2.0 * math.cos(phi), 1.0 + 2.0 * math.sin(phi)
        psi = math.atan2(py - cy, px - cx)
        solutions.append((_mod2pi(phi + 0.5 * math.pi, tol), _mod2pi(phi + math.pi - psi, tol)))
    return solutions


def _point_solutions(word: str, px: float, py: float, tol: float) -> list[_Solution]:
    if word in ("RS", "RL"):
        py = -py
    if word in ("LS", "RS"):
        solution = _ls(px, py, tol)
        return [] if solution is None else [solution]
    return _lr_both(px, py, tol)


def _point_candidates(start: Pose, point: Point, radius: float) -> list[tuple[str, _Solution]]:
    px, py = _to_start_frame(start, point[0], point[1], radius)
    tol = _tolerance(start, point[0], point[1], radius)
    if math.hypot(px, py) <= tol:
        # The start itself, to the input's precision; as for coincident poses (where LSL and RSR
        # see one circle), the answer is the empty path, not a full loop.
        return [("LS", (0.0, 0.0))]
    return [
        (word, solution) for word in POINT_WORDS for solution in _point_solutions(word, px, py, tol)
    ]


def dubins_paths_to_point(
    start: Sequence[float] | np.ndarray, point: Sequence[float] | np.ndarray, radius: float
) -> tuple[DubinsPath, ...]:
    """Every feasible CS / CC path from the pose ``start`` to ``point`` (x_m, y_m) with free final
    heading, in the order LS, RS, LR (two), RL (two)."""
    start_pose, rho = _as_pose(start, "start"), _check_radius(radius)
    candidates = _point_candidates(start_pose, _as_point(point, "point"), rho)
    return tuple(_make_path(word, sol, start_pose, rho) for word, sol in candidates)


def dubins_path_to_point(
    start: Sequence[float] | np.ndarray, point: Sequence[float] | np.ndarray, radius: float
) -> DubinsPath:
    """The shortest path from the pose ``start`` to ``point`` (x_m, y_m), final heading free
    (3.5.4); ``path.end[2]`` is the arrival heading. A point equal to the start position gives
    length 0 (word LS, zero segments).

    With the final heading free, Pontryagin's transversality condition makes the heading costate
    vanish at the end, and Bui, Souères, Boissonnat and Laumond (1994) show that the optimum is
    then CS (LS, RS) or CC (LR, RL). In the start frame scaled by 1/ρ, with circle centres
    cL = (0, 1), cR = (0, −1) and the point P:

    * LS exists when P is on or outside cL: the straight has length s = √(|P − cL|² − 1) and
      heading h = atan2(P − cL) − atan2(−1, s) (since P − cL = Rot(h)·(s, −1)); the arc is h.
    * LR is an arc on cL, then a right arc on a circle c' with |c' − cL| = 2 (tangent to cL) and
      |P − c'| = 1 (through P). It exists when 1 ≤ D = |P − cL| ≤ 3; c' lies at angle
      φ = atan2(P − cL) ± β with cos β = (3 + D²)/(4D) (law of cosines in the triangle cL, c', P,
      evaluated as an atan2 through Heron's formula). The left arc is φ + π/2, the right arc
      φ + π − atan2(P − c'), both mod 2π; both signs of β are candidates.
    * RS, RL are LS, LR for the point mirrored in the x axis.

    A point strictly inside cR makes RS infeasible (and inside cL, LS): that is where the CC
    forms are needed, computed exactly rather than by sweeping final headings."""
    start_pose, rho = _as_pose(start, "start"), _check_radius(radius)
    # A point cannot be strictly inside both turning circles, so LS or RS always exists.
    word, solution = _shortest(_point_candidates(start_pose, _as_point(point, "point"), rho))
    return _make_path(word, solution, start_pose, rho)


def dubins_distance_to_point(
    start: Sequence[float] | np.ndarray, point: Sequence[float] | np.ndarray, radius: float
) -> float:
    """Length in metres of the shortest path from the pose ``start`` to ``point``, heading free."""
    rho = _check_radius(radius)
    candidates = _point_candidates(_as_pose(start, "start"), _as_point(point, "point"), rho)
    return rho * math.fsum(_shortest(candidates)[1])


def dubins_distances_to_points(
    start: Sequence[float] | np.ndarray,
    points: Sequence[Sequence[float]] | np.ndarray,
    radius: float,
) -> np.ndarray:
    """Free-final-heading distances (m) from the pose ``start`` to each row of ``points`` (k, 2)."""
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise DubinsInputError(f"points must have shape (k, 2) in metres, got {pts.shape}")
    return np.array([dubins_distance_to_point(start, p, radius) for p in pts], dtype=float)


# --------------------------------------------------------------------------- sampling


def sample_path(path: DubinsPath, step_m: float) -> np.ndarray:
    """Poses (x_m, y_m, heading_rad) along ``path`` at equal arc-length spacing of at most
    ``step_m`` metres, first row the start and last row the end (two rows even for a path of
    length 0). Headings are continuous (not wrapped), starting at ``path.start[2]``; since chords
    are never longer than arcs, consecutive points are at most ``step_m`` apart."""
    step = float(step_m)
    if not (step > 0.0 and math.isfinite(step)):
        raise DubinsInputError(f"sampling step must be finite and > 0 m, got {step_m!r}")
    n_intervals = max(1, math.ceil(path.length / step))
    if n_intervals >= _MAX_SAMPLES:
        raise DubinsInputError(
            f"sampling a {path.length:.1f} m path every {step} m needs {n_intervals} points; "
            f"use a step of at least {path.length / _MAX_SAMPLES:.3g} m"
        )
    s_m = path.length * np.arange(n_intervals + 1) / n_intervals
    out = np.empty((n_intervals + 1, 3))
    seg_start_s = 0.0
    pose = path.start
    taken = np.zeros(n_intervals + 1, dtype=bool)
    for index, (letter, seg) in enumerate(zip(path.word, path.segments, strict=True)):
        last = index == len(path.word) - 1
        in_seg = ~taken & ((s_m <= seg_start_s + seg) | last)
        local = np.clip(s_m[in_seg] - seg_start_s, 0.0, seg)
        out[in_seg] = _advance_many(pose, letter, local, path.radius)
        taken |= in_seg
        pose = _advance(pose, letter, seg, path.radius)
        seg_start_s += seg
    out[-1] = path.end  # the exact end, free of the rounding of s_m
    return out


def _advance_many(pose: Pose, letter: str, seg_m: np.ndarray, radius: float) -> np.ndarray:
    """:func:`_advance` for many distances along one segment from the same pose."""
    turn = _CURVATURE_SIGN[letter] * seg_m / radius
    chord = seg_m * np.sinc(turn / TWO_PI)
    mid = pose[2] + 0.5 * turn
    return np.column_stack(
        (pose[0] + chord * np.cos(mid), pose[1] + chord * np.sin(mid), pose[2] + turn)
    )
