"""The UAV as a Dubins vehicle (4.4) / (5.29b) and its path bounds (4.4b-d) / (5.29c-e).

State z = (x, y, psi): position in metres (x east, y north) and heading in radians from the x
axis; control u: turn rate in rad/s. The speed U (m/s) is constant.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from sat_replay.types import Area

GRAVITY_MPS2 = 9.81
"""g of Table 4.1."""


def dubins_rhs(z: ca.SX, u: ca.SX, speed_mps: ca.SX | float) -> ca.SX:
    """z_dot = (U cos psi, U sin psi, u)  (4.4a), (5.29b)."""
    return ca.vertcat(speed_mps * ca.cos(z[2]), speed_mps * ca.sin(z[2]), u)


def turn_rate_limit_rps(speed_mps: float, max_bank_rad: float = 5.0 * math.pi / 36.0) -> float:
    """u_max = (g / U) tan(phi_max) of Table 4.1 (coordinated turn at bank angle phi_max = 25 deg).

    For U = 22 m/s this is 0.2079 rad/s, a minimum turn radius U / u_max = 105.8 m (Table 5.1).
    """
    return GRAVITY_MPS2 / speed_mps * math.tan(max_bank_rad)


@dataclass(frozen=True)
class PathBounds:
    """The box the UAV must stay in and its turn-rate limit: (4.4b)-(4.4d), (5.29c)-(5.29e).

    ``x_min_m <= x <= x_max_m``, ``y_min_m <= y <= y_max_m`` and ``-u_max_rps <= u <= u_max_rps``.
    """

    x_min_m: float
    x_max_m: float
    y_min_m: float
    y_max_m: float
    u_max_rps: float

    def __post_init__(self) -> None:
        if not (self.x_min_m < self.x_max_m and self.y_min_m < self.y_max_m):
            raise ValueError(
                f"path bounds are empty: x in [{self.x_min_m}, {self.x_max_m}], "
                f"y in [{self.y_min_m}, {self.y_max_m}]"
            )
        if not self.u_max_rps > 0.0:
            raise ValueError(f"turn-rate limit must be positive, got {self.u_max_rps} rad/s")

    @classmethod
    def from_area(cls, area: Area, u_max_rps: float, eta_m: float = 0.0) -> PathBounds:
        """The area widened by the margin eta on every side: -eta <= x <= X + eta  (5.29d-e).

        With ``eta_m = 0`` these are the bounds (4.4c-d) of Chapter 4.
        """
        return cls(
            x_min_m=area.x_min_m - eta_m,
            x_max_m=area.x_max_m + eta_m,
            y_min_m=area.y_min_m - eta_m,
            y_max_m=area.y_max_m + eta_m,
            u_max_rps=u_max_rps,
        )

    @property
    def max_squared_distance_m2(self) -> float:
        """d_max = max(x_max - x_min, y_max - y_min)^2  (4.5f)."""
        return max(self.x_max_m - self.x_min_m, self.y_max_m - self.y_min_m) ** 2

    def contains(self, xy: np.ndarray, tol_m: float = 0.0) -> np.ndarray:
        """Whether each row of ``xy`` (k, 2) lies inside the box, widened by ``tol_m``."""
        xy = np.atleast_2d(xy)
        return (
            (xy[:, 0] >= self.x_min_m - tol_m)
            & (xy[:, 0] <= self.x_max_m + tol_m)
            & (xy[:, 1] >= self.y_min_m - tol_m)
            & (xy[:, 1] <= self.y_max_m + tol_m)
        )


def dubins_arc(
    z0: np.ndarray, u_rps: float | np.ndarray, speed_mps: float, t_s: np.ndarray
) -> np.ndarray:
    """Exact solution of (4.4a) under a constant turn rate, at times ``t_s`` (k,) after ``z0``.

    ``z0`` is one state (3,) or one per time (k, 3), ``u_rps`` a scalar or one per time. The
    displacement is the chord of the arc, U t sinc(u t / 2) (cos, sin)(psi0 + u t / 2), which
    has no singularity at u = 0. Returns (k, 3).
    """
    t = np.asarray(t_s, dtype=float).reshape(-1)
    z = np.broadcast_to(np.asarray(z0, dtype=float), (t.shape[0], 3))
    half_turn = 0.5 * np.asarray(u_rps, dtype=float) * t
    chord = speed_mps * t * np.sinc(half_turn / math.pi)  # np.sinc(x) = sin(pi x) / (pi x)
    mid = z[:, 2] + half_turn
    return np.column_stack(
        [z[:, 0] + chord * np.cos(mid), z[:, 1] + chord * np.sin(mid), z[:, 2] + 2.0 * half_turn]
    )
