"""Multiple shooting with RK4, compiled stage derivatives and scaling: the ``fast`` strategies.

The NLP is that of :mod:`planners.ocp.shooting` (states (z; p) at every grid time, one RK4 step
per 2 s interval, variables and constraints stage by stage), with three changes that make it
cheap to solve:

1. *Stage derivatives, compiled.* One interval's RK4 step, its Jacobian and the Hessian of its
   Lagrangian are written once in SX (for a given number of targets, independent of the number
   of intervals), compiled to C (:mod:`planners.ocp.compiled`, cached on disk) and mapped over
   the intervals. SX keeps their sparsity, which is the cascade's structure: the UAV rows
   (4.4a) do not depend on the system states and target i's row (4.5a) only on the UAV and on
   p_i, so no p_i-p_j entries exist. Because stage k's variables (x_k, u_k) are contiguous in w
   and no two stages share one, the NLP's gradient and Hessian are the stages' values laid end
   to end and its constraint Jacobian is one fixed permutation of them: nlpsol is handed these
   (``grad_f``, ``jac_g``, ``hess_lag``) instead of differentiating the whole NLP graph.
2. *Scaling.* Positions and system states are divided by their typical sizes (100 m, the
   model's ``p_scale``), the objective by ``objective_scale``, the shooting gaps like the
   states they close.
3. The strategies built on it (:mod:`planners.ocp.solve`) start from a visiting-order rollout
   or the previous solution, and tune IPOPT.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from planners.ocp.compiled import compile_functions
from planners.ocp.integrators import rk4_interval
from planners.ocp.nlp import TRANSCRIPTION_CACHE_SIZE, TranscribedNlp
from planners.ocp.problem import N_Z, OcpModel

XY_SCALE_M = 100.0
"""Typical size of a position coordinate, for scaling."""


def state_scale(model: OcpModel) -> np.ndarray:
    """Scale of each state component: (100 m, 100 m, 1 rad, p_scale, ...)."""
    return np.concatenate([[XY_SCALE_M, XY_SCALE_M, 1.0], np.full(model.n_p, model.p_scale)])


@dataclass(frozen=True)
class StageFunctions:
    """For v = (x_s, u), the scaled stage variables, and x = x_s * scale:

    - ``value(v, t0, theta, h) -> (x_end / scale, q / f_scale)``
    - ``jac(v, t0, theta, h) -> (nonzeros of d(x_end/scale)/dv, d(sum q / f_scale)/dv)``
    - ``hess(v, t0, theta, h, sigma, lam) -> upper-triangle nonzeros of the Hessian in v of
      sigma sum q / f_scale - lam' x_end / scale``
    - ``end(x_s, theta, sigma) -> (E / f_scale, d sum/dx_s, triu Hessian nonzeros of sigma sum)``

    with the sparsity patterns ``jac_sparsity`` (n_x, n_x + 1), ``hess_sparsity``
    (n_x + 1, n_x + 1), ``end_sparsity`` (n_x, n_x).
    """

    value: ca.Function
    jac: ca.Function
    hess: ca.Function
    end: ca.Function
    jac_sparsity: ca.Sparsity
    hess_sparsity: ca.Sparsity
    end_sparsity: ca.Sparsity


@functools.cache
def stage_functions(model: OcpModel, substeps: int, compiled: bool) -> StageFunctions:
    """Build (and compile) the scaled stage functions of ``model``, see :class:`StageFunctions`."""
    nx = model.n_x
    scale = state_scale(model)
    f_scale = model.objective_scale
    step = rk4_interval(model, substeps)
    v = ca.SX.sym("v", nx + 1)
    t0 = ca.SX.sym("t0")
    h = ca.SX.sym("h")
    theta = ca.SX.sym("theta", model.n_theta)
    sigma = ca.SX.sym("sigma")
    lam = ca.SX.sym("lam", nx)
    x = v[:nx] * scale
    x_end, q = step(x, v[nx], t0, theta, h)
    x_end_s = x_end / scale
    q_s = q / f_scale
    jac = ca.jacobian(x_end_s, v)
    hess, _ = ca.hessian(sigma * ca.sum1(q_s) - ca.dot(lam, x_end_s), v)
    hess = ca.triu(hess)
    xs_end = ca.SX.sym("x_end", nx)
    e = model.mayer(xs_end * scale, theta) / f_scale
    e_hess, e_grad = ca.hessian(sigma * ca.sum1(e), xs_end)
    e_hess = ca.triu(e_hess)
    tag = f"{model.kind}_{model.n_p}_{substeps}"
    value = ca.Function(f"ocp_value_{tag}", [v, t0, theta, h], [x_end_s, q_s])
    funcs = [
        value,
        ca.Function(
            f"ocp_jac_{tag}",
            [v, t0, theta, h],
            [_nz(jac), ca.densify(ca.jacobian(ca.sum1(q_s), v))],
        ),
        ca.Function(f"ocp_hess_{tag}", [v, t0, theta, h, sigma, lam], [_nz(hess)]),
        ca.Function(
            f"ocp_end_{tag}",
            [xs_end, theta, sigma],
            [ca.densify(e), ca.densify(e_grad), _nz(e_hess)],
        ),
    ]
    if compiled:
        # An external function is differentiable when its library holds jac_<name>; nlpsol
        # differentiates f and g once at set-up even when handed their derivatives.
        extra = [value.jacobian(), funcs[3].jacobian()]
        funcs = compile_functions(f"ocp_stages_{tag}", [*funcs, *extra])[: len(funcs)]
    value_f, jac_f, hess_f, end_f = funcs
    return StageFunctions(
        value=value_f,
        jac=jac_f,
        hess=hess_f,
        end=end_f,
        jac_sparsity=jac.sparsity(),
        hess_sparsity=hess.sparsity(),
        end_sparsity=e_hess.sparsity(),
    )


def stage_stepper(
    model: OcpModel,
) -> Callable[[np.ndarray, float, float, np.ndarray, float], np.ndarray]:
    """x(t0 + h) from x(t0) under a constant turn rate u: one compiled RK4 step, as a plain
    function of numpy values for rollouts, which call it once per interval. It goes through
    CasADi's buffer interface, which skips converting the numpy arguments: that conversion
    costs far more than the step itself."""
    value = stage_functions(model, 1, True).value
    scale = state_scale(model)
    v = np.zeros(model.n_x + 1)
    t_arg = np.zeros(1)
    theta_arg = np.zeros(model.n_theta)
    h_arg = np.zeros(1)
    x_out = np.zeros(model.n_x)
    q_out = np.zeros(len(model.lagrange_names))
    buf, trigger = value.buffer()
    binder: Any = buf  # the stubs ask for a byte size that the Python wrapper supplies itself
    for i, arr in enumerate((v, t_arg, theta_arg, h_arg)):
        binder.set_arg(i, arr.data)
    binder.set_res(0, x_out.data)
    binder.set_res(1, q_out.data)

    def step(x: np.ndarray, u: float, t0: float, theta: np.ndarray, h: float) -> np.ndarray:
        v[: model.n_x] = x / scale
        v[model.n_x] = u
        t_arg[0], h_arg[0] = t0, h
        theta_arg[:] = theta
        trigger()
        return x_out * scale

    # The buffer writes into these arrays' memory: all of them live as long as the stepper
    # (q_out, which step() never reads, would otherwise be freed and written after).
    step.keepalive = (buf, trigger, v, t_arg, theta_arg, h_arg, x_out, q_out)  # type: ignore[attr-defined]
    return step


def _nz(m: ca.SX) -> ca.SX:
    """The structural nonzeros of ``m`` as a column (column-major order)."""
    return m.nz[:] if m.nnz() else ca.SX.zeros(0, 1)


def _triplets(sp: ca.Sparsity) -> tuple[np.ndarray, np.ndarray]:
    return np.asarray(sp.get_triplet()[0], dtype=int), np.asarray(sp.get_triplet()[1], dtype=int)


def _gather(
    n_rows: int, n_cols: int, rows: np.ndarray, cols: np.ndarray
) -> tuple[ca.Sparsity, list[int]]:
    """The sparsity of triplets (rows, cols), all distinct, and the order that sorts values
    given in triplet order into its nonzeros."""
    sp, mapping = ca.Sparsity.triplet(n_rows, n_cols, rows.tolist(), cols.tolist(), True)
    if sp.nnz() != rows.shape[0]:
        raise ValueError("structured transcription: two stage entries share an NLP entry")
    return sp, np.argsort(np.asarray(mapping)).tolist()


@functools.lru_cache(maxsize=TRANSCRIPTION_CACHE_SIZE)
def transcribe_structured(
    model: OcpModel, n_intervals: int, substeps: int = 1, compiled: bool = True
) -> TranscribedNlp:
    """Multiple shooting, RK4, compiled stage derivatives, scaled (see the module docstring)."""
    sf = stage_functions(model, substeps, compiled)
    nx, N = model.n_x, n_intervals
    stride = nx + 1
    n_w, n_g = N * stride + nx, nx * (N + 1)
    scale = state_scale(model)
    w = ca.MX.sym("w", n_w)
    params = ca.MX.sym("P", model.n_theta + nx + 1)
    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", n_g)
    theta = params[: model.n_theta]
    x0_s = params[model.n_theta : model.n_theta + nx] / scale
    h = params[-1]
    stages = ca.reshape(w[: N * stride], stride, N)  # column k = (x_k, u_k), scaled
    x_N = w[N * stride :]
    t_k = h * ca.DM(np.arange(N)).T
    x_end, q = sf.value.map(N)(stages, t_k, theta, h)
    x_next = ca.horzcat(stages[:nx, 1:], x_N)
    g = ca.vertcat(stages[:nx, 0] - x0_s, ca.vec(x_next - x_end))  # initial state, gaps
    e_val, e_grad, _ = sf.end(x_N, theta, 1.0)
    terms = ca.vertcat(ca.sum2(q), e_val) * model.objective_scale
    f = ca.sum1(ca.vertcat(ca.sum2(q), e_val))

    jac_nz, grad_q = sf.jac.map(N)(stages, t_k, theta, h)
    grad = ca.vertcat(ca.vec(grad_q), e_grad)  # stage blocks are w's own order
    j_rows, j_cols = _triplets(sf.jac_sparsity)
    k = np.repeat(np.arange(N), j_rows.shape[0])
    rows = np.concatenate([np.arange(n_g), nx + k * nx + np.tile(j_rows, N)])
    init_cols = np.arange(nx)
    next_cols = (np.arange(N * nx) // nx + 1) * stride + np.arange(N * nx) % nx
    cols = np.concatenate([init_cols, next_cols, k * stride + np.tile(j_cols, N)])
    jac_sp, jac_order = _gather(n_g, n_w, rows, cols)
    jac_vals = ca.vertcat(ca.DM.ones(n_g), -ca.vec(jac_nz))
    jac = ca.MX(jac_sp, jac_vals[jac_order])

    lam = ca.reshape(lam_g[nx:], nx, N)  # multipliers of the gaps x_{k+1} - x_end
    hess_nz = sf.hess.map(N)(stages, t_k, theta, h, lam_f, lam)
    _, _, e_hess = sf.end(x_N, theta, lam_f)
    h_rows, h_cols = _triplets(sf.hess_sparsity)
    e_rows, e_cols = _triplets(sf.end_sparsity)
    kh = np.repeat(np.arange(N), h_rows.shape[0])
    rows = np.concatenate([kh * stride + np.tile(h_rows, N), N * stride + e_rows])
    cols = np.concatenate([kh * stride + np.tile(h_cols, N), N * stride + e_cols])
    hess_sp, hess_order = _gather(n_w, n_w, rows, cols)
    hess = ca.MX(hess_sp, ca.vertcat(ca.vec(hess_nz), e_hess)[hess_order])

    oracle = {
        "grad_f": ca.Function("nlp_grad_f", [w, params], [f, grad], ["x", "p"], ["f", "grad_f_x"]),
        "jac_g": ca.Function("nlp_jac_g", [w, params], [g, jac], ["x", "p"], ["g", "jac_g_x"]),
        "hess_lag": ca.Function(
            "nlp_hess_l",
            [w, params, lam_f, lam_g],
            [hess],
            ["x", "p", "lam_f", "lam_g"],
            ["triu_hess_gamma_x_x"],
        ),
    }
    states = ca.horzcat(stages[:nx, :], x_N) * ca.DM(scale)
    extract = ca.Function("extract", [w, params], [states, stages[nx, :], terms])
    starts = np.arange(N + 1) * stride
    w_scale = np.ones(n_w)
    w_scale[(starts[:, None] + np.arange(nx)).ravel()] = np.tile(scale, N + 1)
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
        p_index=starts[:, None] + N_Z + np.arange(model.n_p)[None, :],
        p_frac=np.arange(N + 1, dtype=float),
        u_index=starts[:N] + nx,
        stage_sizes=((nx, 1, nx),) + ((nx, 1, 0),) * (N - 1) + ((nx, 0, 0),),
        oracle=oracle,
        w_scale=w_scale,
        f_scale=model.objective_scale,
    )
