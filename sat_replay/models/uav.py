"""The Dubins UAV (1.2)/(5.29b): constant speed U, heading rate u limited to +-u_lim (1.3).

Integrated exactly over a step for a constant turn rate (a circular arc), so the step size does
not bend the path.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sat_replay.angles import wrap_pi
from sat_replay.types import UavState


@dataclass
class DubinsUav:
    uav_id: int
    x_m: float
    y_m: float
    heading_rad: float
    speed_mps: float
    max_turn_rate_rps: float
    turn_rate_rps: float = 0.0

    @property
    def min_turn_radius_m(self) -> float:
        return self.speed_mps / self.max_turn_rate_rps

    def step(self, dt_s: float, turn_rate_rps: float) -> None:
        """Advance by dt with u clipped to +-u_lim (1.3); exact arc integration of (1.2)."""
        u = max(-self.max_turn_rate_rps, min(self.max_turn_rate_rps, turn_rate_rps))
        self.turn_rate_rps = u
        psi0 = self.heading_rad
        if abs(u) < 1e-9:
            self.x_m += self.speed_mps * dt_s * math.cos(psi0)
            self.y_m += self.speed_mps * dt_s * math.sin(psi0)
            return
        psi1 = psi0 + u * dt_s
        r = self.speed_mps / u
        self.x_m += r * (math.sin(psi1) - math.sin(psi0))
        self.y_m -= r * (math.cos(psi1) - math.cos(psi0))
        self.heading_rad = wrap_pi(psi1)

    def state(self, t_s: float) -> UavState:
        return UavState(
            self.uav_id,
            t_s,
            self.x_m,
            self.y_m,
            self.heading_rad,
            self.speed_mps,
            self.turn_rate_rps,
        )


def turn_rate_limit(speed_mps: float, min_turn_radius_m: float) -> float:
    """u_lim = U / r_min (a coordinated turn at constant speed)."""
    return speed_mps / min_turn_radius_m
