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

Every scan costs a fixed handful of numpy calls on (tracks x detections) arrays; the births and
deaths of a scan are one bank call each.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sat_replay.observers.association import (
    gate_threshold,
    gnn,
    innovations,
    jpda_weights,
    likelihood_ratios,
)
from sat_replay.observers.kalman import KalmanBank, ncv_transition
from sat_replay.observers.wrap import Torus, is_periodic
from sat_replay.types import ASSOCIATIONS, Area, Detection, TrackEstimate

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
    """Per-track bookkeeping, aligned with the bank's rows (increasing ids)."""

    confirmed: np.ndarray  # bool
    window: np.ndarray  # int64 bit mask: hits among the last confirm_window scanned scans
    scanned: np.ndarray  # int64 scans in which the track was in a FOV or hit
    misses: np.ndarray  # int64 consecutive misses in a FOV

    @classmethod
    def empty(cls) -> _Book:
        return cls(
            np.empty(0, bool), np.empty(0, np.int64), np.empty(0, np.int64), np.empty(0, np.int64)
        )

    def keep(self, mask: np.ndarray) -> None:
        self.confirmed, self.window = self.confirmed[mask], self.window[mask]
        self.scanned, self.misses = self.scanned[mask], self.misses[mask]

    def born(self, n: int, confirmed: bool) -> None:
        """n tracks started from two hits."""
        self.confirmed = np.concatenate([self.confirmed, np.full(n, confirmed)])
        self.window = np.concatenate([self.window, np.full(n, 3, np.int64)])
        self.scanned = np.concatenate([self.scanned, np.full(n, 2, np.int64)])
        self.misses = np.concatenate([self.misses, np.zeros(n, np.int64)])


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
        self._torus = Torus.from_area(area) if area is not None and is_periodic(area) else None
        self._fov2 = float(fov_radius_m) ** 2
        self._gamma = gate_threshold(settings.gate_probability)
        clutter = max(settings.clutter_per_scan, MIN_CLUTTER_PER_SCAN)
        self._clutter_density = clutter / (math.pi * self._fov2)
        self._miss_weight = 1.0 - settings.p_detect * settings.gate_probability
        self._window_mask = (1 << settings.confirm_window) - 1
        self._next_id = int(first_track_id)
        self._book = _Book.empty()
        self._candidates = np.empty((0, 2))
        self._candidates_t_s = 0.0
        self._candidate_gates: dict[int, np.ndarray] = {}  # steps -> S^-1 of a candidate

    def __len__(self) -> int:
        return len(self.bank)

    @property
    def active(self) -> bool:
        """Whether a scan without detections still has work (tracks or candidates)."""
        return len(self.bank) > 0 or len(self._candidates) > 0

    @property
    def n_confirmed(self) -> int:
        return int(self._book.confirmed.sum())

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

    def scan(self, t_s: float, uav_xy: np.ndarray, z: np.ndarray) -> None:
        """Advance to ``t_s`` and fuse one step's scans: UAV positions (k, 2), unlabelled
        detections z (d, 2)."""
        bank = self.bank
        bank.step(t_s)
        if len(bank):
            hit = np.zeros(len(bank), dtype=bool)
            explained = np.zeros(len(z), dtype=bool)
            if len(z):
                hit, explained = self._associate(z)
            self._score(hit, self._in_fov(uav_xy) | hit)
            z = z[~explained]
        self._initiate(t_s, z)

    def _associate(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Update the tracks from z; (hit per track, explained per detection)."""
        bank = self.bank
        means, covs = bank.means(), bank.covariances()
        inn = innovations(means[:, :2], covs[:, :2, :2], self._r, z, self._torus)
        ids = bank.target_ids
        if self.settings.association == "gnn":
            hit = np.zeros(len(means), dtype=bool)
            explained = np.zeros(len(z), dtype=bool)
            pairs = gnn(inn.d2, self._gamma)
            if pairs:
                t_rows, d_rows = zip(*pairs, strict=True)
                hit[list(t_rows)] = True
                explained[list(d_rows)] = True
                bank.step(
                    bank.t_s or 0.0,
                    [Detection(ids[t], float(z[j, 0]), float(z[j, 1])) for t, j in pairs],
                )
            return hit, explained
        ratios = likelihood_ratios(inn, self._gamma, self.settings.p_detect, self._clutter_density)
        gated = ratios > 0.0
        hit = np.asarray(gated.any(axis=1))
        explained = np.asarray(gated.any(axis=0))
        if hit.any():
            beta = jpda_weights(ratios[hit], self._miss_weight)
            nu = inn.nu[hit]
            b = beta[:, 1:]
            nu_mean = np.einsum("td,tdi->ti", b, nu)
            second = np.einsum("td,tdi,tdj->tij", b, nu, nu)
            rows = np.flatnonzero(hit).tolist()
            bank.update_pda([ids[t] for t in rows], nu_mean, second, beta[:, 0])
        return hit, explained

    def _in_fov(self, uav_xy: np.ndarray) -> np.ndarray:
        positions = self.bank.means()[:, :2]
        d = positions[None, :, :] - uav_xy[:, None, :]
        if self._torus is not None:
            d = self._torus.delta(d)
        return (np.einsum("uti,uti->ut", d, d) <= self._fov2).any(axis=0)

    def _score(self, hit: np.ndarray, scanned: np.ndarray) -> None:
        """M-of-N confirmation and deletion (module notes)."""
        s, b = self.settings, self._book
        b.window = np.where(scanned, ((b.window << 1) | hit) & self._window_mask, b.window)
        b.scanned = b.scanned + scanned
        b.misses = np.where(hit, 0, b.misses + (scanned & ~hit))
        b.confirmed = b.confirmed | (np.bitwise_count(b.window) >= s.confirm_hits)
        tentative_dead = ~b.confirmed & (
            (b.scanned >= s.confirm_window) | (self.bank.ages_s() > s.tentative_max_age_s)
        )
        lost = self.bank.position_traces() > s.delete_trace_m2
        confirmed_dead = b.confirmed & ((b.misses >= s.delete_misses) | lost)
        dead = tentative_dead | confirmed_dead
        if dead.any():
            ids = np.asarray(self.bank.target_ids)
            self.bank.remove_many(ids[dead].tolist())
            b.keep(~dead)

    def _initiate(self, t_s: float, z: np.ndarray) -> None:
        """Two-point initiation (module notes): candidates gated against z become tentative
        tracks; the detections left over become the candidates."""
        previous = self._candidates
        steps = round((t_s - self._candidates_t_s) / self._dt_s)
        self._candidates, self._candidates_t_s = z, t_s
        if not (len(previous) and len(z)) or steps <= 0:
            return
        nu = z[None, :, :] - previous[:, None, :]
        if self._torus is not None:
            nu = self._torus.delta(nu)
        d2 = np.einsum("cdi,ij,cdj->cd", nu, self._candidate_gate(steps), nu)
        pairs = gnn(d2, self._gamma)
        if not pairs:
            return
        first = previous[[c for c, _ in pairs]]
        ids = list(range(self._next_id, self._next_id + len(pairs)))
        self._next_id += len(pairs)
        self.bank.start_predicted(ids, first, steps)  # (5.4a)-(5.4b), predicted (5.4)
        self.bank.step(
            t_s,
            [
                Detection(i, float(z[j, 0]), float(z[j, 1]))
                for i, (_, j) in zip(ids, pairs, strict=True)
            ],
        )
        self._book.born(len(pairs), confirmed=self.settings.confirm_hits <= 2)
        used = np.ones(len(z), dtype=bool)
        used[[j for _, j in pairs]] = False
        self._candidates = z[used]

    def _candidate_gate(self, steps: int) -> np.ndarray:
        """S^-1 of a candidate ``steps`` steps after its detection: P_0 (5.4b) predicted
        (5.4), plus R; the same for every candidate."""
        s_inv = self._candidate_gates.get(steps)
        if s_inv is None:
            A, q_k = ncv_transition(self._dt_s), self.bank.process_noise_step
            P = self.bank.initial_covariance
            for _ in range(steps):
                P = A @ P @ A.T + q_k  # (5.4b)
            s_inv = np.linalg.inv(P[:2, :2] + self._r)
            if len(self._candidate_gates) < 64:
                self._candidate_gates[steps] = s_inv
        return s_inv

    def tracks(self) -> tuple[tuple[TrackEstimate, ...], tuple[TrackEstimate, ...]]:
        """(confirmed, tentative) tracks, each in increasing id."""
        all_tracks = self.bank.tracks()
        confirmed = self._book.confirmed.tolist()
        return (
            tuple(t for t, c in zip(all_tracks, confirmed, strict=True) if c),
            tuple(t for t, c in zip(all_tracks, confirmed, strict=True) if not c),
        )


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
