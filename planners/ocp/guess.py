"""Initial guesses: rollouts of simple feedback laws through the model, and the shifted previous
solution of a receding horizon.

- :func:`centre_guess`: no target information; pure pursuit of the area centre (the "cold"
  start every thesis transcription gets alike).
- :func:`order_guess`: a visiting order over the targets (:func:`visiting_order`) flown by a pure
  pursuit of each target's predicted position (4.5d).
- :func:`shifted_guess`: the previous solution's turn rates from the elapsed time on, then the
  pursuit of the visiting order once they run out.

Every guess is a rollout of the model from the instance's initial state, so its states are
consistent with its controls.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence

import numpy as np

from planners.ocp.problem import OcpInstance
from planners.ocp.result import Trajectory
from planners.ocp.structured import stage_stepper
from sat_replay.angles import wrap_pi

ControlLaw = Callable[[float, np.ndarray], float]
"""u = law(t_s, x) with x = (x, y, psi, p...)."""

PURSUIT_GAIN_PER_S = 1.0
BRUTE_FORCE_MAX = 5
"""Routes over at most this many targets are found by trying every order."""
"""Heading-error gain of the pursuit law (rad/s per rad), saturated at u_max."""


def rollout(instance: OcpInstance, law: ControlLaw) -> Trajectory:
    """Fly ``law`` (held constant on each interval, clipped to the turn-rate bound) through the
    model, one RK4 step per interval."""
    model = instance.model
    n = instance.n_intervals
    h = instance.dt_s
    step = stage_stepper(model)
    u_max = instance.bounds.u_max_rps
    xs = np.empty((n + 1, model.n_x))
    us = np.empty(n)
    xs[0] = instance.x0
    for k in range(n):
        us[k] = min(u_max, max(-u_max, law(k * h, xs[k])))
        xs[k + 1] = step(xs[k], float(us[k]), k * h, instance.theta, h)
    return Trajectory(
        t_s=np.arange(n + 1) * h, z=xs[:, :3], p=xs[:, 3:], u_rps=us, speed_mps=instance.speed_mps
    )


def _heading_law(
    instance: OcpInstance, aim: Callable[[float, np.ndarray], np.ndarray]
) -> ControlLaw:
    """Pure pursuit of the point ``aim(t, x)``, with a geofence: if the point one turn radius
    ahead is outside the bounds, aim at the centre of the bounds instead."""
    b = instance.bounds
    centre = np.array([(b.x_min_m + b.x_max_m) / 2, (b.y_min_m + b.y_max_m) / 2])
    radius = instance.speed_mps / b.u_max_rps

    def law(t_s: float, x: np.ndarray) -> float:
        ahead_x = x[0] + 1.2 * radius * math.cos(x[2])
        ahead_y = x[1] + 1.2 * radius * math.sin(x[2])
        inside = b.x_min_m <= ahead_x <= b.x_max_m and b.y_min_m <= ahead_y <= b.y_max_m
        target = aim(t_s, x) if inside else centre
        bearing = math.atan2(target[1] - x[1], target[0] - x[0])
        return PURSUIT_GAIN_PER_S * wrap_pi(bearing - x[2])

    return law


def centre_guess(instance: OcpInstance) -> Trajectory:
    """Pursue the centre of the area (uses no target information)."""
    b = instance.bounds
    centre = np.array([(b.x_min_m + b.x_max_m) / 2, (b.y_min_m + b.y_max_m) / 2])
    return rollout(instance, _heading_law(instance, lambda t, x: centre))


def _route_cost(
    order: Sequence[int], start_s: np.ndarray, legs_s: np.ndarray, weight: np.ndarray
) -> float:
    """Weighted latency: sum of weight_i x arrival time_i along the open route."""
    t = 0.0
    cost = 0.0
    prev = -1
    for i in order:
        t += start_s[i] if prev < 0 else legs_s[prev, i]
        cost += weight[i] * t
        prev = i
    return cost


def visiting_order(
    instance: OcpInstance, x: np.ndarray | None = None, t_s: float = 0.0
) -> list[int]:
    """An open route over every target from the UAV that minimises the weighted latency
    sum_i w_i T_i (T_i the arrival time, w_i the target's priority; for the tracking OCP w_i =
    p_i^2, the integrand of (4.7) that waits until a visit). Every order is tried up to
    BRUTE_FORCE_MAX targets; beyond, a greedy route (best weight per unit of travel time next)
    is improved by 2-opt and or-opt moves.

    Travel times are straight-line distances at the UAV speed between the targets' positions
    at ``t_s``; the first leg adds the turn from the UAV's heading (radius x angle).
    """
    x = instance.x0 if x is None else x
    tg = instance.targets
    pos = tg.at(t_s)
    n = pos.shape[0]
    weight = tg.weight(x[3:])
    radius = instance.speed_mps / instance.bounds.u_max_rps
    off = pos - x[:2]
    turn = np.abs([wrap_pi(math.atan2(o[1], o[0]) - x[2]) for o in off])
    start = (np.hypot(off[:, 0], off[:, 1]) + radius * turn) / instance.speed_mps
    legs = np.hypot(*(pos[:, None, :] - pos[None, :, :]).transpose(2, 0, 1)) / instance.speed_mps
    if n <= BRUTE_FORCE_MAX:
        best = min(
            itertools.permutations(range(n)), key=lambda o: _route_cost(o, start, legs, weight)
        )
        return list(best)
    order: list[int] = []
    left = set(range(n))
    t = 0.0
    while left:  # greedy: the best weight per unit of time next
        prev = order[-1] if order else -1
        nxt = max(
            left,
            key=lambda i: weight[i] / max(1e-6, start[i] if prev < 0 else legs[prev, i]),
        )
        t += start[nxt] if prev < 0 else legs[prev, nxt]
        order.append(nxt)
        left.remove(nxt)
    return _improve(order, start, legs, weight)


def _improve(
    order: list[int], start: np.ndarray, legs: np.ndarray, weight: np.ndarray
) -> list[int]:
    """2-opt (segment reversal) and or-opt (move one target) until no move improves."""
    best = _route_cost(order, start, legs, weight)
    n = len(order)
    improved = True
    while improved:
        improved = False
        for i in range(n - 1):
            for j in range(i + 1, n):
                cand = order[:i] + order[i : j + 1][::-1] + order[j + 1 :]
                c = _route_cost(cand, start, legs, weight)
                if c < best - 1e-9:
                    order, best, improved = cand, c, True
        for i in range(n):
            for j in range(n):
                if i == j:
                    continue
                rest = order[:i] + order[i + 1 :]
                cand = [*rest[:j], order[i], *rest[j:]]
                c = _route_cost(cand, start, legs, weight)
                if c < best - 1e-9:
                    order, best, improved = cand, c, True
    return order


class _OrderPursuit:
    """Pursue the targets one after another; a target counts as visited once the UAV is within
    the capture radius, or has passed its closest approach within twice that radius. When the
    route is done a new one is planned from where the UAV is, with its current priorities."""

    def __init__(self, instance: OcpInstance, order: Sequence[int]) -> None:
        self.instance = instance
        self.queue = list(order)
        self.last_d = math.inf
        self.law = _heading_law(instance, self._aim)

    def _aim(self, t_s: float, x: np.ndarray) -> np.ndarray:
        inst = self.instance
        r = inst.capture_radius_m
        for _ in range(2 * inst.model.n_p + 1):
            if not self.queue:
                self.queue = visiting_order(inst, x, t_s)
                self.last_d = math.inf
            i = self.queue[0]
            target = inst.targets.xy0_m[i] + t_s * inst.targets.v_mps[i]
            d = math.hypot(target[0] - x[0], target[1] - x[1])
            if d < r or (d < 2 * r and d > self.last_d):
                self.queue.pop(0)
                self.last_d = math.inf
                continue
            self.last_d = d
            return target
        return inst.targets.at(t_s)[0]

    def __call__(self, t_s: float, x: np.ndarray) -> float:
        return self.law(t_s, x)


def order_guess(instance: OcpInstance, order: Sequence[int] | None = None) -> Trajectory:
    """Fly the visiting order (default :func:`visiting_order`) by pure pursuit."""
    return rollout(
        instance, _OrderPursuit(instance, visiting_order(instance) if order is None else order)
    )


def shifted_guess(instance: OcpInstance, previous: Trajectory, elapsed_s: float) -> Trajectory:
    """The previous solution's turn rates from ``elapsed_s`` on, then the visiting-order
    pursuit once they run out (receding-horizon warm start)."""
    pursuit: _OrderPursuit | None = None
    end_s = previous.t_s[-1] - elapsed_s

    def law(t_s: float, x: np.ndarray) -> float:
        nonlocal pursuit
        if t_s < end_s - 1e-9:
            return float(previous.u_at(np.array([t_s + elapsed_s]))[0])
        if pursuit is None:
            pursuit = _OrderPursuit(instance, visiting_order(instance, x, t_s))
        return pursuit(t_s, x)

    return rollout(instance, law)
