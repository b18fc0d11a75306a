"""The trail simulation of 5.6.4 for the ``sat`` 2 planner: the UAV alone, flown by the heading
P-controller (5.28) on exact arcs of a fixed step.

    psi_d = atan2(y_d - y, x_d - x),   u = psi_d - psi   (wrapped, clipped to +-u_lim)   (5.28)

The thesis integrates the UAV together with every cell of the map (5.7) by Dormand-Prince; the
``sat`` 2 planner keeps its own search belief (:mod:`planners.sat.belief`) and needs only the
UAV's path here, so the turn rate is held over steps of ``dt_s`` and each step is the exact
Dubins arc (5.29b) of that rate: flyable by construction, and a thousand times cheaper than the
coupled integration. The switching rule is :mod:`planners.sat.trail`'s, checked at the steps:
on to the next node within ``accept_m`` of it, or when the UAV starts to move away from it
within ``pass_m``; after the last node the UAV keeps aiming at it.
"""

from __future__ import annotations

import math

import numpy as np

from planners.sat.trail import Trail


def steer(
    z0: np.ndarray,
    nodes_xy_m: np.ndarray,
    speed_mps: float,
    u_max_rps: float,
    horizon_s: float,
    *,
    accept_m: float,
    pass_m: float,
    dt_s: float = 0.5,
) -> Trail:
    """The trail through ``nodes_xy_m`` (m, 2) from ``z0`` = (x, y, psi), sampled every
    ``dt_s`` up to ``horizon_s`` (module docstring)."""
    nodes = np.asarray(nodes_xy_m, dtype=float).reshape(-1, 2).tolist()
    x, y, psi = (float(v) for v in z0)
    steps = max(1, math.ceil(horizon_s / dt_s - 1e-9))
    ts = [0.0]
    zs = [(x, y, psi)]
    us: list[float] = []
    visits: list[tuple[int, float]] = []
    target = 0
    for k in range(steps):
        t = k * dt_s
        h = min(dt_s, horizon_s - t)
        if target < len(nodes):
            gx, gy = nodes[target]
            dist = math.hypot(gx - x, gy - y)
            away = (x - gx) * math.cos(psi) + (y - gy) * math.sin(psi) > 0.0
            if dist <= accept_m or (away and dist <= pass_m):
                visits.append((target, t))
                target += 1
        gx, gy = nodes[min(target, len(nodes) - 1)] if nodes else (x, y)
        err = math.atan2(gy - y, gx - x) - psi
        err = (err + math.pi) % (2.0 * math.pi) - math.pi
        u = min(u_max_rps, max(-u_max_rps, err))  # (5.28), (5.29c)
        x, y, psi = _arc(x, y, psi, u, speed_mps, h)  # (5.29b)
        us.append(u)
        ts.append(t + h)
        zs.append((x, y, psi))
    us.append(us[-1] if us else 0.0)
    used = tuple(range(min(len(nodes), len(visits) + 1)))
    return Trail(np.array(ts), np.array(zs), np.array(us), tuple(visits), used, None, steps)


def _arc(x: float, y: float, psi: float, u: float, speed: float, t: float) -> tuple:
    """The exact state after ``t`` seconds at turn rate ``u`` (the chord of the arc)."""
    half = 0.5 * u * t
    chord = speed * t * (math.sin(half) / half if abs(half) > 1e-12 else 1.0)
    mid = psi + half
    return x + chord * math.cos(mid), y + chord * math.sin(mid), psi + 2.0 * half
