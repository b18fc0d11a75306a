"""Fixed-step Runge-Kutta integration of a model over one control interval.

Used by the multiple-shooting transcription (one step per interval), by the warm-start
rollouts and by the fine re-simulation that scores every transcription alike.
"""

from __future__ import annotations

import functools

import casadi as ca

from planners.ocp.problem import OcpModel


@functools.cache
def rk4_interval(model: OcpModel, substeps: int = 1) -> ca.Function:
    """F(x, u, t0, theta, h) -> (x(t0 + h), q): classic RK4 with ``substeps`` equal steps over
    an interval of length h under a constant control; q are the integrals of the model's
    Lagrange terms over the interval, integrated alongside the state (augmented RK4)."""
    x = ca.SX.sym("x", model.n_x)
    u = ca.SX.sym("u")
    t0 = ca.SX.sym("t0")
    theta = ca.SX.sym("theta", model.n_theta)
    h = ca.SX.sym("h")

    def f(xv: ca.SX, tv: ca.SX) -> tuple[ca.SX, ca.SX]:
        return model.rhs(xv, u, tv, theta), model.lagrange(xv, u, tv, theta)

    step = h / substeps
    q = ca.SX.zeros(len(model.lagrange_names))
    xk = x
    for s in range(substeps):
        tk = t0 + s * step
        k1, l1 = f(xk, tk)
        k2, l2 = f(xk + step / 2 * k1, tk + step / 2)
        k3, l3 = f(xk + step / 2 * k2, tk + step / 2)
        k4, l4 = f(xk + step * k3, tk + step)
        xk = xk + step / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        q = q + step / 6 * (l1 + 2 * l2 + 2 * l3 + l4)
    return ca.Function(
        f"rk4_{substeps}",
        [x, u, t0, theta, h],
        [xk, q],
        ["x", "u", "t0", "theta", "h"],
        ["xf", "q"],
    )
