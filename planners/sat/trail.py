"""The trail simulation of 5.6.4: the UAV flies the traversal under a heading P-controller while
the probability map evolves, integrated together by Dormand-Prince (scipy's RK45).

State: the UAV z = (x, y, psi) (5.29b) and every cell's p_i (5.7). The controller aims at the
next node of the trail (5.28):

    psi_d = atan2(y_d - y, x_d - x),   u = psi_d - psi                                (5.28)

with psi_d - psi wrapped to [-pi, pi) (the shorter turn) and u clipped to the turn-rate limit
(5.29c), as the UAV model allows no more. When to move on to the next node (not stated in the
thesis): when the UAV comes within ``accept_m`` of the node, or when it passes its closest
approach within ``pass_m`` (a P-controller can circle a node inside its turning circle for
ever). Both are terminal events of the integrator, so each switch is located exactly. After
the last node the controller keeps aiming at it (the UAV circles it) until the horizon.

The nodes "used by the trail" (5.6.5) are the ones visited before the horizon and the one being
approached at the horizon.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from sat_replay.angles import wrap_pi
from sat_replay.observers.probability_map import GridGeometry, probability_map_rhs


@dataclass(frozen=True, eq=False)
class Trail:
    """The simulated trail: ``t_s`` (k,) sample times from 0, ``z`` (k, 3) the UAV states,
    ``u_rps`` (k,) the commanded turn rate, ``visits`` (node index, time) in order, ``used``
    the indices of the nodes the trail used, ``p_end`` the cells' p_i at the horizon (None when
    the map was not simulated)."""

    t_s: np.ndarray
    z: np.ndarray
    u_rps: np.ndarray
    visits: tuple[tuple[int, float], ...]
    used: tuple[int, ...]
    p_end: np.ndarray | None
    rhs_evaluations: int

    @property
    def path_xy(self) -> np.ndarray:
        return self.z[:, :2]

    def z_at(self, t_s: np.ndarray) -> np.ndarray:
        """(m, 3) states at ``t_s`` by interpolation of the samples (heading unwrapped)."""
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        psi = np.unwrap(self.z[:, 2])
        return np.column_stack(
            [
                np.interp(t, self.t_s, self.z[:, 0]),
                np.interp(t, self.t_s, self.z[:, 1]),
                np.interp(t, self.t_s, psi),
            ]
        )


def heading_command(z: np.ndarray, target_xy: np.ndarray, u_max_rps: float) -> float:
    """u of (5.28): the heading error toward the target, wrapped and clipped to +-u_max."""
    psi_d = math.atan2(target_xy[1] - z[1], target_xy[0] - z[0])
    err = wrap_pi(psi_d - z[2])
    return min(u_max_rps, max(-u_max_rps, err))


@dataclass(frozen=True)
class CellModel:
    """The probability map for the trail (5.7): geometry, p_0, k0 and q."""

    geometry: GridGeometry
    p0: float
    k0_per_m2: float
    q: float


def simulate_trail(
    z0: np.ndarray,
    nodes_xy_m: np.ndarray,
    speed_mps: float,
    u_max_rps: float,
    horizon_s: float,
    *,
    accept_m: float,
    pass_m: float,
    cells: CellModel | None = None,
    p_cells0: np.ndarray | None = None,
    sample_dt_s: float = 1.0,
    max_step_s: float = 1.0,
    rtol: float = 1e-6,
    atol: float = 1e-6,
) -> Trail:
    """Fly the trail through ``nodes_xy_m`` (m, 2) from ``z0`` = (x, y, psi) for ``horizon_s``
    seconds (module docstring), with the cells (5.7) when ``cells`` and ``p_cells0`` are given.
    """
    nodes = np.asarray(nodes_xy_m, dtype=float).reshape(-1, 2)
    n_p = 0 if cells is None or p_cells0 is None else int(np.asarray(p_cells0).size)
    state = np.r_[np.asarray(z0, dtype=float), np.asarray(p_cells0, dtype=float) if n_p else []]
    target = 0
    t = 0.0
    evaluations = 0
    samples_t: list[float] = []
    samples_x: list[np.ndarray] = []
    visits: list[tuple[int, float]] = []
    pass_armed = True

    def rhs(_t: float, s: np.ndarray) -> np.ndarray:
        nonlocal evaluations
        evaluations += 1
        goal = nodes[min(target, len(nodes) - 1)]
        u = heading_command(s[:3], goal, u_max_rps)  # (5.28)
        out = np.empty_like(s)
        out[0] = speed_mps * math.cos(s[2])  # (5.29b)
        out[1] = speed_mps * math.sin(s[2])
        out[2] = u
        if n_p:
            assert cells is not None
            out[3:] = probability_map_rhs(  # (5.7)
                s[3:], s[None, :2], cells.geometry, cells.p0, cells.k0_per_m2, cells.q
            )
        return out

    def reached(_t: float, s: np.ndarray) -> float:
        goal = nodes[min(target, len(nodes) - 1)]
        return math.hypot(s[0] - goal[0], s[1] - goal[1]) - accept_m

    def receding(_t: float, s: np.ndarray) -> float:
        goal = nodes[min(target, len(nodes) - 1)]
        return (s[0] - goal[0]) * math.cos(s[2]) + (s[1] - goal[1]) * math.sin(s[2])

    reached.terminal = True  # type: ignore[attr-defined]
    reached.direction = -1  # type: ignore[attr-defined]
    receding.terminal = True  # type: ignore[attr-defined]
    receding.direction = 1  # type: ignore[attr-defined]

    samples_t.append(0.0)
    samples_x.append(state.copy())
    while t < horizon_s - 1e-9:
        active = target < len(nodes)
        events = [reached] if active else []
        if active and pass_armed:
            events.append(receding)
        t_stop = horizon_s if pass_armed or not active else min(horizon_s, t + 1.0)
        sol = solve_ivp(
            rhs,
            (t, t_stop),
            state,
            method="RK45",  # Dormand-Prince 5(4)
            dense_output=True,
            events=events or None,
            max_step=max_step_s,
            rtol=rtol,
            atol=atol,
        )
        if sol.status < 0:
            raise RuntimeError(f"trail integration failed at t = {t:.1f} s: {sol.message}")
        t_end = float(sol.t[-1])
        grid = np.arange(math.floor(t / sample_dt_s + 1.0) * sample_dt_s, t_end, sample_dt_s)
        if grid.size:
            samples_t += grid.tolist()
            samples_x += list(np.asarray(sol.sol(grid)).T)
        state = np.asarray(sol.y[:, -1], dtype=float)
        t = t_end
        if sol.status != 1:  # reached t_stop
            pass_armed = True
            continue
        fired = [(float(te[0]), k) for k, te in enumerate(sol.t_events) if te.size]
        t_event, which = min(fired)
        state = np.asarray(sol.y_events[which][0], dtype=float)
        t = t_event
        goal = nodes[target]
        near = math.hypot(state[0] - goal[0], state[1] - goal[1]) <= pass_m
        if events[which] is reached or near:
            visits.append((target, t))
            target += 1
            pass_armed = True
        else:
            pass_armed = False  # passed far away: look again after a second
        samples_t.append(t)
        samples_x.append(state.copy())
    samples_t.append(t)
    samples_x.append(state)
    order = np.argsort(samples_t, kind="stable")
    ts = np.asarray(samples_t)[order]
    xs = np.asarray(samples_x)[order]
    keep = np.r_[True, np.diff(ts) > 1e-9]
    ts, xs = ts[keep], xs[keep]
    z = xs[:, :3]
    u = np.array(
        [
            heading_command(zk, nodes[min(_target_at(tk, visits), len(nodes) - 1)], u_max_rps)
            for tk, zk in zip(ts, z, strict=True)
        ]
    )
    used = tuple(range(min(len(nodes), len(visits) + 1)))
    return Trail(ts, z, u, tuple(visits), used, xs[-1, 3:] if n_p else None, evaluations)


def _target_at(t_s: float, visits: list[tuple[int, float]]) -> int:
    """The node the controller aimed at at time ``t_s``."""
    return sum(1 for _, tv in visits if tv <= t_s + 1e-12)


def trail_length_m(trail: Trail) -> float:
    d = np.diff(trail.path_xy, axis=0)
    return float(np.hypot(d[:, 0], d[:, 1]).sum())
