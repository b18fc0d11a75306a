"""Multiple shooting with RK4 (a strategy beyond the thesis's four): states (z; p) at every
grid time are variables, each interval is integrated by ``substeps`` RK4 steps, the Lagrange
terms by the same RK4 (augmented state). Variables and constraints are ordered stage by stage
(x_0, u_0, x_1, u_1, ..., x_N), the block-banded structure the solvers exploit."""

from __future__ import annotations

import functools

import casadi as ca

from planners.ocp.integrators import rk4_interval
from planners.ocp.nlp import (
    TRANSCRIPTION_CACHE_SIZE,
    TranscribedNlp,
    VariableLayout,
    nlp_parameters,
)
from planners.ocp.problem import OcpModel


@functools.lru_cache(maxsize=TRANSCRIPTION_CACHE_SIZE)
def transcribe_multiple_shooting(
    model: OcpModel, n_intervals: int, substeps: int = 1
) -> TranscribedNlp:
    step = rk4_interval(model, substeps)
    params, theta, x0, h = nlp_parameters(model)
    lay = VariableLayout()
    nx = model.n_x
    xk = lay.x_var("x_0", model.n_p, 0.0, bounded=False)
    g: list[ca.SX] = [xk - x0]
    q = ca.SX.zeros(len(model.lagrange_names))
    x_nodes, u_nodes = [xk], []
    for k in range(n_intervals):
        uk = lay.u_var(f"u_{k}")
        x_end, qk = step(xk, uk, k * h, theta, h)
        q += qk
        xk = lay.x_var(f"x_{k + 1}", model.n_p, k + 1.0)
        g.append(xk - x_end)  # continuity: the shooting gap
        x_nodes.append(xk)
        u_nodes.append(uk)
    terms = ca.vertcat(q, model.mayer(xk, theta))
    stages = ((nx, 1, nx),) + ((nx, 1, 0),) * (n_intervals - 1) + ((nx, 0, 0),)
    return lay.finish(
        "ms-rk4",
        model,
        n_intervals,
        ca.sum1(terms),
        g,
        params,
        ca.horzcat(*x_nodes),
        ca.horzcat(*u_nodes),
        terms,
        stage_sizes=stages,
    )
