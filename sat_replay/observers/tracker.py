"""Tracks from unlabelled detections: association, M-of-N confirmation and deletion.

The thesis's observers (5.3) know which target each detection comes from. A real sensor gives
positions without identities, misses targets and reports false alarms, so the number of
targets is itself unknown. :class:`TrackManager` keeps a bank of Kalman filters (5.4)-(5.5)
whose ids it allocates itself, and at every scan:

1. predicts every track (5.4) and gates the scan's detections against it
   (:mod:`sat_replay.observers.association`);
2. associates them, by global nearest neighbour or JPDA (``TrackerSettings.association``), and
   updates the tracks (5.5), or, for JPDA, by the probabilistic data association update
   (:meth:`~sat_replay.observers.kalman.KalmanBank.update_pda`);
3. matches the detections no track explains (GNN: not assigned; JPDA: in no gate) to the
   previous scan's unexplained ones, the *candidates*: a candidate is the filter (5.4a)-(5.4b)
   started at its detection and predicted to now, and a detection in its chi-square gate makes
   it a tentative track with two hits (two-point initiation, by GNN between candidates and
   detections). The detections left over are the next scan's candidates. A false alarm,
   uniform in the FOV, rarely falls in a gate of the previous scan's (a few metres wide), so
   clutter seldom becomes even a tentative track;
4. scores each track's scan as a hit or a miss when its predicted position is in a UAV's FOV
   (or it was hit): a tentative track is confirmed after ``confirm_hits`` hits in its last
   ``confirm_window`` such scans (M of N, the initiating pair counting two) and deleted when it
   can no longer be (``confirm_window`` scans without being confirmed) or when
   ``tentative_max_age_s`` pass without a hit; a confirmed track is deleted after
   ``delete_misses`` consecutive misses, or when the trace of its position covariance passes
   ``delete_trace_m2`` (the target is lost: its estimate no longer says where to look).

A scan holds a few tracks near the UAV and a few detections, so its work is Python floats,
each formula rounded as its array form in :mod:`sat_replay.observers.association`: a track
whose predicted position is farther from every UAV than the detections are, plus its gate's
radius, gates nothing and is only scored; the others' innovations and gates are floats. The
prediction of every track, JPDA's update, and the births and deaths of a scan are one bank
call each.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import TypeVar

import numpy as np

from sat_replay.observers.association import (
    gate_threshold,
    gnn_of_gated,
    innovations_of,
    inverse_2x2,
    jpda_weights,
    likelihood_ratios,
    mahalanobis2,
)
from sat_replay.observers.kalman import KalmanBank, ncv_transition
from sat_replay.observers.wrap import Torus, is_periodic
from sat_replay.types import ASSOCIATIONS, Area, Detection, TrackEstimate

_T = TypeVar("_T")
_Point = Sequence[float]  # (x, y) in metres
_Points = np.ndarray | Sequence[_Point]
_GATE_SLACK = 1e-9
"""Relative slack of the distance screens before a gate (rounding only: never a gate)."""

MIN_CLUTTER_PER_SCAN = 0.01
"""JPDA's clutter density when no clutter is expected: a small floor, so that a detection far
out in a gate still weighs less than a miss instead of dividing by zero."""


@dataclass(frozen=True)
class TrackerSettings:
    """How detections without identity become tracks (module notes); ``p_detect`` and
    ``clutter_per_scan`` are what the tracker assumes of the sensor (JPDA's weights)."""

    association: str = "gnn"
    gate_probability: float = 0.99
    confirm_hits: int = 3
    confirm_window: int = 5
    delete_misses: int = 6
    delete_trace_m2: float = 1e6
    tentative_max_age_s: float = 5.0
    p_detect: float = 1.0
    clutter_per_scan: float = 0.0

    def __post_init__(self) -> None:
        if self.association not in ASSOCIATIONS:
            raise ValueError(f"association must be one of {ASSOCIATIONS}, got {self.association!r}")
        if not 2 <= self.confirm_hits <= self.confirm_window <= 62:
            raise ValueError(
                "confirm_hits (M) and confirm_window (N) need 2 <= M <= N <= 62, got "
                f"{self.confirm_hits} and {self.confirm_window}"
            )
        gate_threshold(self.gate_probability)  # raises on a bad probability


@dataclass
class _Book:
    """Per-track bookkeeping, aligned with the bank's rows (increasing ids), in Python lists:
    a scan updates a handful of tracks, for which list items cost less than array calls."""

    confirmed: list[bool]
    window: list[int]  # bit mask: hits among the last confirm_window scanned scans
    scanned: list[int]  # scans in which the track was in a FOV or hit
    misses: list[int]  # consecutive misses in a FOV

    @classmethod
    def empty(cls) -> _Book:
        return cls([], [], [], [])

    def keep(self, alive: list[bool]) -> None:
        def kept(values: list[_T]) -> list[_T]:
            return [v for v, a in zip(values, alive, strict=True) if a]

        self.confirmed, self.window = kept(self.confirmed), kept(self.window)
        self.scanned, self.misses = kept(self.scanned), kept(self.misses)

    def born(self, n: int, confirmed: bool) -> None:
        """n tracks started from two hits."""
        self.confirmed += [confirmed] * n
        self.window += [3] * n
        self.scanned += [2] * n
        self.misses += [0] * n


class TrackManager:
    """Tracks of targets seen through unlabelled detections (module notes).

    Args:
        settings: association and track management rules.
        q_continuous, r, dt_s, v_range_mps, area: the filters' model, as for
            :class:`~sat_replay.observers.kalman.KalmanBank`.
        fov_radius_m: the sensor's FOV radius, for the misses and JPDA's clutter density.
        first_track_id: the id of the first track started; later ones count up.
    """

    def __init__(
        self,
        settings: TrackerSettings,
        q_continuous: np.ndarray,
        r: np.ndarray,
        dt_s: float,
        v_range_mps: tuple[float, float],
        area: Area | None,
        fov_radius_m: float,
        first_track_id: int = 0,
    ) -> None:
        self.settings = settings
        self.bank = KalmanBank(q_continuous, r, dt_s, v_range_mps, area)
        self._dt_s = float(dt_s)
        self._r = np.asarray(r, dtype=float)
        r00, r01, r10, r11 = self._r.ravel().tolist()
        self._r_flat = (r00, r01, r10, r11)
        self._r_trace = r00 + r11
        self._torus = Torus.from_area(area) if area is not None and is_periodic(area) else None
        # the difference of two positions (the shortest periodic one on a wrapping area)
        self._delta = _plain_delta if self._torus is None else self._torus.delta_xy
        # Torus.delta_xy inline where a scan takes many differences: below the short lengths
        # a difference is its own shortest one (never, off a torus), else less the periods
        self._short_xy = (math.inf, math.inf) if self._torus is None else self._torus.short_xy
        self._period_xy = (math.inf, math.inf) if self._torus is None else self._torus.period_xy
        self._lower_x = 0.0 if self._torus is None else float(self._torus.lower_m[0])
        self._fov2 = float(fov_radius_m) ** 2
        self._gamma = gate_threshold(settings.gate_probability)
        clutter = max(settings.clutter_per_scan, MIN_CLUTTER_PER_SCAN)
        self._clutter_density = clutter / (math.pi * self._fov2)
        self._miss_weight = 1.0 - settings.p_detect * settings.gate_probability
        self._window_mask = (1 << settings.confirm_window) - 1
        self._next_id = int(first_track_id)
        self._book = _Book.empty()
        self._candidates: list[_Point] = []  # the previous scan's unexplained detections
        self._candidates_t_s = 0.0
        self._candidate_gates: dict[int, tuple[tuple[float, float, float, float], float]] = {}

    def __len__(self) -> int:
        return len(self.bank)

    @property
    def active(self) -> bool:
        """Whether a scan without detections still has work (tracks or candidates)."""
        return len(self.bank) > 0 or len(self._candidates) > 0

    @property
    def n_confirmed(self) -> int:
        return sum(self._book.confirmed)

    def add_track(self, mean: np.ndarray, covariance: np.ndarray, t_s: float) -> int:
        """Start a confirmed track from a known estimate; returns its id."""
        track_id = self._next_id
        self._next_id += 1
        self.bank.add_track(track_id, mean, covariance, t_s)
        self._book.born(1, confirmed=True)
        return track_id

    def predict(self, t_s: float) -> None:
        """Advance to ``t_s`` without a scan (5.4)."""
        self.bank.step(t_s)

    def scan(self, t_s: float, uav_xy: _Points, z: _Points) -> None:
        """Advance to ``t_s`` and fuse one step's scans: UAV positions (k, 2), unlabelled
        detections z (d, 2), as arrays or sequences of (x, y)."""
        bank = self.bank
        bank.step(t_s)
        detections = _listed(z)
        if len(bank):
            blocks = bank.position_blocks().tolist()  # x, y, P00, P01, P10, P11 per track
            uavs = _listed(uav_xy)
            in_fov, near = self._reach(blocks, uavs, detections)
            gated = self._gated(blocks, near, detections)
            hit: set[int] = set()
            if gated:
                hit, explained = self._associate(blocks, gated, detections)
                detections = [z_j for j, z_j in enumerate(detections) if j not in explained]
            self._score(hit, in_fov, blocks)
        self._initiate(t_s, detections)

    def _reach(
        self, blocks: list[_Point], uavs: list[_Point], detections: list[_Point]
    ) -> tuple[list[bool], list[int]]:
        """(whether each track's predicted position is in a UAV's FOV, the rows of the tracks
        that may gate a detection). Every detection lies within ``reach`` of a UAV, so a track
        farther than reach plus its gate's radius from every UAV gates none: most scans then
        compute no innovation at all, and the cost grows with tracks plus detections, not
        their product."""
        to_uavs = self._nearest2(blocks, uavs)
        in_fov = [d2 <= self._fov2 for d2 in to_uavs]
        if not detections:
            return in_fov, []
        reach = math.sqrt(max(self._nearest2(detections, uavs)))
        slack, gamma, r_trace = 1.0 + _GATE_SLACK, self._gamma, self._r_trace
        near = [  # reach plus the gate's radius, as _gate_radius gives it
            row
            for row, (d2, block) in enumerate(zip(to_uavs, blocks, strict=True))
            if math.sqrt(d2) <= slack * (reach + math.sqrt(gamma * (block[2] + block[5] + r_trace)))
        ]
        return in_fov, near

    def _nearest2(self, points: list[_Point], uavs: list[_Point]) -> list[float]:
        """The squared distance from each point (x, y, ...) to its nearest UAV, as the FOV
        test takes it."""
        delta = self._delta
        if len(uavs) == 1:  # one UAV: its distance (min(inf, d2) is d2)
            (u, v), out = uavs[0], []
            (sx, sy), (px, py), floor = self._short_xy, self._period_xy, math.floor
            for point in points:
                dx, dy = u - point[0], v - point[1]
                # Torus.delta_xy by component: a short one is its own shortest difference
                if not -sx < dx < sx:
                    dx = dx - px * floor(dx / px + 0.5)
                if not -sy < dy < sy:
                    dy = dy - py * floor(dy / py + 0.5)
                out.append(dx * dx + dy * dy)
            return out
        out = []
        for point in points:
            x, y = point[0], point[1]
            nearest = math.inf
            for u, v in uavs:
                dx, dy = delta(u - x, v - y)
                nearest = min(nearest, dx * dx + dy * dy)
            out.append(nearest)
        return out

    def _gate_radius(self, p00: float, p11: float) -> float:
        """A radius no gated innovation exceeds: d2 >= |nu|^2 / lambda_max(S) and
        lambda_max(S) <= tr(S) = tr(P_pos) + tr(R)."""
        return math.sqrt(self._gamma * (p00 + p11 + self._r_trace))

    def _gated(
        self, blocks: list[_Point], near: list[int], detections: list[_Point]
    ) -> list[tuple[int, int, float]]:
        """(track row, detection, d2) of every pair in the gate d2 <= gamma, in increasing
        row then detection; d2 as :func:`~sat_replay.observers.association.innovations_of`
        gives it (the same floats, in floats: a scan has a few such pairs)."""
        r00, r01, r10, r11 = self._r_flat
        slack = 1.0 + _GATE_SLACK
        sx, sy = self._short_xy
        gated = []
        for row in near:
            x, y, p00, p01, p10, p11 = blocks[row]
            radius2 = slack * self._gate_radius(p00, p11) ** 2
            s_inv: tuple[float, float, float, float] | None = None
            for j, (zx, zy) in enumerate(detections):
                dx, dy = zx - x, zy - y  # nu = z - C xi-
                if not (-sx < dx < sx and -sy < dy < sy):  # else its own shortest difference
                    dx, dy = self._delta(dx, dy)
                if dx * dx + dy * dy > radius2:
                    continue
                if s_inv is None:  # S = C P- C^T + R
                    s_inv = inverse_2x2(p00 + r00, p01 + r01, p10 + r10, p11 + r11)
                d2 = mahalanobis2(dx, dy, s_inv)
                if d2 <= self._gamma:
                    gated.append((row, j, d2))
        return gated

    def _associate(
        self,
        blocks: list[_Point],
        gated: list[tuple[int, int, float]],
        detections: list[_Point],
    ) -> tuple[set[int], set[int]]:
        """Update the tracks from their gated detections; (rows hit, detections explained:
        GNN's assigned ones, JPDA's gated ones)."""
        ids = self.bank.target_ids
        if self.settings.association == "gnn":
            pairs = gnn_of_gated(gated, self._gamma)
            self.bank.step(
                self.bank.t_s or 0.0,
                [Detection(ids[t], detections[j][0], detections[j][1]) for t, j in pairs],
            )
            return {t for t, _ in pairs}, {j for _, j in pairs}
        rows = sorted({t for t, _, _ in gated})
        nu = np.array(
            [
                [self._delta(zx - blocks[t][0], zy - blocks[t][1]) for zx, zy in detections]
                for t in rows
            ]
        )  # the hit rows against every detection, as association.innovations lays them out
        position_blocks = np.array([blocks[t][2:] for t in rows]).reshape(-1, 2, 2)
        inn = innovations_of(nu, position_blocks, self._r)
        ratios = likelihood_ratios(inn, self._gamma, self.settings.p_detect, self._clutter_density)
        beta = jpda_weights(ratios, self._miss_weight)
        b = beta[:, 1:]
        nu_mean = np.einsum("td,tdi->ti", b, nu)
        second = np.einsum("td,tdi,tdj->tij", b, nu, nu)
        self.bank.update_pda([ids[t] for t in rows], nu_mean, second, beta[:, 0])
        return set(rows), {j for _, j, _ in gated}

    def _score(self, hit: set[int], in_fov: list[bool], blocks: list[_Point]) -> None:
        """M-of-N confirmation and deletion (module notes), track by track: a scan scores a
        handful of tracks. ``blocks``: the predicted position blocks (the traces, unless a
        track was updated)."""
        s, b = self.settings, self._book
        if hit:
            traces_m2 = self.bank.position_traces().tolist()
        else:
            traces_m2 = [block[2] + block[5] for block in blocks]  # tr(P_pos) (3.11)
        ages = [] if all(b.confirmed) else self.bank.ages_s().tolist()  # tentative ones only
        alive = []
        for row, scanned_now in enumerate(in_fov):
            was_hit = row in hit
            if scanned_now or was_hit:
                b.window[row] = ((b.window[row] << 1) | was_hit) & self._window_mask
                b.scanned[row] += 1
                b.misses[row] = 0 if was_hit else b.misses[row] + 1
                b.confirmed[row] = b.confirmed[row] or b.window[row].bit_count() >= s.confirm_hits
            if b.confirmed[row]:
                dead = b.misses[row] >= s.delete_misses or traces_m2[row] > s.delete_trace_m2
            else:
                dead = b.scanned[row] >= s.confirm_window or ages[row] > s.tentative_max_age_s
            alive.append(not dead)
        if not all(alive):
            ids = self.bank.target_ids
            self.bank.remove_many(i for i, a in zip(ids, alive, strict=True) if not a)
            b.keep(alive)

    def _initiate(self, t_s: float, z: list[_Point]) -> None:
        """Two-point initiation (module notes): candidates gated against z become tentative
        tracks; the detections left over become the candidates."""
        previous = self._candidates
        steps = round((t_s - self._candidates_t_s) / self._dt_s)
        self._candidates, self._candidates_t_s = z, t_s
        if not (previous and z) or steps <= 0:
            return
        s_inv, radius2 = self._candidate_gate(steps)
        gated = []
        for c, j, dx, dy in self._candidate_pairs(previous, z, math.sqrt(radius2)):
            if dx * dx + dy * dy <= radius2:
                d2 = mahalanobis2(dx, dy, s_inv)
                if d2 <= self._gamma:
                    gated.append((c, j, d2))
        if not gated:
            return
        pairs = gnn_of_gated(gated, self._gamma)
        ids = list(range(self._next_id, self._next_id + len(pairs)))
        self._next_id += len(pairs)
        first = np.array([previous[c] for c, _ in pairs])
        self.bank.start_predicted(ids, first, steps)  # (5.4a)-(5.4b), predicted (5.4)
        self.bank.step(
            t_s, [Detection(i, z[j][0], z[j][1]) for i, (_, j) in zip(ids, pairs, strict=True)]
        )
        self._book.born(len(pairs), confirmed=self.settings.confirm_hits <= 2)
        used = {j for _, j in pairs}
        self._candidates = [z_j for j, z_j in enumerate(z) if j not in used]

    def _candidate_pairs(
        self, previous: list[_Point], z: list[_Point], radius_m: float
    ) -> Iterator[tuple[int, int, float, float]]:
        """(candidate, detection, nu = z - candidate) of the pairs whose x differ by at most
        ``radius_m`` (and a rounding's slack), in increasing candidate then detection. A sweep
        over the detections sorted by x: a gate is a few metres wide, the FOV a few hundred, so
        a candidate meets one detection or none. On a wrapping area the x are taken modulo
        the width, the window wraps with them, and nu is the shortest periodic difference."""
        width = self._period_xy[0]
        periodic = self._torus is not None
        half = radius_m * (1.0 + _GATE_SLACK) + (_GATE_SLACK * width if periodic else 0.0)
        if periodic and not 2.0 * half < width:  # the window would cover the period
            for c, (cx, cy) in enumerate(previous):
                for j, (zx, zy) in enumerate(z):
                    yield c, j, *self._delta(zx - cx, zy - cy)
            return
        x0 = self._lower_x
        x_of = [(point[0] - x0) % width for point in z] if periodic else [p[0] for p in z]
        order = sorted(range(len(z)), key=x_of.__getitem__)
        xs = [x_of[j] for j in order]
        left, right = bisect.bisect_left, bisect.bisect_right
        for c, (cx, cy) in enumerate(previous):
            x = (cx - x0) % width if periodic else cx
            found = order[left(xs, x - half) : right(xs, x + half)]
            if periodic and x - half < 0.0:  # the window's part across the left edge
                found += order[left(xs, x - half + width) :]
            if periodic and x + half >= width:  # and across the right edge
                found += order[: right(xs, x + half - width)]
            for j in sorted(found):  # usually none: no detection within the gate's width
                zx, zy = z[j]
                yield c, j, *self._delta(zx - cx, zy - cy)

    def _candidate_gate(self, steps: int) -> tuple[tuple[float, float, float, float], float]:
        """S^-1 of a candidate ``steps`` steps after its detection: P_0 (5.4b) predicted
        (5.4), plus R; the same for every candidate. Also the squared radius that no gated
        innovation exceeds (gamma tr(S), as :meth:`_gate_radius`)."""
        gate = self._candidate_gates.get(steps)
        if gate is None:
            A, q_k = ncv_transition(self._dt_s), self.bank.process_noise_step
            P = self.bank.initial_covariance
            for _ in range(steps):
                P = A @ P @ A.T + q_k  # (5.4b)
            S = P[:2, :2] + self._r
            i00, i01, i10, i11 = np.linalg.inv(S).ravel().tolist()
            gate = (i00, i01, i10, i11), (1.0 + _GATE_SLACK) * self._gamma * float(np.trace(S))
            if len(self._candidate_gates) < 64:
                self._candidate_gates[steps] = gate
        return gate

    def tracks(self) -> tuple[tuple[TrackEstimate, ...], tuple[TrackEstimate, ...]]:
        """(confirmed, tentative) tracks, each in increasing id."""
        all_tracks = self.bank.tracks()
        confirmed = self._book.confirmed
        return (
            tuple(t for t, c in zip(all_tracks, confirmed, strict=True) if c),
            tuple(t for t, c in zip(all_tracks, confirmed, strict=True) if not c),
        )


def _listed(points: _Points) -> list[_Point]:
    return points.tolist() if isinstance(points, np.ndarray) else list(points)


def _plain_delta(dx_m: float, dy_m: float) -> tuple[float, float]:
    return dx_m, dy_m


def tracks_in_reach(
    tracks: tuple[TrackEstimate, ...], max_trace_m2: float, max_age_s: float
) -> tuple[TrackEstimate, ...]:
    """The tracks a planner still plans for: those whose position uncertainty tr(P_pos) (3.11)
    is at most ``max_trace_m2`` and whose last update is at most ``max_age_s`` old (0: no
    limit). The others are lost, as the thesis's SaT treats a track unlikely to be found in
    the FOV (5.6.1): visiting its estimate is unlikely to find it, so it is left out of the
    problem (the probability map searches for it again once the observers drop it)."""
    trace_limit = max_trace_m2 if max_trace_m2 > 0 else math.inf
    age_limit = max_age_s if max_age_s > 0 else math.inf
    return tuple(
        t for t in tracks if t.position_uncertainty_m2 <= trace_limit and t.age_s <= age_limit
    )
