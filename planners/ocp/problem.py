"""The optimal control problem stated once, apart from its transcription (rockit-style).

A *model* (:class:`OcpModel`) is the symbolic cascade OCP (4.1) for a given number of system
states: the system states p (iceberg uncertainty or node attraction) with dynamics f1(p, z, u, t),
the actuator state z = (x, y, psi) with f2(z, u) (the Dubins UAV), a vector of Lagrange terms
and a vector of Mayer terms whose sums are the objective (4.1a). Every number of the problem
(weights, iceberg data, speed) is a parameter ``theta``, so one model, and one transcribed NLP,
serves every case with the same number of icebergs and intervals.

An *instance* (:class:`OcpInstance`) holds the numbers: theta, the initial states, the path
bounds (4.1d), the horizon and the number of intervals.

The Chapter 4 tracking problem (4.4), (4.5), (4.7) with Table 4.1's parameters is built here;
the Chapter 5 attraction problem (5.29) in :mod:`planners.ocp.attraction`.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

from planners.ocp.dubins_model import PathBounds, dubins_rhs, turn_rate_limit_rps
from planners.ocp.uncertainty import tracking_uncertainty_rhs

N_Z = 3
"""The actuator state z = (x, y, psi)."""


@dataclass(frozen=True, eq=False)
class OcpModel:
    """A symbolic cascade OCP (4.1) with n_p point targets, z = (x, y, psi) and one control u.

    The model is stated per target, the structure of (4.4)-(4.5) and (5.29): the UAV dynamics
    ``uav_rhs(z, u, ths)`` (4.1c) do not depend on the system states, and target i's state p_i
    follows ``target_rhs(p_i, z, u, t, ths, thi)`` (4.1b), with ths the shared parameters and
    thi target i's own. The objective (4.1a) is a vector of named terms: Lagrange integrands
    ``uav_lagrange(z, u, ths)`` + sum_i ``target_lagrange(p_i, z, u, t, ths, thi)``, and end
    terms sum_i ``target_mayer(p_i, z, ths, thi)``.

    theta = (ths; th_1; ...; th_n). ``rhs(x, u, t, theta)``, ``lagrange(x, u, t, theta)`` and
    ``mayer(x, theta)`` are the same model for the whole state x = (z; p), stacked from the
    per-target functions. ``key`` identifies the model for caching transcribed NLPs.
    """

    key: tuple[object, ...]
    kind: str
    n_p: int
    n_shared: int
    n_per_target: int
    uav_rhs: ca.Function
    target_rhs: ca.Function
    uav_lagrange: ca.Function
    target_lagrange: ca.Function
    target_mayer: ca.Function
    lagrange_names: tuple[str, ...]
    mayer_names: tuple[str, ...]
    rhs: ca.Function
    lagrange: ca.Function
    mayer: ca.Function
    p_scale: float = 1.0
    """Typical size of a system state (variable scaling of the structured transcription)."""
    objective_scale: float = 1.0
    """Typical size of the objective."""

    @property
    def n_x(self) -> int:
        return N_Z + self.n_p

    @property
    def n_theta(self) -> int:
        return self.n_shared + self.n_p * self.n_per_target

    @property
    def term_names(self) -> tuple[str, ...]:
        return self.lagrange_names + self.mayer_names


def stack_model(
    kind: str,
    n_p: int,
    uav_rhs: ca.Function,
    target_rhs: ca.Function,
    uav_lagrange: ca.Function,
    target_lagrange: ca.Function,
    target_mayer: ca.Function,
    lagrange_names: tuple[str, ...],
    mayer_names: tuple[str, ...],
    p_scale: float = 1.0,
    objective_scale: float = 1.0,
) -> OcpModel:
    """An :class:`OcpModel` for ``n_p`` targets from the per-target functions."""
    n_shared = int(uav_rhs.numel_in(2))
    n_per = int(target_rhs.numel_in(5))
    z = ca.SX.sym("z", N_Z)
    p = ca.SX.sym("p", n_p)
    u = ca.SX.sym("u")
    t = ca.SX.sym("t")
    theta = ca.SX.sym("theta", n_shared + n_p * n_per)
    ths = theta[:n_shared]
    thi = [theta[n_shared + i * n_per : n_shared + (i + 1) * n_per] for i in range(n_p)]
    x = ca.vertcat(z, p)
    p_dot = [target_rhs(p[i], z, u, t, ths, thi[i]) for i in range(n_p)]
    rhs = ca.Function("rhs", [x, u, t, theta], [ca.vertcat(uav_rhs(z, u, ths), *p_dot)])
    lag = uav_lagrange(z, u, ths)
    for i in range(n_p):
        lag = lag + target_lagrange(p[i], z, u, t, ths, thi[i])
    lagrange = ca.Function("lagrange", [x, u, t, theta], [lag])
    end = ca.SX.zeros(len(mayer_names))
    for i in range(n_p):
        end = end + target_mayer(p[i], z, ths, thi[i])
    mayer = ca.Function("mayer", [x, theta], [end])
    return OcpModel(
        key=(kind, n_p),
        kind=kind,
        n_p=n_p,
        n_shared=n_shared,
        n_per_target=n_per,
        uav_rhs=uav_rhs,
        target_rhs=target_rhs,
        uav_lagrange=uav_lagrange,
        target_lagrange=target_lagrange,
        target_mayer=target_mayer,
        lagrange_names=lagrange_names,
        mayer_names=mayer_names,
        rhs=rhs,
        lagrange=lagrange,
        mayer=mayer,
        p_scale=p_scale,
        objective_scale=objective_scale,
    )


@dataclass(frozen=True)
class Targets:
    """Point targets for the warm-start heuristics: positions at t = 0 (n, 2) in m, velocities
    (n, 2) in m/s. A target's priority (larger = visit earlier) is its system state raised to
    ``weight_power`` (p_i^2 for the tracking OCP, the integrand of (4.7))."""

    xy0_m: np.ndarray
    v_mps: np.ndarray
    weight_power: float = 2.0

    def weight(self, p: np.ndarray) -> np.ndarray:
        return np.asarray(np.maximum(p, 0.0) ** self.weight_power, dtype=float)

    def at(self, t_s: float) -> np.ndarray:
        """Positions at time ``t_s`` (4.5d)."""
        return self.xy0_m + t_s * self.v_mps


@dataclass(frozen=True, eq=False)
class OcpInstance:
    """The numbers of one OCP: a model's parameters, initial states, bounds and horizon.

    Times run from 0 (the solve time) to ``horizon_s``, split into ``n_intervals`` equal
    intervals on which the turn rate is constant. ``capture_radius_m`` is the distance at which
    the pursuit warm start counts a target as observed.
    """

    model: OcpModel
    theta: np.ndarray
    z0: np.ndarray
    p0: np.ndarray
    bounds: PathBounds
    speed_mps: float
    horizon_s: float
    n_intervals: int
    targets: Targets
    capture_radius_m: float

    def __post_init__(self) -> None:
        if self.theta.shape != (self.model.n_theta,):
            raise ValueError(f"theta needs {self.model.n_theta} values, got {self.theta.shape}")
        if self.p0.shape != (self.model.n_p,) or self.z0.shape != (N_Z,):
            raise ValueError(f"p0 needs shape ({self.model.n_p},) and z0 (3,)")
        if not (self.horizon_s > 0.0 and self.n_intervals >= 1):
            raise ValueError(
                f"horizon must be positive with at least one interval, got "
                f"{self.horizon_s} s and {self.n_intervals} intervals"
            )

    @property
    def dt_s(self) -> float:
        return self.horizon_s / self.n_intervals

    @property
    def x0(self) -> np.ndarray:
        return np.concatenate([self.z0, self.p0])

    def with_intervals(self, n_intervals: int) -> OcpInstance:
        """The same problem on another grid (the refinement of 4.5 adds 10 % at a time)."""
        return replace(self, n_intervals=int(n_intervals))


def intervals_for(horizon_s: float, dt_s: float) -> int:
    """The number of equal intervals closest to the desired step, at least 1 (Table 4.1)."""
    return max(1, math.ceil(horizon_s / dt_s - 1e-9))


# --------------------------------------------------------------------------- Chapter 4


@dataclass(frozen=True)
class TrackingParams:
    """Table 4.1: weights of (4.7), UAV (4.4) and uncertainty model (4.5) constants."""

    mu1: float = 1e-4
    mu2: float = 1e-6
    mu3: float = 1e-3
    speed_mps: float = 22.0
    u_max_rps: float = turn_rate_limit_rps(22.0)
    q0_m2: float = 1.0
    r_m2: float = 5e3
    k0_per_m2: float = 3.3e-5
    dt_s: float = 2.0


TRACKING_SHARED = ("speed_mps", "k0_per_m2", "d_max_m2", "mu1", "mu2", "mu3")
TRACKING_PER_ICEBERG = ("x0_m", "y0_m", "vx_mps", "vy_mps", "r_m2", "q0_m2")


TargetFunctions = tuple[ca.Function, ca.Function, ca.Function, ca.Function, ca.Function]
"""(uav_rhs, target_rhs, uav_lagrange, target_lagrange, target_mayer), see OcpModel."""


@functools.cache
def _tracking_functions() -> TargetFunctions:
    """Per-iceberg functions of (4.4), (4.5a)-(4.5f), (4.7)."""
    z = ca.SX.sym("z", N_Z)
    p = ca.SX.sym("p")
    u = ca.SX.sym("u")
    t = ca.SX.sym("t")
    ths = ca.SX.sym("ths", len(TRACKING_SHARED))
    thi = ca.SX.sym("thi", len(TRACKING_PER_ICEBERG))
    speed, k0, d_max, mu1, mu2, mu3 = (ths[i] for i in range(len(TRACKING_SHARED)))
    xi0 = ca.reshape(thi[0:2], 1, 2)
    v = ca.reshape(thi[2:4], 1, 2)
    p_dot = tracking_uncertainty_rhs(p, z[:2], t, xi0, v, thi[4], thi[5], k0, d_max)  # (4.5a)
    args = [p, z, u, t, ths, thi]
    return (
        ca.Function("uav_rhs", [z, u, ths], [dubins_rhs(z, u, speed)]),  # (4.4a)
        ca.Function("target_rhs", args, [p_dot]),
        ca.Function("uav_lagrange", [z, u, ths], [ca.vertcat(0, mu2 * u**2)]),  # (4.7)
        ca.Function("target_lagrange", args, [ca.vertcat(mu1 * p**2, 0)]),  # (4.7)
        ca.Function("target_mayer", [p, z, ths, thi], [mu3 * p**2]),  # (4.7), end point
    )


@functools.cache
def tracking_model(n_icebergs: int) -> OcpModel:
    """The symbolic OCP (4.4), (4.5a)-(4.5f), (4.7) for ``n_icebergs`` icebergs.

    Shared parameters :data:`TRACKING_SHARED`, per iceberg :data:`TRACKING_PER_ICEBERG`.
    Lagrange terms: J1 = mu1 sum p_i^2 and J2 = mu2 u^2; Mayer term J3 = mu3 sum p_i(T)^2 (4.7).
    """
    n = int(n_icebergs)
    if n < 1:
        raise ValueError(f"the tracking OCP needs at least one iceberg, got {n}")
    return stack_model(
        "tracking",
        n,
        *_tracking_functions(),
        ("J1", "J2"),
        ("J3",),
        p_scale=100.0,  # p0 in [100, 300] m^2 (Table 4.1)
        objective_scale=100.0,
    )


def tracking_instance(
    xi0_m: np.ndarray,
    v_mps: np.ndarray,
    p0_m2: np.ndarray,
    *,
    z0: np.ndarray,
    bounds: PathBounds,
    horizon_s: float,
    params: TrackingParams | None = None,
    r_m2: np.ndarray | None = None,
    q0_m2: np.ndarray | None = None,
) -> OcpInstance:
    """The tracking OCP for icebergs at ``xi0_m`` (n, 2) moving at ``v_mps`` (n, 2) with initial
    variances ``p0_m2`` (n,), the UAV starting at ``z0`` = (x, y, psi).

    ``r_m2`` and ``q0_m2`` default to Table 4.1's scalars for every iceberg.
    """
    prm = params or TrackingParams()
    xi0 = np.asarray(xi0_m, dtype=float).reshape(-1, 2)
    n = xi0.shape[0]
    v = np.asarray(v_mps, dtype=float).reshape(n, 2)
    p0 = np.asarray(p0_m2, dtype=float).reshape(n)
    r = np.full(n, prm.r_m2) if r_m2 is None else np.asarray(r_m2, dtype=float).reshape(n)
    q0 = np.full(n, prm.q0_m2) if q0_m2 is None else np.asarray(q0_m2, dtype=float).reshape(n)
    d_max = bounds.max_squared_distance_m2  # (4.5f)
    shared = [prm.speed_mps, prm.k0_per_m2, d_max, prm.mu1, prm.mu2, prm.mu3]
    per_iceberg = np.column_stack([xi0, v, r, q0])  # rows in TRACKING_PER_ICEBERG order
    theta = np.concatenate([shared, per_iceberg.ravel()])
    return OcpInstance(
        model=tracking_model(n),
        theta=theta,
        z0=np.asarray(z0, dtype=float).reshape(N_Z),
        p0=p0,
        bounds=bounds,
        speed_mps=prm.speed_mps,
        horizon_s=float(horizon_s),
        n_intervals=intervals_for(horizon_s, prm.dt_s),
        targets=Targets(xy0_m=xi0, v_mps=v, weight_power=2.0),
        capture_radius_m=1.0 / math.sqrt(2.0 * prm.k0_per_m2),
    )
