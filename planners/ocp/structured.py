"""Multiple shooting with RK4 that exploits the cascade structure of (4.4)-(4.5) (``fast``).

The UAV dynamics (4.4a) do not depend on the system states, and target i's state p_i depends
only on the UAV and on itself (4.5a). So one RK4 step of the whole state x = (z; p) is exactly
one RK4 step of the UAV alone plus, for each target, one RK4 step of the pair (z, p_i) keeping
its p_i part; and the Lagrangian's Hessian of a stage is the UAV's 4 x 4 block (z, u) plus one
5 x 5 block (p_i, z, u) per target, with no p_i-p_j coupling.

This module writes those stage functions with their first and second derivatives once per kind
of model (independent of the number of targets and intervals), compiles them to C
(:mod:`planners.ocp.compiled`), and assembles the NLP's constraint Jacobian, objective
gradient and Lagrangian Hessian from maps of them over intervals and targets, through constant
index maps computed here. It is the same NLP as :mod:`planners.ocp.shooting` (same variables
in the same order, same constraints, same derivatives; ``tests/test_ocp_structured.py``
compares them), only much cheaper to evaluate than CasADi's generic derivatives of the whole
NLP.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np

from planners.ocp.compiled import compile_functions
from planners.ocp.nlp import TranscribedNlp
from planners.ocp.problem import N_Z, OcpModel

Rhs = Callable[[ca.SX, ca.SX], tuple[ca.SX, ca.SX]]


def _rk4(f: Rhs, x: ca.SX, h: ca.SX, t0: ca.SX, substeps: int) -> tuple[ca.SX, ca.SX]:
    """RK4 of x' = f(x, t)[0] with the quadrature of f(x, t)[1], ``substeps`` equal steps."""
    step = h / substeps
    q: ca.SX = 0
    for s in range(substeps):
        tk = t0 + s * step
        k1, l1 = f(x, tk)
        k2, l2 = f(x + step / 2 * k1, tk + step / 2)
        k3, l3 = f(x + step / 2 * k2, tk + step / 2)
        k4, l4 = f(x + step * k3, tk + step)
        x = x + step / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        q = q + step / 6 * (l1 + 2 * l2 + 2 * l3 + l4)
    return x, q


@dataclass(frozen=True)
class StageFunctions:
    """Compiled stage functions and derivatives (v_z = (z, u), v_p = (p_i, z, u), v_e = (p_i, z)).

    - ``uav(z, u, ths, h) -> (z_end, q_z, dz_end/dv_z, d sum q_z/dv_z)``
    - ``uav_hess(z, u, ths, h, sigma, lam_z) -> Hess_vz(sigma sum q_z - lam_z' z_end)``
    - ``target(p, z, u, t0, ths, thi, h) -> (p_end, q_p, dp_end/dv_p, d sum q_p/dv_p)``
    - ``target_hess(p, z, u, t0, ths, thi, h, sigma, lam_p) -> Hess_vp(sigma sum q_p - lam_p p_end)``
    - ``end(p, z, ths, thi, sigma) -> (E, d sum E/dv_e, Hess_ve(sigma sum E))``
    """

    uav: ca.Function
    uav_hess: ca.Function
    target: ca.Function
    target_hess: ca.Function
    end: ca.Function
    uav_value: ca.Function
    target_value: ca.Function
    end_value: ca.Function
    """Values only, uncompiled: CasADi can differentiate them (nlpsol derives a gradient
    function from f and g at set-up even when it is handed the derivatives)."""


@functools.cache
def stage_functions(model_kind_functions: tuple[ca.Function, ...], substeps: int, compiled: bool) -> StageFunctions:
    """Build (and compile) the stage functions of a model kind, see :class:`StageFunctions`."""
    uav_rhs, target_rhs, uav_lagrange, target_lagrange, target_mayer = model_kind_functions
    z = ca.SX.sym("z", N_Z)
    p = ca.SX.sym("p")
    u = ca.SX.sym("u")
    t0 = ca.SX.sym("t0")
    h = ca.SX.sym("h")
    sigma = ca.SX.sym("sigma")
    lam_z = ca.SX.sym("lam_z", N_Z)
    lam_p = ca.SX.sym("lam_p")
    ths = ca.SX.sym("ths", uav_rhs.numel_in(2))
    thi = ca.SX.sym("thi", target_rhs.numel_in(5))

    z_end, q_z = _rk4(
        lambda x, t: (uav_rhs(x, u, ths), uav_lagrange(x, u, ths)), z, h, t0, substeps
    )
    v_z = ca.vertcat(z, u)
    hz, _ = ca.hessian(sigma * ca.sum1(q_z) - ca.dot(lam_z, z_end), v_z)
    uav = ca.Function(
        "ocp_uav_stage",
        [z, u, ths, h],
        [z_end, q_z, ca.densify(ca.jacobian(z_end, v_z)), ca.densify(ca.jacobian(ca.sum1(q_z), v_z))],
    )
    uav_hess = ca.Function("ocp_uav_hess", [z, u, ths, h, sigma, lam_z], [ca.densify(hz)])

    def pair(x: ca.SX, t: ca.SX) -> tuple[ca.SX, ca.SX]:
        zz, pp = x[:N_Z], x[N_Z]
        dx = ca.vertcat(uav_rhs(zz, u, ths), target_rhs(pp, zz, u, t, ths, thi))
        return dx, target_lagrange(pp, zz, u, t, ths, thi)

    x_end, q_p = _rk4(pair, ca.vertcat(z, p), h, t0, substeps)
    p_end = x_end[N_Z]
    v_p = ca.vertcat(p, z, u)
    hp, _ = ca.hessian(sigma * ca.sum1(q_p) - lam_p * p_end, v_p)
    args = [p, z, u, t0, ths, thi, h]
    target = ca.Function(
        "ocp_target_stage",
        args,
        [p_end, q_p, ca.densify(ca.jacobian(p_end, v_p)), ca.densify(ca.jacobian(ca.sum1(q_p), v_p))],
    )
    target_hess = ca.Function("ocp_target_hess", [*args, sigma, lam_p], [ca.densify(hp)])

    e = target_mayer(p, z, ths, thi)
    v_e = ca.vertcat(p, z)
    he, _ = ca.hessian(sigma * ca.sum1(e), v_e)
    end = ca.Function(
        "ocp_target_end",
        [p, z, ths, thi, sigma],
        [ca.densify(e), ca.densify(ca.jacobian(ca.sum1(e), v_e)), ca.densify(he)],
    )
    values = [
        ca.Function("ocp_uav_value", [z, u, ths, h], [z_end, q_z]),
        ca.Function("ocp_target_value", args, [p_end, q_p]),
        ca.Function("ocp_end_value", [p, z, ths, thi], [ca.densify(e)]),
    ]
    funcs = [uav, uav_hess, target, target_hess, end]
    if compiled:
        funcs = compile_functions(f"ocp_stages_{len(thi.nz)}_{substeps}", funcs)
    return StageFunctions(*funcs, *values)


@dataclass(frozen=True)
class _Assembly:
    """Where each stage value lands: a sparsity and, per value, its nonzero (or row) index."""

    sparsity: ca.Sparsity
    matrix: ca.DM  # (nnz, n_values) 0/1: sums the values into the nonzeros


def _assemble(n_rows: int, n_cols: int, rows: np.ndarray, cols: np.ndarray) -> _Assembly:
    sp, mapping = ca.Sparsity.triplet(n_rows, n_cols, rows.tolist(), cols.tolist(), True)
    n_vals = rows.shape[0]
    summing = ca.Sparsity.triplet(sp.nnz(), n_vals, list(mapping), list(range(n_vals)))
    return _Assembly(sp, ca.DM(summing, 1.0))


class _Index:
    """Positions of variables and constraints in the stage-by-stage layout
    w = (x_0, u_0, x_1, u_1, ..., x_N), g = (x_0 - x0, gap_0, ..., gap_{N-1})."""

    def __init__(self, n_p: int, n_intervals: int) -> None:
        self.n_p, self.N = n_p, n_intervals
        self.nx = N_Z + n_p
        self.stride = self.nx + 1
        self.n_w = n_intervals * self.stride + self.nx
        self.n_g = self.nx * (n_intervals + 1)

    def z(self, k: np.ndarray) -> np.ndarray:
        return k[..., None] * self.stride + np.arange(N_Z)

    def p(self, i: np.ndarray, k: np.ndarray) -> np.ndarray:
        return k * self.stride + N_Z + i

    def u(self, k: np.ndarray) -> np.ndarray:
        return k * self.stride + self.nx

    def gap_row(self, k: np.ndarray, j: np.ndarray) -> np.ndarray:
        return self.nx + k * self.nx + j


def _local_to_global_uav(ix: _Index) -> np.ndarray:
    """(N, 4): global indices of v_z = (z, u) per interval."""
    k = np.arange(ix.N)
    return np.column_stack([ix.z(k), ix.u(k)])


def _local_to_global_target(ix: _Index) -> np.ndarray:
    """(n N, 5): global indices of v_p = (p_i, z, u), rows target-major (i N + k)."""
    i, k = np.divmod(np.arange(ix.n_p * ix.N), ix.N)
    return np.column_stack([ix.p(i, k), ix.z(k), ix.u(k)])


def _local_to_global_end(ix: _Index) -> np.ndarray:
    """(n, 4): global indices of v_e = (p_i, z_N) per target."""
    i = np.arange(ix.n_p)
    k = np.full(ix.n_p, ix.N)
    return np.column_stack([ix.p(i, k), ix.z(k)])


def _dense_block_entries(glob: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Row/column globals for every entry of dense local blocks vec'd column-major:
    block b (glob[b] its m globals) entry (a, c) at position b m^2 + c m + a."""
    m = glob.shape[1]
    a = np.tile(np.arange(m), m)
    c = np.repeat(np.arange(m), m)
    return glob[:, a].ravel(), glob[:, c].ravel()


def _hessian_assembly(ix: _Index) -> tuple[_Assembly, list[np.ndarray]]:
    """Upper-triangle Hessian: which entries of the Hz, Hp, HE blocks are kept, and where."""
    keep: list[np.ndarray] = []
    rows_all: list[np.ndarray] = []
    cols_all: list[np.ndarray] = []
    for glob in (_local_to_global_uav(ix), _local_to_global_target(ix), _local_to_global_end(ix)):
        r, c = _dense_block_entries(glob)
        sel = np.nonzero(r <= c)[0]
        keep.append(sel)
        rows_all.append(r[sel])
        cols_all.append(c[sel])
    asm = _assemble(ix.n_w, ix.n_w, np.concatenate(rows_all), np.concatenate(cols_all))
    return asm, keep


def _jacobian_assembly(ix: _Index) -> _Assembly:
    """Constraint Jacobian: the identities of x_0 and x_{k+1}, then -dF/dv of each stage."""
    N, n, nx = ix.N, ix.n_p, ix.nx
    rows = [np.arange(nx)]
    cols = [np.arange(nx)]
    k, j = np.divmod(np.arange(N * nx), nx)
    rows.append(ix.gap_row(k, j))
    cols.append((k + 1) * ix.stride + j)
    glob_z = _local_to_global_uav(ix)  # Jz blocks (3 x 4), vec column-major: k 12 + c 3 + a
    a = np.tile(np.arange(N_Z), 4)
    c = np.repeat(np.arange(4), N_Z)
    kk = np.repeat(np.arange(N), 12)
    rows.append(ix.gap_row(kk, np.tile(a, N)))
    cols.append(glob_z[kk, np.tile(c, N)])
    glob_p = _local_to_global_target(ix)  # Jp blocks (1 x 5): (i N + k) 5 + c
    b = np.repeat(np.arange(n * N), 5)
    i, kb = np.divmod(b, N)
    rows.append(ix.gap_row(kb, N_Z + i))
    cols.append(glob_p[b, np.tile(np.arange(5), n * N)])
    return _assemble(ix.n_g, ix.n_w, np.concatenate(rows), np.concatenate(cols))


def _gradient_assembly(ix: _Index) -> _Assembly:
    """Objective gradient rows: the v_z, v_p, v_e gradients of each stage and end term."""
    rows = [
        _local_to_global_uav(ix).ravel(),
        _local_to_global_target(ix).ravel(),
        _local_to_global_end(ix).ravel(),
    ]
    r = np.concatenate(rows)
    return _assemble(ix.n_w, 1, r, np.zeros_like(r))


@functools.cache
def transcribe_structured(
    model: OcpModel, n_intervals: int, substeps: int = 1, compiled: bool = True
) -> TranscribedNlp:
    """Multiple shooting, RK4, with hand-assembled derivatives (see the module docstring)."""
    kind = (
        model.uav_rhs,
        model.target_rhs,
        model.uav_lagrange,
        model.target_lagrange,
        model.target_mayer,
    )
    sf = stage_functions(kind, substeps, compiled)
    n, nx, N = model.n_p, model.n_x, n_intervals
    ix = _Index(n, N)
    w = ca.MX.sym("w", ix.n_w)
    params = ca.MX.sym("P", model.n_theta + nx + 1)
    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", ix.n_g)
    theta = params[: model.n_theta]
    x0 = params[model.n_theta : model.n_theta + nx]
    h = params[-1]
    ths = theta[: model.n_shared]
    th_t = ca.reshape(theta[model.n_shared :], model.n_per_target, n)
    th_rep = ca.horzcat(*[ca.repmat(th_t[:, i], 1, N) for i in range(n)])
    stages = ca.reshape(w[: N * ix.stride], ix.stride, N)
    z_k, p_k, u_k = stages[:N_Z, :], stages[N_Z:nx, :], stages[nx, :]
    x_N = w[N * ix.stride :]
    t_k = h * ca.DM(np.arange(N)).T
    # Target-major replication: column i N + k is target i on interval k.
    p_in = ca.reshape(p_k.T, 1, N * n)
    z_rep, u_rep, t_rep = ca.repmat(z_k, 1, n), ca.repmat(u_k, 1, n), ca.repmat(t_k, 1, n)
    target_args = [p_in, z_rep, u_rep, t_rep, ths, th_rep, h]

    z_end, q_z = sf.uav_value.map(N)(z_k, u_k, ths, h)
    p_end, q_p = sf.target_value.map(N * n)(*target_args)
    e_val = sf.end_value.map(n)(x_N[N_Z:].T, x_N[:N_Z], ths, th_t)
    next_z = ca.horzcat(z_k[:, 1:], x_N[:N_Z])
    next_p = ca.horzcat(p_k[:, 1:], x_N[N_Z:])
    gaps = ca.vertcat(next_z - z_end, next_p - ca.reshape(p_end, N, n).T)  # shooting gaps
    g = ca.vertcat(stages[:nx, 0] - x0, ca.vec(gaps))
    terms = ca.vertcat(ca.sum2(q_z) + ca.sum2(q_p), ca.sum2(e_val))
    f = ca.sum1(terms)

    # The derivatives, from the compiled stage functions.
    z_end_c, q_z_c, jz, gqz = sf.uav.map(N)(z_k, u_k, ths, h)
    p_end_c, q_p_c, jp, gqp = sf.target.map(N * n)(*target_args)
    e_c, ge, _ = sf.end.map(n)(x_N[N_Z:].T, x_N[:N_Z], ths, th_t, 1.0)
    gaps_c = ca.vertcat(next_z - z_end_c, next_p - ca.reshape(p_end_c, N, n).T)
    g_c = ca.vertcat(stages[:nx, 0] - x0, ca.vec(gaps_c))
    f_c = ca.sum1(ca.vertcat(ca.sum2(q_z_c) + ca.sum2(q_p_c), ca.sum2(e_c)))
    ga = _gradient_assembly(ix)
    grad = ca.densify(
        ca.MX(ga.sparsity, ca.mtimes(ga.matrix, ca.vertcat(ca.vec(gqz), ca.vec(gqp), ca.vec(ge))))
    )
    ja = _jacobian_assembly(ix)
    jac_vals = ca.vertcat(ca.DM.ones(nx + N * nx), -ca.vec(jz), -ca.vec(jp))
    jac = ca.MX(ja.sparsity, ca.mtimes(ja.matrix, jac_vals))

    lam = ca.reshape(lam_g[nx:], nx, N)
    lam_p = ca.reshape(lam[N_Z:, :].T, 1, N * n)
    hz = sf.uav_hess.map(N)(z_k, u_k, ths, h, lam_f, lam[:N_Z, :])
    hp = sf.target_hess.map(N * n)(*target_args, lam_f, lam_p)
    _, _, he_s = sf.end.map(n)(x_N[N_Z:].T, x_N[:N_Z], ths, th_t, lam_f)
    ha, keep = _hessian_assembly(ix)
    hess_vals = ca.vertcat(*[ca.vec(blk)[sel.tolist()] for blk, sel in zip((hz, hp, he_s), keep, strict=True)])
    hess = ca.MX(ha.sparsity, ca.mtimes(ha.matrix, hess_vals))

    oracle = {
        "grad_f": ca.Function(
            "nlp_grad_f", [w, params], [f_c, grad], ["x", "p"], ["f", "grad_f_x"]
        ),
        "jac_g": ca.Function("nlp_jac_g", [w, params], [g_c, jac], ["x", "p"], ["g", "jac_g_x"]),
        "hess_lag": ca.Function(
            "nlp_hess_l",
            [w, params, lam_f, lam_g],
            [hess],
            ["x", "p", "lam_f", "lam_g"],
            ["triu_hess_gamma_x_x"],
        ),
    }
    states = ca.horzcat(ca.vertcat(z_k, p_k), x_N)
    extract = ca.Function("extract", [w, params], [states, u_k, terms])
    starts = np.arange(N + 1) * ix.stride
    bounded = np.ones(N + 1, dtype=bool)
    bounded[0] = False
    return TranscribedNlp(
        transcription="ms-structured",
        model=model,
        n_intervals=N,
        nlp={"x": w, "f": f, "g": g, "p": params},
        extract=extract,
        z_index=starts[:, None] + np.arange(N_Z)[None, :],
        z_frac=np.arange(N + 1, dtype=float),
        z_bounded=bounded,
        p_index=starts[:, None] + N_Z + np.arange(n)[None, :],
        p_frac=np.arange(N + 1, dtype=float),
        u_index=starts[:N] + nx,
        stage_sizes=((nx, 1, nx),) + ((nx, 1, 0),) * (N - 1) + ((nx, 0, 0),),
        oracle=oracle,
    )
