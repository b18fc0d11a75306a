"""The process noise Q of the near-constant-velocity model (5.1) and the measurement noise R
(5.3), fitted to measured target tracks by expectation-maximisation (EM).

The thesis takes Q as known and names its estimation as future work. The data are segments of
measurements y_k of one target on a grid of step Delta (a segment ends at a gap longer than the
caller allows; missing grid points are missing observations). The model on that grid is

    xi_k = A_Delta xi_{k-1} + w_k,  w_k ~ N(0, Q_Delta);   y_k = C xi_k + v_k,  v_k ~ N(0, R)

with A_Delta of (5.4a) and C = [I 0]. EM (Shumway and Stoffer 1982) alternates a Rauch-Tung-
Striebel smoother run over every segment at once (the E-step: means xi_k|n, covariances P_k|n
and lag-one covariances P_k,k-1|n) with the closed-form M-step

    Q_Delta = 1/N sum_k [ (m_k - A m_{k-1})(m_k - A m_{k-1})^T + P_k + A P_{k-1} A^T
                          - P_k,k-1 A^T - A P_k,k-1^T ]
    R       = 1/M sum_{k observed} [ (y_k - C m_k)(y_k - C m_k)^T + C P_k C^T ]

over the N transitions and M observations of all segments. Each segment starts from its first
measurement with zero velocity and a wide prior (``prior_velocity_var``); the prior is not
fitted. The likelihood never decreases from one iteration to the next.

The filters step by dt with Q_k = dt Q (5.4b), so over Delta = n dt the process noise is
Q_Delta = sum_{i<n} A_dt^i (dt Q) A_dt^i^T, linear in Q: :func:`continuous_q` inverts that map.
The standard errors are the asymptotic ones of a covariance estimated from N (M) residuals,
se(S_ij)^2 = (S_ii S_jj + S_ij^2) / N (the Wishart variance), carried through the same linear
map; they ignore the smoother's own uncertainty, so they are a lower bound.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sat_replay.models.target import transition_matrix

_C = np.hstack([np.eye(2), np.zeros((2, 2))])


@dataclass(frozen=True)
class Segments:
    """Measurement segments padded to one length: ``y`` (s, k, 2), ``observed`` (s, k) and
    ``inside`` (s, k), whether grid point k belongs to segment s (its transitions count)."""

    y: np.ndarray
    observed: np.ndarray
    inside: np.ndarray
    step_s: float

    @classmethod
    def from_lists(cls, segments: list[np.ndarray], step_s: float) -> Segments:
        """From (k_s, 2) arrays with NaN rows for missing observations."""
        if not segments:
            raise ValueError("no measurement segments to fit")
        length = max(len(s) for s in segments)
        y = np.zeros((len(segments), length, 2))
        observed = np.zeros((len(segments), length), dtype=bool)
        inside = np.zeros((len(segments), length), dtype=bool)
        for i, seg in enumerate(segments):
            ok = ~np.isnan(seg).any(axis=1)
            y[i, : len(seg)][ok] = seg[ok]
            observed[i, : len(seg)] = ok
            inside[i, : len(seg)] = True
        return cls(y, observed, inside, float(step_s))


@dataclass(frozen=True)
class NoiseFit:
    """The fitted Q_Delta and R, their standard errors, and how the fit went."""

    q_step: np.ndarray
    q_step_se: np.ndarray
    r: np.ndarray
    r_se: np.ndarray
    step_s: float
    transitions: int
    observations: int
    iterations: int
    log_likelihood: float


def fit_noise(
    segments: Segments,
    q0_step: np.ndarray,
    r0: np.ndarray,
    iterations: int = 100,
    tolerance: float = 1e-7,
    prior_velocity_var: float = 25.0,
) -> NoiseFit:
    """EM for Q_Delta and R from initial guesses (module notes); stops after ``iterations``
    or when the log-likelihood gains less than ``tolerance`` (relative) in an iteration."""
    A = transition_matrix(segments.step_s)
    q, r = np.array(q0_step, dtype=float), np.array(r0, dtype=float)
    x0, p0 = _priors(segments, r, prior_velocity_var)
    previous = -math.inf
    done = 0
    loglik = -math.inf
    for done in range(1, iterations + 1):  # noqa: B007 (the count is reported)
        smoothed = _smooth(segments, A, q, r, x0, p0)
        loglik = smoothed.log_likelihood
        q, r = _maximise(segments, A, smoothed)
        if abs(loglik - previous) <= tolerance * abs(loglik):
            break
        previous = loglik
    n_trans = int((segments.inside[:, 1:]).sum())
    n_obs = int(segments.observed.sum())
    return NoiseFit(
        q,
        _wishart_se(q, n_trans),
        r,
        _wishart_se(r, n_obs),
        segments.step_s,
        n_trans,
        n_obs,
        done,
        loglik,
    )


def _priors(
    segments: Segments, r: np.ndarray, prior_velocity_var: float
) -> tuple[np.ndarray, np.ndarray]:
    """x_0|-1 at each segment's first observation with zero velocity; P_0|-1 wide."""
    first = segments.observed.argmax(axis=1)
    x0 = np.zeros((len(first), 4))
    x0[:, :2] = segments.y[np.arange(len(first)), first]
    p0 = np.zeros((4, 4))
    p0[:2, :2] = 10.0 * r
    p0[2:, 2:] = prior_velocity_var * np.eye(2)
    return x0, np.broadcast_to(p0, (len(first), 4, 4)).copy()


@dataclass(frozen=True)
class _Smoothed:
    m: np.ndarray  # (s, k, 4)
    P: np.ndarray  # (s, k, 4, 4)
    lag: np.ndarray  # (s, k, 4, 4): P_k,k-1|n (k >= 1)
    log_likelihood: float


def _smooth(
    seg: Segments, A: np.ndarray, q: np.ndarray, r: np.ndarray, x0: np.ndarray, p0: np.ndarray
) -> _Smoothed:
    """The Kalman filter and RTS smoother over every segment at once; a grid point outside its
    segment is neither observed nor counted."""
    s, k = seg.observed.shape
    mf, Pf = np.zeros((s, k, 4)), np.zeros((s, k, 4, 4))
    mp, Pp = np.zeros((s, k, 4)), np.zeros((s, k, 4, 4))
    gains = np.zeros((s, k, 4, 2))
    x, P = x0.copy(), p0.copy()
    loglik = 0.0
    for t in range(k):
        if t:
            x = x @ A.T  # (5.4a)
            P = A @ P @ A.T + q  # (5.4b)
        mp[:, t], Pp[:, t] = x, P
        obs = seg.observed[:, t]
        if obs.any():
            S = P[obs][:, :2, :2] + r
            S_inv = np.linalg.inv(S)
            K = P[obs][:, :, :2] @ S_inv  # (5.5a)
            nu = seg.y[obs, t] - x[obs, :2]
            x[obs] = x[obs] + np.einsum("sij,sj->si", K, nu)  # (5.5b)
            P[obs] = P[obs] - K @ P[obs][:, :2, :]  # (5.5c)
            P[obs] = 0.5 * (P[obs] + P[obs].transpose(0, 2, 1))
            gains[obs, t] = K
            _, logdet = np.linalg.slogdet(S)
            loglik -= 0.5 * float(
                np.sum(
                    logdet + np.einsum("si,sij,sj->s", nu, S_inv, nu) + 2 * math.log(2 * math.pi)
                )
            )
        mf[:, t], Pf[:, t] = x, P
    m, Ps = mf.copy(), Pf.copy()
    lag = np.zeros((s, k, 4, 4))
    J_next = None
    for t in range(k - 2, -1, -1):
        J = Pf[:, t] @ A.T @ np.linalg.inv(Pp[:, t + 1])
        m[:, t] = mf[:, t] + np.einsum("sij,sj->si", J, m[:, t + 1] - mp[:, t + 1])
        Ps[:, t] = Pf[:, t] + J @ (Ps[:, t + 1] - Pp[:, t + 1]) @ J.transpose(0, 2, 1)
        lag[:, t + 1] = Ps[:, t + 1] @ J.transpose(0, 2, 1)  # P_t+1,t|n
        J_next = J
    del J_next
    return _Smoothed(m, Ps, lag, loglik)


def _maximise(seg: Segments, A: np.ndarray, sm: _Smoothed) -> tuple[np.ndarray, np.ndarray]:
    """The M-step (module notes)."""
    trans = seg.inside[:, 1:]
    m_now, m_before = sm.m[:, 1:][trans], sm.m[:, :-1][trans]
    P_now, P_before = sm.P[:, 1:][trans], sm.P[:, :-1][trans]
    lag = sm.lag[:, 1:][trans]  # P_k,k-1
    e = m_now - m_before @ A.T
    APA = A @ P_before @ A.T
    cross = lag @ A.T
    q = (
        np.einsum("ni,nj->ij", e, e)
        + P_now.sum(axis=0)
        + APA.sum(axis=0)
        - cross.sum(axis=0)
        - cross.transpose(0, 2, 1).sum(axis=0)
    ) / len(e)
    obs = seg.observed
    nu = seg.y[obs] - sm.m[obs][:, :2]
    r = (np.einsum("ni,nj->ij", nu, nu) + sm.P[obs][:, :2, :2].sum(axis=0)) / len(nu)
    return 0.5 * (q + q.T), 0.5 * (r + r.T)


def _wishart_se(s: np.ndarray, n: int) -> np.ndarray:
    d = np.diag(s)
    return np.sqrt((np.outer(d, d) + s**2) / max(n, 1))


def step_map(step_s: float, dt_s: float) -> np.ndarray:
    """M (16, 16) with vec(Q_Delta) = M vec(Q) for Delta = n dt (module notes)."""
    n = round(step_s / dt_s)
    if n < 1 or abs(n * dt_s - step_s) > 1e-9 * max(1.0, step_s):
        raise ValueError(
            f"the fit's step {step_s:g} s must be a whole number of filter steps dt {dt_s:g} s"
        )
    A = transition_matrix(dt_s)
    M = np.zeros((16, 16))
    Ai = np.eye(4)
    for _ in range(n):
        M += dt_s * np.kron(Ai, Ai)  # vec(A^i (dt Q) A^iT) = dt (A^i (x) A^i) vec Q, row-major
        Ai = A @ Ai
    return M


def continuous_q(q_step: np.ndarray, step_s: float, dt_s: float) -> np.ndarray:
    """The Q of (5.1) whose Q_k = dt Q gives ``q_step`` over ``step_s`` (module notes)."""
    q = np.linalg.solve(step_map(step_s, dt_s), q_step.ravel()).reshape(4, 4)
    return 0.5 * (q + q.T)


def continuous_q_se(q_step_se: np.ndarray, step_s: float, dt_s: float) -> np.ndarray:
    """The standard errors of :func:`continuous_q`, the errors taken as independent."""
    M_inv = np.linalg.inv(step_map(step_s, dt_s))
    return np.sqrt((M_inv**2) @ (q_step_se.ravel() ** 2)).reshape(4, 4)


def step_q(q: np.ndarray, step_s: float, dt_s: float) -> np.ndarray:
    """Q_Delta of a continuous Q (module notes)."""
    return (step_map(step_s, dt_s) @ np.asarray(q, dtype=float).ravel()).reshape(4, 4)
