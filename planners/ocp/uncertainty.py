"""The system states of the cascade: scalar iceberg uncertainty (4.5) and node attraction (5.7).

Chapter 4: each iceberg i has a scalar position variance p_i (m^2) driven by a continuous
Kalman filter whose measurement is faded by a Gaussian field-of-view kernel (4.5a)-(4.5f).
Chapter 5 (5.29): each node has an attraction value p_i in (0, 1] following (5.7) with q = 0.

All functions are CasADi symbolics (SX or MX); ``p`` is (n, 1), ``xy`` the UAV position (2, 1).
"""

from __future__ import annotations

from typing import TypeVar

import casadi as ca

Sym = TypeVar("Sym", ca.SX, ca.MX)


def estimate_position(xi0: Sym, v: Sym, t_s: Sym) -> Sym:
    """xi_hat_i(t) = xi_hat_{i,0} + v_i t  (4.5d, read as a position, not a derivative:
    docs/thesis-notes.md). ``xi0`` and ``v`` are (n, 2) in m and m/s; returns (n, 2)."""
    return xi0 + t_s * v


def squared_distance(xy: Sym, points: Sym) -> Sym:
    """d_i = ||z - xi_hat_i||^2, the *squared* UAV-to-point distance in m^2  (4.5c)."""
    return (xy[0] - points[:, 0]) ** 2 + (xy[1] - points[:, 1]) ** 2


def fov_kernel(d_sq_m2: Sym, k0_per_m2: Sym) -> Sym:
    """Gaussian field-of-view kernel c_FOV,i = exp(-k0 d_i), d_i squared distance  (4.5b)."""
    return ca.exp(-k0_per_m2 * d_sq_m2)


def modified_process_variance(q0_m2: Sym, d_sq_m2: Sym, d_max_m2: Sym) -> Sym:
    """q_i = q_{0,i} d_i / d_max  (4.5e): the variance grows faster the farther the UAV is."""
    return q0_m2 / d_max_m2 * d_sq_m2


def tracking_uncertainty_rhs(
    p_m2: Sym,
    xy: Sym,
    t_s: Sym,
    xi0: Sym,
    v: Sym,
    r_m2: Sym,
    q0_m2: Sym,
    k0_per_m2: Sym,
    d_max_m2: Sym,
) -> Sym:
    """p_dot_i = -p_i^2 / r_i c_FOV,i^2 + q_i  (4.5a), with (4.5b)-(4.5e); returns (n, 1)."""
    d_sq = squared_distance(xy, estimate_position(xi0, v, t_s))  # (4.5c), (4.5d)
    c_fov = fov_kernel(d_sq, k0_per_m2)  # (4.5b)
    q = modified_process_variance(q0_m2, d_sq, d_max_m2)  # (4.5e)
    return -(p_m2**2) / r_m2 * c_fov**2 + q  # (4.5a)


def attraction_rhs(p: Sym, xy: Sym, nodes: Sym, k0_per_m2: Sym) -> Sym:
    """p_dot_i = -exp(-k0 d_i^2) p_i  (5.7) with q = 0, as (5.29) uses it for the OCP nodes.

    Here d_i is the plain distance, so the exponent holds the squared distance
    (docs/thesis-notes.md, (5.7)).
    With q = 0 the neighbour term g_i drops out, so p_i decays from p0 = 1 toward 0 and stays
    in (0, 1]. ``nodes`` is (n, 2) in m.
    """
    return -fov_kernel(squared_distance(xy, nodes), k0_per_m2) * p
