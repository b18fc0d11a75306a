"""The necessary visitation period (NVP) of a track, Theorem 1 of thesis 5.5.

Without measurements the Kalman covariance grows by (5.4b), P_{k+1} = A P_k A^T + Q_k with
Q_k = dt Q (5.11). Summing that recursion n steps (5.14) gives the position variances as cubics
in n (5.15)-(5.17); the NVP is the time at which the larger of the two reaches
sigma^2 = FOV_radius^2 / chi2_2(p) (5.22), the variance at which a zero-mean isotropic Gaussian
error lies inside the FOV with probability p.

Reading notes (docs/thesis-notes.md, chapter 5):

* the q_ij of Theorem 1 are entries of Q_k = dt Q, Q being the continuous process noise of (5.1);
* (5.15) prints "(n dt) sigma_33"; the recursion gives (n dt)^2 sigma_33, as in (5.16);
* (5.22) is sigma^2 = FOV_radius^2 / chi2_2 (the radius squared);
* (5.9) keeps the largest n with P(|s_n| <= FOV_radius) *at least* p.

The step from max(var_x, var_y) <= sigma^2 to P(|s| <= FOV_radius) >= p in (5.20)-(5.21)
assumes uncorrelated x and y errors, as the thesis says. With correlated errors it can fail:
var_x = var_y = sigma^2 with correlation 1 gives 0.832 for p = 0.85 (0.917 for p = 0.95). For
Table 5.1 the correlation at the NVP is 0.03 and a Monte Carlo gives 0.850 (tests/test_nvp.py).

Choices made here:

* The root returned is the *smallest positive real root* of each cubic (5.12a/b). Theorem 1
  claims each cubic has exactly one real root, from the sign of the discriminant (5.23); that
  is not so for every symmetric positive definite P and positive semi-definite Q (a negative
  position-velocity covariance can make the variance rise, dip below the threshold and rise
  again: three positive roots). The first crossing is the meaningful one: the time at which
  the bound first fails. With one real root the two readings agree.
* By default the real root n* is returned as n* dt seconds, as (5.13) states. The cubic equals
  the recursion exactly at whole steps, so every whole step k <= n* still satisfies the bound;
  ``whole_steps=True`` returns floor(n*) dt, the last such step of the discrete filter.
* The cubic is solved in closed form (Cardano for one real root, the trigonometric form for
  three), vectorised, then polished by Newton steps; degenerate rows (Q_33 = 0 makes the
  "cubic" quadratic) fall back to ``numpy.roots``. A track whose variance never reaches the
  threshold (possible only when Q has no velocity noise) has an infinite NVP.
* :class:`NvpModel` holds one filter model's checked Q_k and threshold; its
  :meth:`~NvpModel.periods_of_few` solves a few tracks (the mission loop's countdown) with the
  same formulas in Python floats, rounded as the arrays round them.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np
from scipy.special import chdtri

from sat_replay.types import NvpSet, NvpWindow, TrackEstimate

# Indices of (position, velocity) for the x and y directions in the state (x, y, vx, vy):
# lambda_a uses entries 1 and 3 (1-based) of (5.10)-(5.11), lambda_b entries 2 and 4.
_AXES = ((0, 2), (1, 3))
_NEWTON_STEPS = 3
_RESIDUAL_RTOL = 1e-9


def position_variance_threshold_m2(fov_radius_m: float, probability: float) -> float:
    """sigma^2_pos = FOV_radius^2 / chi2_2(p) (5.22, the radius squared), in m^2.

    ``probability`` is p in (0, 1); chi2_2(p) is the p-quantile of the chi-square distribution
    with two degrees of freedom (5.99 for p = 0.95).
    """
    _check_probability(probability)
    _check_positive("fov_radius_m", fov_radius_m)
    # chi2_2(p) = chdtri(2, 1 - p), the inverse survival function (scipy.stats.chi2.ppf is the
    # same number, a hundred times slower).
    return float(fov_radius_m**2 / chdtri(2.0, 1.0 - probability))


def nvp_cubic_coefficients(
    P: np.ndarray, Q: np.ndarray, dt_s: float, fov_radius_m: float, probability: float
) -> np.ndarray:
    """Coefficients (alpha, beta, gamma, delta) of the cubics phi(n; lambda_a), phi(n; lambda_b)
    of (5.12), shape (m, 2, 4) for P of shape (m, 4, 4) (or (2, 4) for one (4, 4) P).

    phi(n) = alpha n^3 + beta n^2 + gamma n + delta is the position variance after n steps
    without a measurement minus FOV_radius^2 / chi2_2(p), in m^2. ``Q`` is the continuous
    process noise; its discretisation Q_k = dt Q (5.11) is applied here.
    """
    P_batch, single = _as_batch(P)
    coefficients = NvpModel(Q, dt_s, fov_radius_m, probability).coefficients(P_batch)
    return coefficients[0] if single else coefficients


def necessary_visitation_period(
    P: np.ndarray,
    Q: np.ndarray,
    dt_s: float,
    fov_radius_m: float,
    probability: float,
    *,
    whole_steps: bool = False,
) -> float:
    """The NVP t_nvp = min(n1, n2) dt of Theorem 1 (5.12)-(5.13), in seconds.

    Args:
        P: the track's 4x4 covariance P_k (5.10), state ordered (x, y, vx, vy), in m^2, m^2/s,
            m^2/s^2.
        Q: the *continuous* 4x4 process noise of (5.1); Q_k = dt Q (5.11) is formed here.
        dt_s: the filter's time step Delta_t, in seconds.
        fov_radius_m: the sensor range FOV_radius, in metres.
        probability: p in (0, 1), the required probability that the position error is inside
            the FOV at the revisit.
        whole_steps: return floor(n*) dt (the last whole filter step meeting the bound) instead
            of the real root n* dt.

    Returns:
        Seconds from the time of P until the larger position variance reaches
        FOV_radius^2 / chi2_2(p): 0.0 if it is already there, ``math.inf`` if it never gets
        there (no velocity process noise).

    Raises:
        ValueError: a parameter outside its domain (named in the message).
    """
    P_arr = np.asarray(P, dtype=float)
    if P_arr.shape != (4, 4):
        raise ValueError(f"P must be a 4x4 covariance, got shape {P_arr.shape}")
    periods = necessary_visitation_periods(
        P_arr[None], Q, dt_s, fov_radius_m, probability, whole_steps=whole_steps
    )
    return float(periods[0])


def necessary_visitation_periods(
    P_batch: np.ndarray,
    Q: np.ndarray,
    dt_s: float,
    fov_radius_m: float,
    probability: float,
    *,
    whole_steps: bool = False,
) -> np.ndarray:
    """Vectorised :func:`necessary_visitation_period`: ``P_batch`` (m, 4, 4) -> (m,) seconds."""
    model = NvpModel(Q, dt_s, fov_radius_m, probability)
    periods, _ = model.periods(P_batch, whole_steps=whole_steps)
    return periods


class NvpModel:
    """Theorem 1 for one filter model (Q, dt, FOV radius, p), checked once: a mission solves
    it for a few tracks at a time, thousands of times, and the checks of Q and the threshold
    (5.22) cost more than the cubics of a few rows. Arguments as for
    :func:`necessary_visitation_period`."""

    def __init__(self, Q: np.ndarray, dt_s: float, fov_radius_m: float, probability: float):
        Qc = _check_q(Q)
        _check_positive("dt_s", dt_s)
        self.dt_s = float(dt_s)
        self._threshold_m2 = position_variance_threshold_m2(fov_radius_m, probability)
        self._qk = dt_s * Qc  # (5.11) Q_k = dt Q
        self._qk_rows = self._qk.tolist()

    def coefficients(self, P_batch: np.ndarray) -> np.ndarray:
        """(5.12) for a checked, symmetrised batch (m, 4, 4): shape (m, 2, 4)."""
        return _cubic_coefficients(P_batch, self._qk, self.dt_s, self._threshold_m2)

    def periods(
        self, P_batch: np.ndarray, *, whole_steps: bool = False
    ) -> tuple[np.ndarray, np.ndarray]:
        """(the NVPs (m,) in seconds, the cubics' coefficients (m, 2, 4)) of ``P_batch``
        (m, 4, 4), as :func:`necessary_visitation_periods`."""
        P_arr = np.asarray(P_batch, dtype=float)
        if P_arr.ndim != 3 or P_arr.shape[1:] != (4, 4):
            raise ValueError(f"P_batch must have shape (m, 4, 4), got {P_arr.shape}")
        coefficients = self.coefficients(_as_batch(P_arr)[0])
        steps = first_positive_roots(coefficients.reshape(-1, 4)).reshape(-1, 2)
        n_star = steps.min(axis=1)  # (5.13) t_nvp = min(n1, n2) dt
        if whole_steps:
            n_star = np.floor(n_star)
        return n_star * self.dt_s, coefficients

    def periods_of_few(
        self, covariances: Sequence[Sequence[float]]
    ) -> tuple[list[float], list[bool]] | None:
        """:meth:`periods` of a few covariances, each 16 floats row-major, in Python floats
        (a mission solves one to a few tracks at a time, where numpy's cost per call is most of
        the work): (the NVPs in seconds, whether each cubic pair is non-decreasing beyond
        n = 0, as :mod:`~sat_replay.observers.nvp_countdown` asks of an overdue track). Each
        formula rounds as its array form, the powers and cube roots are the array ones (one
        numpy call for all rows each), so the NVPs are those of :meth:`periods` to the bit.
        None when a cubic needs a path kept in arrays (three real roots, a > 0 not holding,
        a root failing its check): the caller then uses :meth:`periods`."""
        _check_rows(covariances)
        cubics = [self._cubic_pair(P) for P in covariances]
        flat = [row for pair in cubics for row in pair]
        roots = _first_positive_roots_few(flat)
        if roots is None:
            return None
        dt = self.dt_s
        periods = [min(roots[2 * k], roots[2 * k + 1]) * dt for k in range(len(cubics))]
        rising = [any(d >= 0.0 and b >= 0.0 and c >= 0.0 for _, b, c, d in pair) for pair in cubics]
        return periods, rising

    def _cubic_pair(self, P: Sequence[float]) -> list[tuple[float, float, float, float]]:
        """:meth:`coefficients` of one row-major P, symmetrised as :func:`_as_batch` does."""
        qk, dt, threshold = self._qk_rows, self.dt_s, self._threshold_m2
        dt2 = dt**2
        pair = []
        for ip, iv in _AXES:
            l1, l2, l3 = qk[iv][iv], qk[ip][iv], qk[ip][ip]  # (5.12) lambda, q from Q_k
            l4 = 0.5 * (P[5 * iv] + P[5 * iv])
            l5 = 0.5 * (P[4 * ip + iv] + P[4 * iv + ip])
            l6 = 0.5 * (P[5 * ip] + P[5 * ip])
            pair.append(
                (
                    l1 * dt2 / 3.0,
                    (-0.5 * l1 + l4) * dt2 + l2 * dt,
                    l1 * dt2 / 6.0 + (-l2 + 2.0 * l5) * dt + l3,
                    l6 - threshold,
                )
            )
        return pair


def nvp_set(
    t_s: float,
    tracks: Iterable[TrackEstimate],
    Q: np.ndarray,
    dt_s: float,
    fov_radius_m: float,
    probability: float,
) -> NvpSet:
    """The :class:`NvpWindow` of every track at time ``t_s`` (deadline = t_s + NVP)."""
    track_list = list(tracks)
    if not track_list:
        return NvpSet(t_s=t_s)
    P_batch = np.stack([track.covariance_matrix for track in track_list])
    periods = necessary_visitation_periods(P_batch, Q, dt_s, fov_radius_m, probability)
    windows = tuple(
        NvpWindow(
            target_id=track.target_id,
            nvp_s=float(nvp_s),
            deadline_s=float(t_s + nvp_s),
            probability=float(probability),
        )
        for track, nvp_s in zip(track_list, periods, strict=True)
    )
    return NvpSet(t_s=t_s, windows=windows)


def first_positive_roots(coefficients: np.ndarray) -> np.ndarray:
    """Smallest n > 0 with phi(n) = 0 for cubics phi(n) = a n^3 + b n^2 + c n + d, given as rows
    (a, b, c, d) of shape (k, 4); 0.0 where phi(0) = d >= 0; inf where phi stays negative.

    The closed form needs a > 0 (true when Q_33, Q_44 > 0); other rows and any row whose polished
    root does not satisfy the cubic use ``numpy.roots``.
    """
    coeffs = np.asarray(coefficients, dtype=float)
    a, b, c, d = coeffs.T
    roots = np.full(len(coeffs), np.nan)
    roots[d >= 0.0] = 0.0
    cubic = (d < 0.0) & (a > 0.0)
    if np.any(cubic):
        roots[cubic] = _closed_form_first_positive_root(a[cubic], b[cubic], c[cubic], d[cubic])
    todo = np.flatnonzero(np.isnan(roots) | ~_satisfies_cubic(coeffs, roots))
    for row in todo:
        roots[row] = _first_positive_root_numpy(coeffs[row])
    return roots


def _cubic_coefficients(
    P: np.ndarray, Qk: np.ndarray, dt_s: float, threshold_m2: float
) -> np.ndarray:
    """(5.12): coefficients of phi(n; lambda) for lambda_a and lambda_b, shape (m, 2, 4)."""
    out = np.empty((P.shape[0], 2, 4))
    for axis, (ip, iv) in enumerate(_AXES):
        # lambda = [q_vv, q_pv, q_pp, sigma_vv, sigma_pv, sigma_pp]  (5.12), q from Q_k (5.11)
        l1, l2, l3 = Qk[iv, iv], Qk[ip, iv], Qk[ip, ip]
        l4, l5, l6 = P[:, iv, iv], P[:, ip, iv], P[:, ip, ip]
        out[:, axis, 0] = l1 * dt_s**2 / 3.0
        out[:, axis, 1] = (-0.5 * l1 + l4) * dt_s**2 + l2 * dt_s
        out[:, axis, 2] = l1 * dt_s**2 / 6.0 + (-l2 + 2.0 * l5) * dt_s + l3
        out[:, axis, 3] = l6 - threshold_m2
    return out


def _closed_form_first_positive_root(
    a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray
) -> np.ndarray:
    """Smallest positive real root of a n^3 + b n^2 + c n + d with a > 0 and d < 0.

    Such a cubic always has one: phi(0) < 0 and phi -> +inf.
    """
    B, C, D = b / a, c / a, d / a
    # Depressed cubic t^3 + p t + q = 0 with n = t - B/3.
    p = C - B**2 / 3.0
    q = 2.0 * B**3 / 27.0 - B * C / 3.0 + D
    h = (q / 2.0) ** 2 + (p / 3.0) ** 3  # h > 0 <=> discriminant (5.23) < 0: one real root
    candidates = np.full((len(a), 3), np.nan)
    with np.errstate(invalid="ignore", divide="ignore"):
        one = h > 0.0
        # Cardano, written without cancellation: u is the larger-magnitude cube root, v = -p/3u.
        sign_q = np.where(q >= 0.0, 1.0, -1.0)
        u = -sign_q * np.cbrt(np.abs(q) / 2.0 + np.sqrt(np.where(one, h, 0.0)))
        t_one = u - p / (3.0 * np.where(u != 0.0, u, 1.0))
        candidates[one, 0] = t_one[one]
        three = ~one
        if three.any():  # three real roots (p <= 0): the trigonometric form
            p3 = np.where(three & (p < 0.0), p, -1.0)
            radius = 2.0 * np.sqrt(-p3 / 3.0)
            cos_arg = np.clip(3.0 * q / (p3 * radius), -1.0, 1.0)
            theta = np.arccos(cos_arg) / 3.0
            for k in range(3):
                t_k = np.where(p < 0.0, radius * np.cos(theta - 2.0 * np.pi * k / 3.0), 0.0)
                candidates[three, k] = t_k[three]
        else:  # one real root each: the other columns stay nan, polishing them changes nothing
            candidates = candidates[:, :1]
    n = candidates - (B / 3.0)[:, None]
    n = _newton_polish(n, a, b, c, d)
    n = np.where(n > 0.0, n, np.inf)
    return np.min(n, axis=1)


def _newton_polish(
    n: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray
) -> np.ndarray:
    a2, b2, c2, d2 = (x[:, None] for x in (a, b, c, d))
    with np.errstate(invalid="ignore", divide="ignore"):
        for _ in range(_NEWTON_STEPS):
            value = ((a2 * n + b2) * n + c2) * n + d2
            slope = (3.0 * a2 * n + 2.0 * b2) * n + c2
            step = np.where(slope != 0.0, value / slope, 0.0)
            n = np.where(np.isfinite(step), n - step, n)
    return n


def _satisfies_cubic(coeffs: np.ndarray, roots: np.ndarray) -> np.ndarray:
    """Rows whose root is 0 (already beyond), or finite with a small relative residual."""
    a, b, c, d = (coeffs[:, i] for i in range(4))
    with np.errstate(invalid="ignore", over="ignore"):
        n = np.where(np.isfinite(roots), roots, 0.0)
        value = ((a * n + b) * n + c) * n + d
        scale = np.abs(a) * n**3 + np.abs(b) * n**2 + np.abs(c) * n + np.abs(d)
        ok = np.abs(value) <= _RESIDUAL_RTOL * scale
    return (roots == 0.0) | (np.isfinite(roots) & ok)


def _first_positive_root_numpy(row: np.ndarray) -> float:
    """Fallback for degenerate rows: smallest positive real root by ``numpy.roots``."""
    a, b, c, d = (float(x) for x in row)
    if d >= 0.0:
        return 0.0
    poly = np.trim_zeros(np.array([a, b, c, d]), trim="f")
    roots = np.roots(poly) if len(poly) > 1 else np.array([])
    scale = max(1.0, float(np.max(np.abs(roots)))) if len(roots) else 1.0
    real = roots.real[(np.abs(roots.imag) <= 1e-9 * scale) & (roots.real > 0.0)]
    if len(real) == 0:
        return math.inf  # the variance never reaches the threshold
    return float(np.min(real))


def _first_positive_roots_few(
    rows: list[tuple[float, float, float, float]],
) -> list[float] | None:
    """:func:`first_positive_roots` of a few cubics (a, b, c, d) whose closed form has one real
    root, in floats; None when a row needs another path (see :meth:`NvpModel.periods_of_few`).
    The cube powers and roots are numpy's, one call for all rows, as the array path takes
    them; the rest is + - * / and sqrt, which round the same in floats and in arrays (numpy's
    square is x * x, written so here: Python's x**2 is pow)."""
    if not all(math.isfinite(x) for row in rows for x in row):
        return None
    solve = [k for k, (a, _, _, d) in enumerate(rows) if d < 0.0]
    if any(rows[k][0] <= 0.0 for k in solve):
        return None
    roots = [0.0] * len(rows)  # phi(0) = d >= 0: already beyond
    if not solve:
        return roots
    BCD = [(b / a, c / a, d / a) for a, b, c, d in (rows[k] for k in solve)]
    B3 = (np.array([B for B, _, _ in BCD]) ** 3).tolist()
    pq = [
        (C - B * B / 3.0, 2.0 * b3 / 27.0 - B * C / 3.0 + D)
        for (B, C, D), b3 in zip(BCD, B3, strict=True)
    ]  # the depressed cubic t^3 + p t + q = 0, n = t - B/3
    p3 = (np.array([p / 3.0 for p, _ in pq]) ** 3).tolist()
    h = [(q / 2.0) * (q / 2.0) + p3_k for (_, q), p3_k in zip(pq, p3, strict=True)]
    if not all(h_k > 0.0 for h_k in h):  # three real roots: the trigonometric form, in arrays
        return None
    cubed = np.cbrt(
        np.array([abs(q) / 2.0 + math.sqrt(h_k) for (_, q), h_k in zip(pq, h, strict=True)])
    )
    polished = []
    for k, (p, q), root3, (B, _, _) in zip(solve, pq, cubed.tolist(), BCD, strict=True):
        u = -(1.0 if q >= 0.0 else -1.0) * root3  # Cardano without cancellation
        n = u - p / (3.0 * (u if u != 0.0 else 1.0)) - B / 3.0
        a, b, c, d = rows[k]
        for _ in range(_NEWTON_STEPS):
            value = ((a * n + b) * n + c) * n + d
            slope = (3.0 * a * n + 2.0 * b) * n + c
            step = value / slope if slope != 0.0 else 0.0
            if math.isfinite(step):
                n = n - step
        polished.append(n if n > 0.0 else math.inf)
    checked = [r if math.isfinite(r) else 0.0 for r in polished]
    n3 = (np.array(checked) ** 3).tolist()
    for k, r, n, n_cubed in zip(solve, polished, checked, n3, strict=True):
        a, b, c, d = rows[k]
        value = ((a * n + b) * n + c) * n + d
        scale = abs(a) * n_cubed + abs(b) * (n * n) + abs(c) * n + abs(d)
        if not (math.isfinite(r) and abs(value) <= _RESIDUAL_RTOL * scale):
            return None  # numpy.roots, as first_positive_roots falls back
        roots[k] = r
    return roots


def _check_rows(covariances: Sequence[Sequence[float]]) -> None:
    """:func:`_as_batch`'s checks of row-major covariances, with its messages."""
    if not all(math.isfinite(v) for P in covariances for v in P):
        raise ValueError("P contains a non-finite entry; a covariance must be finite")
    smallest = min((P[5 * i] for P in covariances for i in range(4)), default=0.0)
    if smallest < 0.0:
        raise ValueError(f"P has a negative variance on its diagonal: {smallest}")


def _as_batch(P: np.ndarray) -> tuple[np.ndarray, bool]:
    P_arr = np.asarray(P, dtype=float)
    single = P_arr.ndim == 2
    if single:
        P_arr = P_arr[None]
    if P_arr.ndim != 3 or P_arr.shape[1:] != (4, 4):
        raise ValueError(f"P must have shape (4, 4) or (m, 4, 4), got {P_arr.shape}")
    if not np.all(np.isfinite(P_arr)):
        raise ValueError("P contains a non-finite entry; a covariance must be finite")
    diagonal = np.diagonal(P_arr, axis1=1, axis2=2)
    if np.any(diagonal < 0.0):
        raise ValueError(f"P has a negative variance on its diagonal: {diagonal.min()}")
    # Theorem 1 reads the upper triangle of a symmetric P (5.10): average away rounding noise.
    return 0.5 * (P_arr + np.swapaxes(P_arr, 1, 2)), single


def _check_q(Q: np.ndarray) -> np.ndarray:
    Q_arr = np.asarray(Q, dtype=float)
    if Q_arr.shape != (4, 4) or not np.all(np.isfinite(Q_arr)):
        raise ValueError(f"Q must be a finite 4x4 process noise, got shape {Q_arr.shape}")
    if np.abs(Q_arr - Q_arr.T).max() > 1e-9 * np.abs(Q_arr).max():
        raise ValueError("Q must be symmetric (5.11)")
    if np.any(np.diag(Q_arr) < 0.0):
        raise ValueError(f"Q has a negative variance on its diagonal: {np.diag(Q_arr).min()}")
    return 0.5 * (Q_arr + Q_arr.T)


def _check_probability(probability: float) -> None:
    if not (isinstance(probability, int | float | np.floating) and 0.0 < probability < 1.0):
        raise ValueError(f"probability must be in the open interval (0, 1), got {probability!r}")


def _check_positive(name: str, value: float) -> None:
    if not (math.isfinite(value) and value > 0.0):
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")
