"""Data association of unlabelled detections to tracks: chi-square gating, global nearest
neighbour and joint probabilistic data association (JPDA).

For track t with predicted mean xi_t and covariance P_t, and detection z_j, the innovation and
its covariance are those of the Kalman update (5.5):

    nu_tj = z_j - C xi_t,   S_t = C P_t C^T + R,   d2_tj = nu_tj^T S_t^-1 nu_tj

(the shortest periodic difference on a wrapping area, 5.7.1). d2 is chi-square with 2 degrees
of freedom when z_j comes from target t, so the gate d2 <= gamma with

    gamma = -2 ln(1 - P_G)                              (the chi-square(2) quantile of P_G)

keeps a true detection with probability P_G.

Global nearest neighbour (GNN) takes the assignment of detections to tracks, each used at most
once, that minimises the sum of the Mahalanobis distances sqrt(d2_tj), a track left without a
detection costing sqrt(gamma) (the gate): the 2-D assignment problem, solved by
``scipy.optimize.linear_sum_assignment`` on the (tracks) x (detections + tracks) matrix whose
right block holds the missed-detection costs on its diagonal.

JPDA (Bar-Shalom, Daum and Huang 2009) weighs every joint event theta (each track given one of
its gated detections or none, each detection used at most once) by

    P(theta) ∝ prod_{(t,j) in theta} P_D N(nu_tj; 0, S_t) / lambda
             * prod_{t missed in theta} (1 - P_D P_G)

with lambda the clutter's spatial density (false alarms per m^2 of the FOV); the marginals
beta_tj = sum_{theta: (t,j) in theta} P(theta) and beta_t0 (missed) are the weights of the PDA
update. Events are enumerated exactly within each cluster of tracks that share gated
detections; a cluster of more than ``MAX_CLUSTER_TRACKS`` tracks (which a 200 m FOV does not
hold) is weighed track by track, without the one-detection-per-track constraint (the PDA
approximation).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from sat_replay.observers.wrap import Torus

MAX_CLUSTER_TRACKS = 8
_NOT_GATED = 1e12  # an assignment cost that no gated one reaches
_ADJUGATE = np.array([3, 1, 2, 0])  # [[a, b], [c, d]]^-1 = [[d, -b], [-c, a]] / det
_ADJUGATE_SIGN = np.array([1.0, -1.0, -1.0, 1.0])


def gate_threshold(gate_probability: float) -> float:
    """gamma = -2 ln(1 - P_G), the chi-square quantile with 2 degrees of freedom."""
    if not 0.0 < gate_probability < 1.0:
        raise ValueError(f"gate_probability must be in (0, 1), got {gate_probability!r}")
    return -2.0 * math.log1p(-gate_probability)


@dataclass(frozen=True)
class Innovations:
    """nu (t, d, 2), S^-1 (t, 2, 2), d2 (t, d) and det S (t,) of tracks against detections."""

    nu: np.ndarray
    s_inv: np.ndarray
    d2: np.ndarray
    det_s: np.ndarray


def innovations(
    means_xy: np.ndarray,
    position_covariances: np.ndarray,
    r: np.ndarray,
    z: np.ndarray,
    torus: Torus | None,
) -> Innovations:
    """The innovations of tracks (predicted positions (t, 2), position blocks (t, 2, 2) of P)
    against detections z (d, 2), with measurement noise R."""
    nu = z[None, :, :] - means_xy[:, None, :]
    if torus is not None:
        nu = torus.delta(nu)
    return innovations_of(nu, position_covariances, r)


def innovations_of(nu: np.ndarray, position_covariances: np.ndarray, r: np.ndarray) -> Innovations:
    """:func:`innovations` from the differences nu (t, d, 2) already taken."""
    S = position_covariances + r
    flat = S.reshape(-1, 4)  # (a, b, c, d) of [[a, b], [c, d]]
    adjugate = flat[:, _ADJUGATE] * _ADJUGATE_SIGN  # (d, -b, -c, a)
    det = flat[:, 0] * adjugate[:, 0] + flat[:, 1] * adjugate[:, 2]  # a d - b c
    s_inv = (adjugate / det[:, None]).reshape(-1, 2, 2)
    d2 = np.einsum("tdi,tij,tdj->td", nu, s_inv, nu)
    return Innovations(nu, s_inv, d2, det)


def inverse_2x2(
    s00: float, s01: float, s10: float, s11: float
) -> tuple[float, float, float, float]:
    """S^-1 of one 2x2 S = [[s00, s01], [s10, s11]] in floats, rounded as
    :func:`innovations_of` rounds it (adjugate over determinant)."""
    det = s00 * s11 - s01 * s10
    return s11 / det, -s01 / det, -s10 / det, s00 / det


def mahalanobis2(dx: float, dy: float, s_inv: tuple[float, float, float, float]) -> float:
    """d2 = nu^T S^-1 nu of one innovation nu = (dx, dy), summed in the order of
    :func:`innovations_of`'s einsum, so that both give the same float."""
    i00, i01, i10, i11 = s_inv
    return dx * i00 * dx + dx * i01 * dy + dy * i10 * dx + dy * i11 * dy


def gnn_of_gated(gated: list[tuple[int, int, float]], gamma: float) -> list[tuple[int, int]]:
    """:func:`gnn` from the gated pairs alone, (track, detection, d2) in increasing track
    then detection: the pairs themselves when no track or detection is in two gates (most
    scans), else the assignment among the tracks and detections the pairs name (the others
    would be missed and unused in any case)."""
    tracks = sorted({t for t, _, _ in gated})
    detections = sorted({j for _, j, _ in gated})
    if len(tracks) == len(gated) == len(detections):
        return [(t, j) for t, j, _ in gated]
    row = {t: i for i, t in enumerate(tracks)}
    column = {j: i for i, j in enumerate(detections)}
    d2 = np.full((len(tracks), len(detections)), math.inf)
    for t, j, value in gated:
        d2[row[t], column[j]] = value
    return [(tracks[a], detections[b]) for a, b in gnn(d2, gamma)]


def gnn(d2: np.ndarray, gamma: float) -> list[tuple[int, int]]:
    """(track, detection) pairs of the global nearest neighbour assignment (module notes)."""
    n_tracks, n_detections = d2.shape
    if n_tracks == 0 or n_detections == 0:
        return []
    gated = d2 <= gamma
    t_rows, d_cols = (index.tolist() for index in np.nonzero(gated))
    if len(t_rows) <= 1 or (
        len(set(t_rows)) == len(t_rows) and len(set(d_cols)) == len(d_cols)
    ):  # no track or detection in two gates: the assignment is the gated pairs
        return list(zip(t_rows, d_cols, strict=True))
    cost = np.full((n_tracks, n_detections + n_tracks), _NOT_GATED)
    cost[:, :n_detections] = np.where(gated, np.sqrt(np.where(gated, d2, 0.0)), _NOT_GATED)
    cost[np.arange(n_tracks), n_detections + np.arange(n_tracks)] = math.sqrt(gamma)
    rows, cols = linear_sum_assignment(cost)
    return [
        (int(t), int(j))
        for t, j in zip(rows.tolist(), cols.tolist(), strict=True)
        if j < n_detections and gated[t, j]
    ]


def likelihood_ratios(
    inn: Innovations, gamma: float, p_detect: float, clutter_density_per_m2: float
) -> np.ndarray:
    """P_D N(nu_tj; 0, S_t) / lambda for gated pairs, 0 for the others (t, d)."""
    pdf = np.exp(-0.5 * inn.d2) / (2.0 * math.pi * np.sqrt(inn.det_s))[:, None]
    return np.where(inn.d2 <= gamma, p_detect * pdf / clutter_density_per_m2, 0.0)


def jpda_weights(ratios: np.ndarray, miss_weight: float) -> np.ndarray:
    """beta (t, d + 1): column 0 the probability that track t was missed, column j + 1 that
    detection j is its target's (module notes); ``ratios`` from :func:`likelihood_ratios`,
    ``miss_weight`` = 1 - P_D P_G. The clusters are found in Python lists: a scan's gates hold
    a few pairs, and array calls per track and detection would cost more."""
    n_tracks, n_detections = ratios.shape
    rows = ratios.tolist()
    beta = [[1.0] + [0.0] * n_detections for _ in range(n_tracks)]
    gated = [[j for j, r in enumerate(row) if r > 0.0] for row in rows]
    for tracks, detections in _clusters(gated):
        sub = np.array([[rows[t][j] for j in detections] for t in tracks])
        if len(tracks) > MAX_CLUSTER_TRACKS:
            weights = _independent(sub, miss_weight)
        else:
            weights = _enumerate(sub, miss_weight)
        for t, w in zip(tracks, weights.tolist(), strict=True):
            beta[t][0] = w[0]
            for j, w_j in zip(detections, w[1:], strict=True):
                beta[t][j + 1] = w_j
    return np.array(beta).reshape(n_tracks, n_detections + 1)


def _clusters(gated: list[list[int]]) -> list[tuple[list[int], list[int]]]:
    """Connected components of tracks and detections linked by a gate (``gated[t]``: the
    detections in track t's gate), tracks with none left out (they are missed for sure)."""
    in_gate_of: dict[int, list[int]] = {}
    for t, in_gate in enumerate(gated):
        for j in in_gate:
            in_gate_of.setdefault(j, []).append(t)
    seen = [False] * len(gated)
    out = []
    for start, start_detections in enumerate(gated):
        if seen[start] or not start_detections:
            continue
        tracks, frontier = {start}, [start]
        seen[start] = True
        detections: set[int] = set()
        while frontier:
            t = frontier.pop()
            for j in gated[t]:
                if j in detections:
                    continue
                detections.add(j)
                for u in in_gate_of[j]:
                    if not seen[u]:
                        seen[u] = True
                        tracks.add(u)
                        frontier.append(u)
        out.append((sorted(tracks), sorted(detections)))
    return out


def _enumerate(ratios: np.ndarray, miss_weight: float) -> np.ndarray:
    """Exact marginals over the joint events of one cluster."""
    n_tracks, n_detections = ratios.shape
    rows = ratios.tolist()
    options = [
        [(0, miss_weight)] + [(j + 1, r) for j, r in enumerate(rows[t]) if r != 0.0]
        for t in range(n_tracks)
    ]
    weights = [[0.0] * (n_detections + 1) for _ in range(n_tracks)]
    choice = [0] * n_tracks

    def visit(t: int, used: int, weight: float) -> None:
        if t == n_tracks:
            for u, c in enumerate(choice):
                weights[u][c] += weight
            return
        for column, w in options[t]:
            bit = 1 << column
            if column and used & bit:
                continue
            choice[t] = column
            visit(t + 1, used | bit if column else used, weight * w)

    visit(0, 0, 1.0)
    totals = np.array(weights)
    return totals / totals.sum(axis=1, keepdims=True)


def _independent(ratios: np.ndarray, miss_weight: float) -> np.ndarray:
    """Per-track PDA weights: a large cluster's approximation (module notes)."""
    weights = np.column_stack([np.full(len(ratios), miss_weight), ratios])
    return weights / weights.sum(axis=1, keepdims=True)
