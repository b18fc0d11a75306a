"""Multiple shooting with RK4 that exploits the cascade structure of (4.4)-(4.5).

The UAV dynamics (4.4a) do not depend on the system states, and target i's state p_i depends
only on the UAV and on itself (4.5a). One RK4 step of the whole state x = (z; p) is therefore
exactly one RK4 step of the UAV alone, plus, for each target, one RK4 step of the pair
(z, p_i) keeping the p_i part. This transcription builds those two small stage functions once
per kind of model (independent of the number of targets and intervals), compiles them and
their derivatives to C (:mod:`planners.ocp.jit`), and lays the NLP out as maps over intervals
and targets. It is the same NLP as :mod:`planners.ocp.shooting` (same variables in the same
order, same equations), only evaluated far more cheaply.
"""

from __future__ import annotations

import functools

import casadi as ca
import numpy as np

from planners.ocp.jit import jit_options
from planners.ocp.nlp import TranscribedNlp
from planners.ocp.problem import N_Z, OcpModel


def _rk4(f, x: ca.SX, h: ca.SX, t0: ca.SX, substeps: int) -> tuple[ca.SX, ca.SX]:  # type: ignore[no-untyped-def]
    """RK4 of x' = f(x, t)[0] with the quadrature of f(x, t)[1], ``substeps`` equal steps."""
    step = h / substeps
    q = 0
    for s in range(substeps):
        tk = t0 + s * step
        k1, l1 = f(x, tk)
        k2, l2 = f(x + step / 2 * k1, tk + step / 2)
        k3, l3 = f(x + step / 2 * k2, tk + step / 2)
        k4, l4 = f(x + step * k3, tk + step)
        x = x + step / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        q = q + step / 6 * (l1 + 2 * l2 + 2 * l3 + l4)
    return x, q


@functools.cache
def stage_functions(
    uav_rhs: ca.Function,
    target_rhs: ca.Function,
    uav_lagrange: ca.Function,
    target_lagrange: ca.Function,
    substeps: int,
    compiled: bool,
) -> tuple[ca.Function, ca.Function]:
    """F_z(z, u, ths, h) -> (z_end, q_uav) and F_p(p_i, z, u, t0, ths, thi, h) -> (p_i_end, q_i)."""
    z = ca.SX.sym("z", N_Z)
    p = ca.SX.sym("p")
    u = ca.SX.sym("u")
    t0 = ca.SX.sym("t0")
    h = ca.SX.sym("h")
    ths = ca.SX.sym("ths", uav_rhs.numel_in(2))
    thi = ca.SX.sym("thi", target_rhs.numel_in(5))
    opts = jit_options() if compiled else {}
    z_end, q_z = _rk4(
        lambda x, t: (uav_rhs(x, u, ths), uav_lagrange(x, u, ths)), z, h, t0, substeps
    )
    fz = ca.Function("ocp_stage_uav", [z, u, ths, h], [z_end, q_z], opts)

    def pair(x: ca.SX, t: ca.SX) -> tuple[ca.SX, ca.SX]:
        zz, pp = x[:N_Z], x[N_Z]
        dx = ca.vertcat(uav_rhs(zz, u, ths), target_rhs(pp, zz, u, t, ths, thi))
        return dx, target_lagrange(pp, zz, u, t, ths, thi)

    x_end, q_p = _rk4(pair, ca.vertcat(z, p), h, t0, substeps)
    fp = ca.Function("ocp_stage_target", [p, z, u, t0, ths, thi, h], [x_end[N_Z], q_p], opts)
    return fz, fp


@functools.cache
def transcribe_structured(
    model: OcpModel, n_intervals: int, substeps: int = 1, compiled: bool = True
) -> TranscribedNlp:
    """Multiple shooting, RK4, the stage functions mapped over intervals and targets (MX)."""
    fz, fp = stage_functions(
        model.uav_rhs,
        model.target_rhs,
        model.uav_lagrange,
        model.target_lagrange,
        substeps,
        compiled,
    )
    n, nx, N = model.n_p, model.n_x, n_intervals
    w = ca.MX.sym("w", N * (nx + 1) + nx)
    params = ca.MX.sym("P", model.n_theta + nx + 1)
    theta = params[: model.n_theta]
    x0 = params[model.n_theta : model.n_theta + nx]
    h = params[-1]
    ths = theta[: model.n_shared]
    th_targets = ca.reshape(theta[model.n_shared :], model.n_per_target, n)
    stages = ca.reshape(w[: N * (nx + 1)], nx + 1, N)
    x_k, u_k = stages[:nx, :], stages[nx, :]
    x_end_node = w[N * (nx + 1) :]
    x_next = ca.horzcat(x_k[:, 1:], x_end_node)
    t_k = h * ca.DM(np.arange(N)).T
    z_end, q_z = fz.map(N)(x_k[:N_Z, :], u_k, ths, h)
    p_in = ca.reshape(x_k[N_Z:, :].T, 1, N * n)  # target-major: column i N + k
    # Inputs that vary over intervals repeat per target; a target's parameters per interval
    # (explicitly: CasADi broadcasts only whole inputs, not columns).
    th_rep = ca.horzcat(*[ca.repmat(th_targets[:, i], 1, N) for i in range(n)])
    p_end, q_p = fp.map(N * n)(
        p_in,
        ca.repmat(x_k[:N_Z, :], 1, n),
        ca.repmat(u_k, 1, n),
        ca.repmat(t_k, 1, n),
        ths,
        th_rep,
        h,
    )
    p_end_m = ca.reshape(p_end, N, n).T
    gaps = ca.vertcat(x_next[:N_Z, :] - z_end, x_next[N_Z:, :] - p_end_m)  # shooting gaps
    g = ca.vertcat(x_k[:, 0] - x0, ca.vec(gaps))
    mayer = model.target_mayer.map(n)(x_end_node[N_Z:].T, x_end_node[:N_Z], ths, th_targets)
    terms = ca.vertcat(ca.sum2(q_z) + ca.sum2(q_p), ca.sum2(mayer))
    states = ca.horzcat(x_k, x_end_node)
    extract = ca.Function("extract", [w, params], [states, u_k, terms])
    stride = nx + 1
    starts = np.arange(N + 1) * stride
    z_index = starts[:, None] + np.arange(N_Z)[None, :]
    p_index = starts[:, None] + N_Z + np.arange(n)[None, :]
    bounded = np.ones(N + 1, dtype=bool)
    bounded[0] = False
    return TranscribedNlp(
        transcription="ms-structured",
        model=model,
        n_intervals=N,
        nlp={"x": w, "f": ca.sum1(terms), "g": g, "p": params},
        extract=extract,
        z_index=z_index,
        z_frac=np.arange(N + 1, dtype=float),
        z_bounded=bounded,
        p_index=p_index,
        p_frac=np.arange(N + 1, dtype=float),
        u_index=starts[:N] + nx,
        stage_sizes=((nx, 1, nx),) + ((nx, 1, 0),) * (N - 1) + ((nx, 0, 0),),
    )
