"""The optimal control refinement of 5.6.5: the flyable path through the trail's nodes (5.29).

    min_u  integral_0^t_end  mu sum_i p_i(t)^2 + u(t)^2 dt                             (5.29a)
    s.t.   p_i' = -exp(-k0 d_i^2) p_i,  p_i(0) = 1   ((5.7) with q = 0, p0 = 1)
           z' = (U cos psi, U sin psi, u)                                             (5.29b)
           -u_lim <= u <= u_lim                                                       (5.29c)
           -eta <= x <= X + eta,  -eta <= y <= Y + eta                                (5.29d-e)

over the nodes the trail simulation used (object nodes at their trail positions), with
mu = 6 / n_cell (5.34). The model pieces are the chapter 4 package's: the Dubins right-hand side
and path bounds (:mod:`planners.ocp.dubins_model`) and the attraction dynamics
(:func:`planners.ocp.uncertainty.attraction_rhs`).

Transcription (choice; the thesis used collocation through CasADi and IPOPT): multiple
shooting on N equal intervals (t_end / dt_s), the turn rate constant on each, ``substeps`` RK4
steps per interval for the states and the integrand (one 2 s step gives the same optimum as
two, to 1e-5 of the objective re-evaluated finely, in half the time). One NLP is built per
(padded node count, N) and reused across replans: the node positions, weights, speed, k0, mu
and the initial state are NLP parameters; the node count is padded (to a multiple of 4, or to
the caller's fixed count) with weight-0 nodes far away.
IPOPT (MUMPS) solves it from the trail's states and turn rates (5.6.5: "initialised from the
trail").

The box (5.29d-e) is imposed through slacks s_k >= 0, x_min - s_k <= x_k <= x_max + s_k (and
y), with the exact penalty 100 sum s_k in the objective: a path inside the box costs nothing
extra and is found whenever the box can be kept (the penalty is far above the multipliers of
this objective), while a UAV that starts outside it, or at its edge heading out (the receding
horizon can leave it there), still gets the least violating path instead of an infeasible NLP.

The path handed on is the *re-simulated* one: the exact Dubins arcs of the optimal turn rates
from the UAV's state, so it is flyable by construction. The box constraints hold at the grid
points; between them an arc can bulge out by at most its sagitta r (1 - cos(U h / 2r)) (2.3 m
for 2 s at 22 m/s and r = 105.8 m), so the box is shrunk by that much and the whole continuous
path respects (5.29d-e).
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from planners.ocp.dubins_model import PathBounds, dubins_arc, dubins_rhs
from planners.ocp.solve import ipopt_status, ipopt_stop_option
from planners.ocp.uncertainty import attraction_rhs

MU_NUMERATOR = 6.0
"""The 6 of (5.34)."""
BOX_PENALTY_PER_M = 100.0
"""Weight of the box slack (exact L1 penalty, module docstring), per metre of violation."""
SEPARATION_PENALTY_PER_M = 100.0
"""Weight of the separation shortfall between UAVs (several UAVs), per metre."""
PAD_TO = 4
FAR_M = 1e6

IPOPT_OPTIONS: dict[str, Any] = {
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "print_time": False,
    "ipopt.linear_solver": "mumps",
    "ipopt.tol": 1e-6,
    "ipopt.acceptable_tol": 1e-4,
    "ipopt.acceptable_iter": 5,
    # MUMPS's default scaling mis-scales these KKT systems (the chapter 4 package's finding,
    # planners.ocp.solve), and the iterative refinement is not needed here
    "ipopt.mumps_scaling": 0,
    "ipopt.min_refinement_steps": 0,
}


def attraction_weight(n_cell: int) -> float:
    """mu = 6 / n_cell  (5.34)."""
    return MU_NUMERATOR / max(1, int(n_cell))


def sagitta_m(speed_mps: float, u_max_rps: float, dt_s: float) -> float:
    """The largest distance between an arc of one interval and its chord, in metres."""
    radius = speed_mps / u_max_rps
    return radius * (1.0 - math.cos(min(math.pi, speed_mps * dt_s / (2.0 * radius))))


@dataclass(frozen=True, eq=False)
class RefineProblem:
    """The numbers of one (5.29): the UAV state ``z0`` (3,), the nodes ``nodes_xy_m`` (n, 2),
    the bounds (5.29c-e), speed (m/s), k0 (1/m^2), mu, horizon and interval (s)."""

    z0: np.ndarray
    nodes_xy_m: np.ndarray
    bounds: PathBounds
    speed_mps: float
    k0_per_m2: float
    mu: float
    horizon_s: float = 100.0
    dt_s: float = 2.0

    @property
    def n_intervals(self) -> int:
        return max(1, round(self.horizon_s / self.dt_s))

    @property
    def h_s(self) -> float:
        return self.horizon_s / self.n_intervals


@dataclass(frozen=True, eq=False)
class Refined:
    """The OCP's answer: ``status`` (optimal, feasible, time_limit, infeasible, failed), the
    objective of (5.29a) re-evaluated on the re-simulated path, IPOPT's iterations, wall time,
    the grid times ``t_s`` (N+1,), states ``z`` (N+1, 3) of the re-simulated path, turn rates
    ``u_rps`` (N,), attraction states ``p`` (N+1, n) and IPOPT's message."""

    status: str
    objective: float
    iterations: int
    wall_s: float
    t_s: np.ndarray
    z: np.ndarray
    u_rps: np.ndarray
    p: np.ndarray
    message: str
    speed_mps: float
    guess_objective: float = math.nan
    outside_m: float = 0.0
    """How far the re-simulated path (sampled every 0.5 s) leaves the box (5.29d-e), metres."""
    guess_outside_m: float = 0.0

    @property
    def merit(self) -> float:
        """(5.29a) plus the box penalty on the largest violation: for comparing with the guess."""
        return self.objective + BOX_PENALTY_PER_M * self.outside_m

    @property
    def guess_merit(self) -> float:
        return self.guess_objective + BOX_PENALTY_PER_M * self.guess_outside_m

    def path_xy(self, step_s: float) -> np.ndarray:
        """(k, 2) positions every ``step_s`` seconds along the exact arcs, end included."""
        return sample_arcs(self.z[0], self.u_rps, self.speed_mps, self.t_s, step_s)[:, :2]


def sample_arcs(
    z0: np.ndarray, u_rps: np.ndarray, speed_mps: float, grid_s: np.ndarray, step_s: float
) -> np.ndarray:
    """(k, 3) states every ``step_s`` along the piecewise-constant turn rates from ``z0``."""
    times = np.arange(0.0, grid_s[-1] + 1e-9, step_s)
    if times[-1] < grid_s[-1] - 1e-9:
        times = np.append(times, grid_s[-1])
    states = _grid_states(z0, u_rps, speed_mps, grid_s)
    k = np.clip(np.searchsorted(grid_s, times, side="right") - 1, 0, u_rps.size - 1)
    out = np.empty((times.size, 3))
    for j in np.unique(k):
        sel = k == j
        out[sel] = dubins_arc(states[j], float(u_rps[j]), speed_mps, times[sel] - grid_s[j])
    return out


def _grid_states(
    z0: np.ndarray, u_rps: np.ndarray, speed_mps: float, grid_s: np.ndarray
) -> np.ndarray:
    """States at the grid times along the exact arcs of the turn rates."""
    states = np.empty((grid_s.size, 3))
    states[0] = z0
    for j in range(u_rps.size):
        h = grid_s[j + 1] - grid_s[j]
        states[j + 1] = dubins_arc(states[j], float(u_rps[j]), speed_mps, np.array([h]))[0]
    return states


@functools.cache
def _nlp(
    n_nodes: int,
    n_intervals: int,
    substeps: int,
    max_wall_s: float,
    n_others: int = 0,
    max_iter: int = 0,
) -> tuple[ca.Function, int]:
    """The multiple-shooting NLP of (5.29) for ``n_nodes`` (padded) nodes and N intervals,
    with IPOPT stopping after ``max_wall_s`` seconds (and ``max_iter`` iterations, 0: its
    default).

    Variables w = (x_0, u_0, x_1, ..., u_{N-1}, x_N, s_1..s_N), x = (x, y, psi, p_1..p_n),
    s_k >= 0 the box slack of grid point k; parameters P = (z0 (3), nodes (2n), weights (n),
    speed, k0, mu, h). Constraints: the initial state and shooting gaps (= 0), then for each
    k = 1..N the four rows x_k + s_k, x_k - s_k, y_k + s_k, y_k - s_k against the box (bounds
    given at solve time). Returns the solver and n_x.

    With ``n_others`` > 0 (several UAVs, not in the thesis) the UAV keeps a distance d from the
    planned positions q_jk of ``n_others`` other UAVs at the grid points k = 1..N: further
    variables sigma_1..sigma_N >= 0 and rows |(x_k, y_k) - q_jk|^2 + 2 d sigma_k >= d^2, with
    the exact penalty ``SEPARATION_PENALTY_PER_M`` sum sigma_k (sigma is the shortfall in
    metres, to first order); parameters P then end with q (2 n_others N) and d.
    """
    n = n_nodes
    nx = 3 + n
    x = ca.SX.sym("x", nx)
    u = ca.SX.sym("u")
    nodes = ca.SX.sym("nodes", n, 2)
    weights = ca.SX.sym("w", n)
    speed, k0, mu, h = (ca.SX.sym(s) for s in ("speed", "k0", "mu", "h"))
    z, p = x[:3], x[3:]
    xdot = ca.vertcat(dubins_rhs(z, u, speed), attraction_rhs(p, z[:2], nodes, k0))  # (5.29b)
    lag = mu * ca.sum1(weights * p**2) + u**2  # (5.29a)
    f = ca.Function("f", [x, u, nodes, weights, speed, k0, mu], [xdot, lag])
    params = [nodes, weights, speed, k0, mu]
    step = h / substeps
    xk, qk = x, ca.SX(0)
    for _ in range(substeps):  # RK4 of the states and the integrand
        k1, l1 = f(xk, u, *params)
        k2, l2 = f(xk + step / 2 * k1, u, *params)
        k3, l3 = f(xk + step / 2 * k2, u, *params)
        k4, l4 = f(xk + step * k3, u, *params)
        xk = xk + step / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        qk = qk + step / 6 * (l1 + 2 * l2 + 2 * l3 + l4)
    F = ca.Function("F", [x, u, nodes, weights, speed, k0, mu, h], [xk, qk])
    z0 = ca.SX.sym("z0", 3)
    P = ca.vertcat(z0, ca.vec(nodes), weights, speed, k0, mu, h)
    w, g = [], []
    X = ca.SX.sym("X0", nx)
    w.append(X)
    g.append(X - ca.vertcat(z0, ca.DM.ones(n)))
    J = ca.SX(0)
    states = []
    for k in range(n_intervals):
        U = ca.SX.sym(f"U{k}")
        w.append(U)
        x_end, q = F(X, U, nodes, weights, speed, k0, mu, h)
        J += q
        X = ca.SX.sym(f"X{k + 1}", nx)
        w.append(X)
        g.append(X - x_end)  # shooting gap
        states.append(X)
    slack = ca.SX.sym("s", n_intervals)
    w.append(slack)
    for k, Xk in enumerate(states):  # (5.29d-e), softened by s_k (module docstring)
        g.append(ca.vertcat(Xk[0] + slack[k], Xk[0] - slack[k], Xk[1] + slack[k], Xk[1] - slack[k]))
    J += BOX_PENALTY_PER_M * ca.sum1(slack)
    if n_others:
        others = ca.SX.sym("q", 2 * n_others * n_intervals)
        d_sep = ca.SX.sym("d_sep")
        sigma = ca.SX.sym("sigma", n_intervals)
        w.append(sigma)
        q = ca.reshape(others, 2, n_others * n_intervals)
        for j in range(n_others):
            for k, Xk in enumerate(states):
                c = q[:, j * n_intervals + k]
                gap = (Xk[0] - c[0]) ** 2 + (Xk[1] - c[1]) ** 2
                g.append(gap + 2.0 * d_sep * sigma[k])  # >= d^2
        J += SEPARATION_PENALTY_PER_M * ca.sum1(sigma)
        P = ca.vertcat(P, others, d_sep)
    nlp = {"x": ca.vertcat(*w), "f": J, "g": ca.vertcat(*g), "p": P}
    options: dict[str, Any] = {
        **IPOPT_OPTIONS,
        "ipopt.max_wall_time": float(max_wall_s),
        **ipopt_stop_option(nlp),  # ends the solve on a stop request (Ctrl-C, SIGTERM)
    }
    if max_iter:
        options["ipopt.max_iter"] = int(max_iter)
    name = f"sat_ocp_{n}_{n_intervals}" + (f"_sep{n_others}" if n_others else "")
    return ca.nlpsol(name, "ipopt", nlp, options), nx


def prepare(
    n_slots: int,
    horizon_s: float,
    dt_s: float,
    time_limit_s: float,
    substeps: int = 2,
    n_others: int = 0,
    max_iter: int = 0,
) -> None:
    """Build (and cache) the NLP ahead of the first solve (it takes a second or two)."""
    n_intervals = max(1, round(horizon_s / dt_s))
    wall = max(0.1, round(float(time_limit_s), 1))
    _nlp(int(n_slots), n_intervals, substeps, wall, int(n_others), int(max_iter))


def padded_count(n: int) -> int:
    return max(PAD_TO, PAD_TO * math.ceil(n / PAD_TO))


def refine(
    problem: RefineProblem,
    guess_z: np.ndarray,
    guess_u: np.ndarray,
    time_limit_s: float,
    substeps: int = 2,
    n_slots: int | None = None,
    others_xy_m: np.ndarray | None = None,
    separation_m: float = 0.0,
    max_iter: int = 0,
) -> Refined:
    """Solve (5.29) from the guess (``guess_z`` (N+1, 3) states at the grid times, ``guess_u``
    (N,) turn rates), IPOPT stopping after ``time_limit_s`` (rounded to 0.1 s: one solver is
    built per value). ``n_slots`` fixes the NLP's node count (default: the node count rounded up
    to a multiple of 4), so one built NLP serves every replan. ``others_xy_m`` (j, N+1, 2):
    other UAVs' planned positions at the grid times, to keep ``separation_m`` from (see
    :func:`_nlp`)."""
    t0 = time.perf_counter()
    N = problem.n_intervals
    h = problem.h_s
    nodes = np.asarray(problem.nodes_xy_m, dtype=float).reshape(-1, 2)
    n_real = nodes.shape[0]
    n = padded_count(n_real) if n_slots is None else int(n_slots)
    others = None if others_xy_m is None else np.asarray(others_xy_m, dtype=float)
    n_others = 0 if others is None else int(others.shape[0])
    wall = max(0.1, round(float(time_limit_s), 1))
    solver, nx = _nlp(n, N, substeps, wall, n_others, int(max_iter))
    if n_real > n:
        raise ValueError(f"{n_real} OCP nodes but the NLP has room for {n}")
    node_par = np.full((n, 2), FAR_M)
    node_par[:n_real] = nodes
    weights = np.r_[np.ones(n_real), np.zeros(n - n_real)]
    par = np.r_[problem.z0, node_par.ravel(order="F"), weights]
    par = np.r_[par, problem.speed_mps, problem.k0_per_m2, problem.mu, h]
    lbw, ubw = _bounds(problem, N, nx)
    lbg, ubg = _constraint_bounds(problem, N, nx)
    w0 = _initial(problem, guess_z, guess_u, node_par, N, nx, h)
    if others is not None and n_others:
        q = others[:, 1 : N + 1, :]  # (j, N, 2), the grid points 1..N
        par = np.r_[par, q.reshape(-1), float(separation_m)]
        lbw, ubw = np.r_[lbw, np.zeros(N)], np.r_[ubw, np.full(N, np.inf)]
        lbg = np.r_[lbg, np.full(n_others * N, float(separation_m) ** 2)]
        ubg = np.r_[ubg, np.full(n_others * N, np.inf)]
        guess_xy = guess_z[1 : N + 1, :2]
        short = float(separation_m) - np.sqrt(((guess_xy[None] - q) ** 2).sum(axis=2)).min(axis=0)
        w0 = np.r_[w0, np.maximum(0.0, short)]
    res = solver(x0=w0, lbx=lbw, ubx=ubw, lbg=lbg, ubg=ubg, p=par)
    stats = solver.stats()
    w = np.asarray(res["x"]).ravel()
    u = np.clip(w[nx :: nx + 1][:N], -problem.bounds.u_max_rps, problem.bounds.u_max_rps)
    grid = np.arange(N + 1) * h
    z = _grid_states(problem.z0, u, problem.speed_mps, grid)
    p = attraction_along(z, u, problem, nodes, grid)
    objective = objective_value(problem, u, p, grid)
    p_guess = attraction_along(guess_z, guess_u, problem, nodes, grid)
    guess_objective = objective_value(problem, guess_u, p_guess, grid)
    dense = sample_arcs(problem.z0, u, problem.speed_mps, grid, 0.5)[1:, :2]
    status = ipopt_status(stats)
    return Refined(
        status=status,
        objective=objective,
        iterations=int(stats.get("iter_count", 0)),
        wall_s=time.perf_counter() - t0,
        t_s=grid,
        z=z,
        u_rps=u,
        p=p,
        message=str(stats.get("return_status", "")),
        speed_mps=problem.speed_mps,
        guess_objective=guess_objective,
        outside_m=_outside_m(problem.bounds, dense),
        guess_outside_m=_outside_m(problem.bounds, guess_z[1:, :2]),
    )


def _outside_m(b: PathBounds, xy: np.ndarray) -> float:
    """The largest distance of the points ``xy`` (k, 2) outside the box, metres."""
    out = np.maximum.reduce(
        [
            b.x_min_m - xy[:, 0],
            xy[:, 0] - b.x_max_m,
            b.y_min_m - xy[:, 1],
            xy[:, 1] - b.y_max_m,
            np.zeros(xy.shape[0]),
        ]
    )
    return float(out.max(initial=0.0))


def _bounds(problem: RefineProblem, N: int, nx: int) -> tuple[np.ndarray, np.ndarray]:
    """(5.29c) on the turn rates, s_k >= 0 on the slacks."""
    b = problem.bounds
    size = (N + 1) * nx + N + N
    lbw = np.full(size, -np.inf)
    ubw = np.full(size, np.inf)
    u_idx = np.arange(N) * (nx + 1) + nx
    lbw[u_idx], ubw[u_idx] = -b.u_max_rps, b.u_max_rps  # (5.29c)
    lbw[(N + 1) * nx + N :] = 0.0
    return lbw, ubw


def _constraint_bounds(problem: RefineProblem, N: int, nx: int) -> tuple[np.ndarray, np.ndarray]:
    """Shooting gaps = 0, then the softened box rows (5.29d-e), the box shrunk by the sagitta
    (module docstring)."""
    b = problem.bounds
    margin = sagitta_m(problem.speed_mps, b.u_max_rps, problem.h_s)
    gaps = (N + 1) * nx
    lo, hi = b.x_min_m + margin, b.x_max_m - margin
    ylo, yhi = b.y_min_m + margin, b.y_max_m - margin
    box_lb = np.tile([lo, -np.inf, ylo, -np.inf], N)
    box_ub = np.tile([np.inf, hi, np.inf, yhi], N)
    return np.r_[np.zeros(gaps), box_lb], np.r_[np.zeros(gaps), box_ub]


def _initial(
    problem: RefineProblem,
    guess_z: np.ndarray,
    guess_u: np.ndarray,
    node_par: np.ndarray,
    N: int,
    nx: int,
    h: float,
) -> np.ndarray:
    grid = np.arange(N + 1) * h
    p = attraction_along(guess_z, guess_u, problem, node_par, grid)
    w0 = np.zeros((N + 1) * nx + N + N)
    w0[(N + 1) * nx + N :] = box_violation_m(problem, guess_z[1:, :2], per_point=True)
    for k in range(N + 1):
        base = k * (nx + 1)
        w0[base : base + 3] = guess_z[k]
        w0[base + 3 : base + nx] = p[k]
        if k < N:
            w0[base + nx] = guess_u[k]
    return w0


def box_violation_m(
    problem: RefineProblem, xy_m: np.ndarray, per_point: bool = False
) -> np.ndarray:
    """How far each point lies outside the (sagitta-shrunk) box, metres (0 inside); the max
    over the points unless ``per_point``."""
    b = problem.bounds
    margin = sagitta_m(problem.speed_mps, b.u_max_rps, problem.h_s)
    xy = np.atleast_2d(xy_m)
    out = np.maximum.reduce(
        [
            b.x_min_m + margin - xy[:, 0],
            xy[:, 0] - (b.x_max_m - margin),
            b.y_min_m + margin - xy[:, 1],
            xy[:, 1] - (b.y_max_m - margin),
            np.zeros(xy.shape[0]),
        ]
    )
    return out if per_point else np.asarray(out.max(initial=0.0))


def attraction_along(
    z: np.ndarray,
    u_rps: np.ndarray,
    problem: RefineProblem,
    nodes_xy_m: np.ndarray,
    grid_s: np.ndarray,
    substeps: int = 8,
) -> np.ndarray:
    """p_i at the grid times along the arcs from the grid states (exact decay integral by the
    trapezoid rule on ``substeps`` points per interval); p_i(0) = 1."""
    nodes = np.asarray(nodes_xy_m, dtype=float).reshape(-1, 2)
    n = nodes.shape[0]
    out = np.ones((grid_s.size, n))
    log_p = np.zeros(n)
    for k in range(u_rps.size):
        h = grid_s[k + 1] - grid_s[k]
        s = np.linspace(0.0, h, substeps + 1)
        pts = dubins_arc(z[k], float(u_rps[k]), problem.speed_mps, s)[:, :2]
        d2 = ((pts[:, None, :] - nodes[None, :, :]) ** 2).sum(axis=2)
        rate = np.exp(-problem.k0_per_m2 * d2)  # (5.7) with q = 0: p' = -exp(-k0 d^2) p
        log_p -= _trapezoid(rate, s)
        out[k + 1] = np.exp(log_p)
    return out


def _trapezoid(values: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The trapezoid rule along axis 0 (numpy's is np.trapezoid from 2.0, np.trapz before)."""
    dt = np.diff(t)
    mid = 0.5 * (values[1:] + values[:-1])
    return np.tensordot(dt, mid, axes=(0, 0))


def objective_value(
    problem: RefineProblem, u_rps: np.ndarray, p: np.ndarray, grid_s: np.ndarray
) -> float:
    """(5.29a) by the trapezoid rule on the grid (p) and exactly for the piecewise-constant u."""
    h = np.diff(grid_s)
    attraction = problem.mu * _trapezoid((p**2).sum(axis=1), grid_s)
    return float(attraction + np.sum(u_rps**2 * h))
