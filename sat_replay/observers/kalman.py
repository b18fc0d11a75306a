"""A bank of Kalman filters, one per target, with FOV-gated updates (thesis 5.3).

Each target follows the near-constant-velocity model (5.1), xi = (x, y, vx, vy), discretised
with step Delta_t:

    A = [[I, dt I], [0, I]],   Q_k = dt Q                                    (5.4b), (5.11)

A target's filter starts at its first detection y_0 with zero velocity (5.4a) and covariance

    P_0 = [[R, v_R dt R], [v_R dt R, v_R I]],   v_R = (v_max - v_min) / 2     (5.4b)

(v_R enters the velocity block as printed, although a variance would be v_R^2; docs/thesis-notes.md
keeps the printed form). Every step predicts all filters (5.4); only targets detected in the step
are updated (5.5), i.e. mu_k = 1 exactly for the targets in the step's detections (5.3).

The filters are stored as one (m, 4) mean array and one (m, 4, 4) covariance array, rows in
increasing target id, so that a step costs a handful of numpy calls whatever m is.

The measurement update uses the Joseph form P+ = (I - K C) P- (I - K C)^T + K R K^T instead of
(5.5c)'s P+ = P- - K C P-: both are equal in exact arithmetic, but the Joseph form is a sum of
two symmetric positive semi-definite terms, so rounding can neither break the symmetry nor make
P indefinite over the 18 000 steps of a mission (and it is the form of filterpy, the reference
the bank is tested against).

Periodic area (5.7.1, ``Area.wrap``): the innovation y - C xi uses the shortest periodic
difference and the estimated positions are wrapped back into the area after every predict and
update (when the lazy predictions are applied). The covariance is unaffected (the wrap is a
translation, and A commutes with a translation of the positions by whole periods).
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

from sat_replay.observers.wrap import Torus, is_periodic
from sat_replay.types import Area, Detection, TrackEstimate, TrackSet

_TIME_TOL_S = 1e-6
_ROW = 21  # a filter row: mean (4), covariance row-major (16), then 1
_I4 = range(4)
_POSITION_COLUMNS = np.array([0, 1, 4, 5, 8, 9])  # x, y and P's position block in a row
_ADJUGATE = np.array([3, 1, 2, 0])  # [[a, b], [c, d]]^-1 = [[d, -b], [-c, a]] / det
_ADJUGATE_SIGN = np.array([1.0, -1.0, -1.0, 1.0])


def ncv_transition(dt_s: float) -> np.ndarray:
    """A = [[I, dt I], [0, I]] of (5.4b), the 4x4 near-constant-velocity transition."""
    A = np.eye(4)
    A[0, 2] = A[1, 3] = dt_s
    return A


def initial_covariance(r: np.ndarray, dt_s: float, v_range_mps: tuple[float, float]) -> np.ndarray:
    """P_0 = [[R, v_R dt R], [v_R dt R, v_R I]] with v_R = (v_max - v_min)/2 (5.4b).

    ``v_range_mps`` is (v_min, v_max) of the targets' velocity components, in m/s.
    """
    v_min, v_max = v_range_mps
    if not v_max >= v_min:
        raise ValueError(
            f"v_range_mps must be (v_min, v_max) with v_min <= v_max, got {v_range_mps}"
        )
    v_r = 0.5 * (v_max - v_min)  # (5.4b) v_R
    R = np.asarray(r, dtype=float)
    return np.block([[R, v_r * dt_s * R], [v_r * dt_s * R, v_r * np.eye(2)]])


class KalmanBank:
    """One Kalman filter per target id (5.4)-(5.5), batched over targets.

    Args:
        q_continuous: the 4x4 continuous process noise Q of (5.1), state (x, y, vx, vy); the
            filter uses Q_k = dt Q (5.4b).
        r: the 2x2 measurement noise R of (5.3), in m^2.
        dt_s: the filter step Delta_t, in seconds.
        v_range_mps: (v_min, v_max) of the targets' velocity components, for P_0 (5.4b).
        area: the area; when ``area.wrap`` the positions live on the torus of 5.7.1.

    Use :meth:`step` once per filter step with the detections of that step.
    """

    def __init__(
        self,
        q_continuous: np.ndarray,
        r: np.ndarray,
        dt_s: float,
        v_range_mps: tuple[float, float],
        area: Area | None = None,
    ) -> None:
        if not (math.isfinite(dt_s) and dt_s > 0.0):
            raise ValueError(f"dt_s must be a positive finite number of seconds, got {dt_s!r}")
        self._dt_s = float(dt_s)
        self._q_k = self._dt_s * _check_covariance("q_continuous", q_continuous, 4, strict=False)
        self._r = _check_covariance("r", r, 2, strict=True)
        self._r_flat = tuple(self._r.ravel().tolist())
        self._p0 = initial_covariance(self._r, self._dt_s, v_range_mps)
        # (5.4b) as printed is not positive semi-definite for every R, dt and v_R (e.g. Table
        # 4.1's R = 5e3 I with v_R = 0.2). Only a track started from a detection uses it, so a
        # bank whose tracks are all known in advance (add_track) works; starting one raises.
        self._p0_problem: str | None = None
        if np.linalg.eigvalsh(self._p0).min() < -1e-12 * np.abs(self._p0).max():
            self._p0_problem = (
                f"P_0 of (5.4b) is not positive semi-definite for r, dt_s={dt_s} and "
                f"v_range_mps={v_range_mps}; reduce dt_s or widen v_range_mps"
            )
        self._A = ncv_transition(self._dt_s)
        # Predicting is one matrix product on the rows [xi, vec P, 1]: the map is
        # [[A, 0, 0], [0, A (x) A, vec Q_k], [0, 0, 1]], since vec(A P A^T) = (A (x) A) vec P
        # for row-major vec, and the trailing 1 (a homogeneous coordinate) adds Q_k.
        transition = np.zeros((_ROW, _ROW))
        transition[:4, :4] = self._A
        transition[4:20, 4:20] = np.kron(self._A, self._A)
        transition[4:20, 20] = self._q_k.ravel()
        transition[20, 20] = 1.0
        self._transition_T = transition.T.copy()
        self._powers: dict[int, np.ndarray] = {1: self._transition_T}
        self._pending_steps = 0  # predictions counted but not yet applied to _rows
        self._area = area
        self._torus = Torus.from_area(area) if area is not None and is_periodic(area) else None
        self._t_s: float | None = None
        self._ids = np.empty(0, dtype=np.int64)
        self._row: dict[int, int] = {}
        self._rows = np.empty((0, _ROW))  # row i: [mean (4), covariance row-major (16), 1]
        self._last_update_s = np.empty(0)
        self._revisions = np.empty(0, dtype=np.int64)  # bumped by every update of a row
        self._next_revision = 0

    # ---- properties -------------------------------------------------------------------------

    @property
    def dt_s(self) -> float:
        return self._dt_s

    @property
    def area(self) -> Area | None:
        return self._area

    @property
    def t_s(self) -> float | None:
        """Time of the last :meth:`step`, in seconds (None before the first)."""
        return self._t_s

    @property
    def target_ids(self) -> tuple[int, ...]:
        """Ids of the tracked targets, increasing; row i of :meth:`means` is target_ids[i]."""
        return tuple(self._ids.tolist())

    @property
    def process_noise_step(self) -> np.ndarray:
        """Q_k = dt Q of (5.4b) (a copy)."""
        return self._q_k.copy()

    @property
    def initial_covariance(self) -> np.ndarray:
        """P_0 of (5.4b) (a copy)."""
        return self._p0.copy()

    def __len__(self) -> int:
        return len(self._ids)

    def __contains__(self, target_id: object) -> bool:
        return target_id in self._row

    def means(self) -> np.ndarray:
        """(m, 4) state estimates (x, y, vx, vy), rows in increasing target id (a copy)."""
        self._apply_predictions()
        return self._rows[:, :4].copy()

    def covariances(self) -> np.ndarray:
        """(m, 4, 4) covariances, rows in increasing target id (a copy)."""
        self._apply_predictions()
        return self._rows[:, 4:20].reshape(-1, 4, 4).copy()

    def revisions(self) -> np.ndarray:
        """(m,) a number that changes whenever a row is updated, initialised or added, and only
        then: between two equal revisions a filter has only been predicted."""
        return self._revisions.copy()

    def _new_revisions(self, n: int) -> np.ndarray:
        start = self._next_revision
        self._next_revision += n
        return np.arange(start, start + n, dtype=np.int64)

    def ages_s(self) -> np.ndarray:
        """(m,) seconds since each target's last measurement update (or initialisation)."""
        now = self._t_s if self._t_s is not None else 0.0
        return now - self._last_update_s

    # ---- the filter -------------------------------------------------------------------------

    def step(self, t_s: float, detections: Iterable[Detection] = ()) -> None:
        """Advance the bank to ``t_s`` and fuse that time's detections.

        Predicts every filter (5.4) by the whole number of steps dt from the previous call to
        ``t_s`` (one in a simulation; zero fuses more detections at the same time), then updates
        the targets detected (5.5). A target id seen for the first time starts a filter at its
        detection (5.4a), which is not fused a second time. Two detections of one target in the
        same call (two UAVs) are fused one after the other.

        Raises:
            ValueError: ``t_s`` is earlier than the previous step or not on its dt grid.
        """
        self._pending_steps += self._steps_to(t_s)
        self._t_s = float(t_s)
        batches = _rounds(detections)
        if batches:
            self._apply_predictions()
        for batch in batches:
            known = [d for d in batch if d.target_id in self._row]
            new = [d for d in batch if d.target_id not in self._row]
            if len(known) == 1:
                self._update_one(known[0])
            elif known:
                self._update(known)
            if new:
                self._initialise(new)

    def add_track(
        self, target_id: int, mean: np.ndarray, covariance: np.ndarray, t_s: float | None = None
    ) -> None:
        """Start a filter from a known estimate instead of a first detection (the boat and
        Ny-Ålesund scenarios know their icebergs at the start, 3.6 and 3.7.2).

        Raises:
            ValueError: the id is tracked already, or the mean or covariance is malformed.
        """
        if target_id in self._row:
            raise ValueError(f"target {target_id} is tracked already")
        mean = np.asarray(mean, dtype=float).reshape(4)
        cov = _check_covariance("covariance", covariance, 4, strict=False)
        if t_s is not None and self._t_s is None:
            self._t_s = float(t_s)
        self._apply_predictions()
        row = np.zeros((1, _ROW))
        row[0, :4] = mean
        if self._torus is not None:
            row[0, :2] = self._torus.wrap(row[:, :2])[0]
        row[0, 4:20] = cov.ravel()
        row[0, 20] = 1.0
        ids_all = np.concatenate([self._ids, [target_id]]).astype(np.int64)
        order = np.argsort(ids_all, kind="stable")
        self._ids = ids_all[order]
        self._rows = np.concatenate([self._rows, row])[order]
        now = self._t_s if self._t_s is not None else 0.0
        self._last_update_s = np.concatenate([self._last_update_s, [now]])[order]
        self._revisions = np.concatenate([self._revisions, self._new_revisions(1)])[order]
        self._reindex()

    def remove(self, target_id: int) -> None:
        """Stop tracking ``target_id``.

        Raises:
            KeyError: the id is not tracked.
        """
        if target_id not in self._row:
            raise KeyError(f"target {target_id} is not tracked; tracked: {self.target_ids}")
        self._apply_predictions()
        keep = self._ids != target_id
        self._ids = self._ids[keep]
        self._rows = self._rows[keep]
        self._last_update_s = self._last_update_s[keep]
        self._revisions = self._revisions[keep]
        self._reindex()

    def start_predicted(self, target_ids: list[int], z_first: np.ndarray, steps_ago: int) -> None:
        """Start filters at first detections z_first (k, 2) made ``steps_ago`` steps before the
        bank's time: (5.4a)-(5.4b) at the detection, then predicted to now (5.4). The ids must
        be larger than every tracked one."""
        if self._p0_problem is not None:
            raise ValueError(self._p0_problem)
        self._apply_predictions()
        rows = np.zeros((len(target_ids), _ROW))
        rows[:, :2] = z_first  # (5.4a) xi_0 = [y_0, 0, 0]
        rows[:, 4:20] = self._p0.ravel()  # (5.4b) P_0
        rows[:, 20] = 1.0
        if steps_ago > 0:
            rows = rows @ self._transition_power(steps_ago)
        if self._torus is not None:
            rows[:, :2] = self._torus.wrap(rows[:, :2])
        self._ids = np.concatenate([self._ids, np.asarray(target_ids, dtype=np.int64)])
        self._rows = np.concatenate([self._rows, rows])
        t_first = (self._t_s or 0.0) - steps_ago * self._dt_s
        self._last_update_s = np.concatenate(
            [self._last_update_s, np.full(len(target_ids), t_first)]
        )
        self._revisions = np.concatenate([self._revisions, self._new_revisions(len(target_ids))])
        self._reindex()

    def position_traces(self) -> np.ndarray:
        """(m,) tr(P_pos) of every filter (3.11), in m^2."""
        self._apply_predictions()
        return self._rows[:, 4] + self._rows[:, 9]

    def position_blocks(self) -> np.ndarray:
        """(m, 6) every filter's x, y and position block P00, P01, P10, P11, in one array
        (for callers that work on a few tracks in floats)."""
        self._apply_predictions()
        return self._rows.take(_POSITION_COLUMNS, axis=1)

    def remove_many(self, target_ids: Iterable[int]) -> None:
        """Stop tracking every id in ``target_ids`` (ids not tracked are ignored)."""
        gone = {int(i) for i in target_ids}
        if not gone:
            return
        self._apply_predictions()
        keep = np.array([i not in gone for i in self._ids.tolist()], dtype=bool)
        self._ids = self._ids[keep]
        self._rows = self._rows[keep]
        self._last_update_s = self._last_update_s[keep]
        self._revisions = self._revisions[keep]
        self._reindex()

    def update_pda(
        self,
        target_ids: list[int],
        nu_mean: np.ndarray,
        nu_second_moment: np.ndarray,
        beta_miss: np.ndarray,
    ) -> None:
        """The probabilistic data association update of tracks at the bank's time, from their
        weighted innovations nu_mean = sum_j beta_j nu_j (k, 2), second moments
        sum_j beta_j nu_j nu_j^T (k, 2, 2) and missed-detection weights beta_0 (k,):

            xi+ = xi- + K nu_mean                                                 (5.5b)
            P+  = beta_0 P- + (1 - beta_0) P_c + K (M2 - nu_mean nu_mean^T) K^T,
            M2  = sum_j beta_j nu_j nu_j^T

        with K of (5.5a) and P_c the updated covariance of (5.5c) (Joseph form). This is the
        moment-matched mixture of the missed-detection and the per-detection Kalman updates."""
        self._apply_predictions()
        rows = [self._row[i] for i in target_ids]
        state = self._rows[rows]
        x, P = state[:, :4], state[:, 4:20].reshape(-1, 4, 4)
        S = P[:, :2, :2] + self._r
        K = P[:, :, :2] @ _inverse_2x2(S)  # (5.5a)
        x = x + (K @ nu_mean[:, :, None])[:, :, 0]  # (5.5b) with the weighted innovation
        Kt = K.transpose(0, 2, 1)
        M = P - K @ P[:, :2, :]
        P_c = M - M[:, :, :2] @ Kt + K @ self._r @ Kt  # (5.5c), Joseph form
        spread = nu_second_moment - nu_mean[:, :, None] * nu_mean[:, None, :]
        b0 = beta_miss[:, None, None]
        P = b0 * P + (1.0 - b0) * P_c + K @ spread @ Kt
        if self._torus is not None:
            x[:, :2] = self._torus.wrap(x[:, :2])
        self._rows[rows, :4] = x
        self._rows[rows, 4:20] = P.reshape(-1, 16)
        updated = beta_miss < 1.0
        idx = np.asarray(rows)[updated]
        self._last_update_s[idx] = self._t_s
        self._revisions[idx] = self._new_revisions(len(idx))

    def _steps_to(self, t_s: float) -> int:
        if self._t_s is None:
            return 0
        elapsed = t_s - self._t_s
        n = round(elapsed / self._dt_s)
        if n < 0 or abs(elapsed - n * self._dt_s) > _TIME_TOL_S:
            raise ValueError(
                f"t_s={t_s} s is not a whole number of dt_s={self._dt_s} s steps after the "
                f"previous step at {self._t_s} s"
            )
        return n

    def _apply_predictions(self) -> None:
        """Apply the pending n predictions (5.4a) xi- = A xi, (5.4b) P- = A P A^T + dt Q to all
        rows in one product with the n-th power of the row transition."""
        n, self._pending_steps = self._pending_steps, 0
        if n == 0 or not len(self._ids):
            return
        self._rows = self._rows @ self._transition_power(n)
        if self._torus is not None and not self._torus.wraps_to_itself(self._rows[:, :2]):
            self._rows[:, :2] = self._torus.wrap(self._rows[:, :2])

    def _transition_power(self, n: int) -> np.ndarray:
        power = self._powers.get(n)
        if power is None:
            power = np.linalg.matrix_power(self._transition_T, n)
            if len(self._powers) < 256:  # gaps between updates take few distinct lengths
                self._powers[n] = power
        return power

    def _update(self, detections: list[Detection]) -> None:
        rows = [self._row[d.target_id] for d in detections]
        z = np.array([(d.x_m, d.y_m) for d in detections])
        state = self._rows[rows]
        x, P = state[:, :4], state[:, 4:20].reshape(-1, 4, 4)
        innovation = z - x[:, :2]  # y - C xi-
        if self._torus is not None:
            innovation = self._torus.delta(innovation)  # the shortest periodic difference
        S = P[:, :2, :2] + self._r  # S = C P- C^T + R, with C = [I 0]
        K = P[:, :, :2] @ _inverse_2x2(S)  # (5.5a) K = P- C^T S^-1
        x = x + (K @ innovation[:, :, None])[:, :, 0]  # (5.5b) xi+ = xi- + K (y - C xi-)
        # (5.5c) in Joseph form, P+ = (I - K C) P- (I - K C)^T + K R K^T, using C = [I 0]:
        # M = (I - K C) P- = P- - K P-[:2, :], and M (I - K C)^T = M - M[:, :2] K^T.
        Kt = K.transpose(0, 2, 1)
        M = P - K @ P[:, :2, :]
        P = M - M[:, :, :2] @ Kt + K @ self._r @ Kt
        if self._torus is not None:
            x[:, :2] = self._torus.wrap(x[:, :2])
        self._rows[rows, :4] = x
        self._rows[rows, 4:20] = P.reshape(-1, 16)
        self._last_update_s[rows] = self._t_s
        self._revisions[rows] = self._new_revisions(len(rows))

    def _update_one(self, detection: Detection) -> None:
        """:meth:`_update` for one detection, in floats: the same (5.5a)-(5.5c), Joseph form,
        at a fifth of the cost of the batched path's array calls for a single row."""
        row = self._row[detection.target_id]
        values = self._rows[row, :20].tolist()
        x, P = values[:4], values[4:20]  # P row-major: P[4 i + j]
        ix, iy = detection.x_m - x[0], detection.y_m - x[1]  # y - C xi-
        if self._torus is not None:
            ix, iy = self._torus.delta_xy(ix, iy)
        r00, r01, r10, r11 = self._r_flat
        s00, s01, s10, s11 = P[0] + r00, P[1] + r01, P[4] + r10, P[5] + r11  # S = C P- C^T + R
        det = s00 * s11 - s01 * s10
        i00, i01, i10, i11 = s11 / det, -s01 / det, -s10 / det, s00 / det
        # (5.5a) K = P- C^T S^-1, rows (k_i0, k_i1)
        K = [
            (P[4 * i] * i00 + P[4 * i + 1] * i10, P[4 * i] * i01 + P[4 * i + 1] * i11) for i in _I4
        ]
        mean = [x[i] + K[i][0] * ix + K[i][1] * iy for i in _I4]  # (5.5b)
        # (5.5c) Joseph form as in _update: M = P- - K P-[:2, :], P+ = M - M[:, :2] K^T + K R K^T
        M = [[P[4 * i + j] - K[i][0] * P[j] - K[i][1] * P[4 + j] for j in _I4] for i in _I4]
        KR = [(k0 * r00 + k1 * r10, k0 * r01 + k1 * r11) for k0, k1 in K]
        covariance = [
            M[i][j]
            - M[i][0] * K[j][0]
            - M[i][1] * K[j][1]
            + KR[i][0] * K[j][0]
            + KR[i][1] * K[j][1]
            for i in _I4
            for j in _I4
        ]
        if self._torus is not None:
            mean[0], mean[1] = self._torus.wrap_xy(mean[0], mean[1])
        self._rows[row, :4] = mean
        self._rows[row, 4:20] = covariance
        self._last_update_s[row] = self._t_s
        self._revisions[row] = self._new_revisions(1)[0]

    def _initialise(self, detections: list[Detection]) -> None:
        if self._p0_problem is not None:
            raise ValueError(self._p0_problem)
        ids = np.array([d.target_id for d in detections], dtype=np.int64)
        z = np.array([(d.x_m, d.y_m) for d in detections])
        if self._torus is not None:
            z = self._torus.wrap(z)
        new_rows = np.zeros((len(ids), _ROW))
        new_rows[:, :2] = z  # (5.4a) xi_0 = [y_0, 0, 0]
        new_rows[:, 4:20] = self._p0.ravel()  # (5.4b) P_0
        new_rows[:, 20] = 1.0
        ids_all = np.concatenate([self._ids, ids])
        order = np.argsort(ids_all, kind="stable")
        self._ids = ids_all[order]
        self._rows = np.concatenate([self._rows, new_rows])[order]
        t_s = self._t_s if self._t_s is not None else 0.0
        self._last_update_s = np.concatenate([self._last_update_s, np.full(len(ids), t_s)])[order]
        revisions = self._new_revisions(len(ids))
        self._revisions = np.concatenate([self._revisions, revisions])[order]
        self._reindex()

    def _reindex(self) -> None:
        self._row = {int(target_id): row for row, target_id in enumerate(self._ids)}

    # ---- output -----------------------------------------------------------------------------

    def tracks(self) -> tuple[TrackEstimate, ...]:
        """The tracks, in increasing target id, with ``age_s`` the time since the last update."""
        self._apply_predictions()
        ages = self.ages_s().tolist()
        means = self._rows[:, :4].tolist()
        covariances = self._rows[:, 4:20].tolist()
        return tuple(
            TrackEstimate(
                target_id=int(target_id),
                mean=(mean[0], mean[1], mean[2], mean[3]),
                covariance=tuple(covariance),
                age_s=age,
            )
            for target_id, mean, covariance, age in zip(
                self._ids.tolist(), means, covariances, ages, strict=True
            )
        )

    def track_set(self) -> TrackSet:
        """The :class:`TrackSet` at the time of the last step (for the mission loop's sinks and
        the planners' snapshots)."""
        return TrackSet(t_s=self._t_s if self._t_s is not None else 0.0, tracks=self.tracks())


def _rounds(detections: Iterable[Detection]) -> list[list[Detection]]:
    """Split detections into batches with each target id at most once per batch, in order."""
    rounds: list[list[Detection]] = []
    seen: dict[int, int] = {}
    for detection in detections:
        k = seen.get(detection.target_id, 0)
        seen[detection.target_id] = k + 1
        if k == len(rounds):
            rounds.append([])
        rounds[k].append(detection)
    return rounds


def _inverse_2x2(S: np.ndarray) -> np.ndarray:
    """Inverse of a stack (k, 2, 2) of invertible matrices (S = C P C^T + R, R positive
    definite), in closed form: much cheaper than ``np.linalg.inv`` on tiny stacks."""
    flat = S.reshape(-1, 4)  # (a, b, c, d) of [[a, b], [c, d]]
    adjugate = flat[:, _ADJUGATE] * _ADJUGATE_SIGN  # (d, -b, -c, a)
    det = flat[:, 0] * adjugate[:, 0] + flat[:, 1] * adjugate[:, 2]  # a d - b c
    return (adjugate / det[:, None]).reshape(-1, 2, 2)


def _check_covariance(name: str, value: np.ndarray, dim: int, *, strict: bool) -> np.ndarray:
    """A finite symmetric (dim, dim) matrix, positive definite if ``strict`` else PSD."""
    M = np.asarray(value, dtype=float)
    if M.shape != (dim, dim) or not np.all(np.isfinite(M)):
        raise ValueError(f"{name} must be a finite {dim}x{dim} matrix, got shape {M.shape}")
    if not np.allclose(M, M.T, rtol=1e-12, atol=0.0):
        raise ValueError(f"{name} must be symmetric")
    smallest = float(np.linalg.eigvalsh(M).min())
    scale = float(np.abs(M).max())
    if (strict and smallest <= 0.0) or smallest < -1e-12 * scale:
        kind = "positive definite" if strict else "positive semi-definite"
        raise ValueError(f"{name} must be {kind}; its smallest eigenvalue is {smallest}")
    return M.copy()
