"""Every transcription solves the same problem (rockit-style): a small tracking case solved by
all strategies must reach the same first objective term J1 of (4.7) within the 5 m^2 of 4.5,
judged by re-simulating each returned control finely; each returned UAV path must obey the
turn-rate and area bounds and agree with scipy's integration of its own controls. The
structured transcription's hand-assembled derivatives must equal CasADi's automatic ones."""

from __future__ import annotations

import math
from functools import cache

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from planners.ocp.cases import seeded_case
from planners.ocp.collocation import transcribe_combined
from planners.ocp.guess import order_guess
from planners.ocp.problem import OcpInstance
from planners.ocp.result import OcpSolution
from planners.ocp.simulate import simulate
from planners.ocp.solve import STRATEGIES, solve
from planners.ocp.structured import transcribe_structured

J1_TOLERANCE_M2 = 5.0  # 4.5: solutions within 5 m^2 count as equal
SLOW = {"bfgs", "bfgs-loose", "combined", "ms-rk4-fatrop", "collocation-mumps77"}
STRATEGY_PARAMS = [
    pytest.param(s, id=s, marks=pytest.mark.slow) if s in SLOW else pytest.param(s, id=s)
    for s in STRATEGIES
]


@cache
def small_case() -> OcpInstance:
    """3 icebergs, a 60 s horizon (30 intervals of 2 s)."""
    return seeded_case(3, 0, horizon_s=60.0).instance


@cache
def solved(strategy: str) -> OcpSolution:
    inst = small_case()
    return solve(inst, strategy, guess=order_guess(inst))  # the same start for all


@cache
def reference_j1() -> float:
    return simulate(small_case(), solved("ms-rk4").u_rps).terms["J1"]


@pytest.mark.parametrize("strategy", STRATEGY_PARAMS)
def test_strategy_reaches_the_common_objective(strategy: str) -> None:
    inst = small_case()
    sol = solved(strategy)
    assert sol.stats.status == "optimal", sol.stats.message
    j1 = simulate(inst, sol.u_rps).terms["J1"]
    assert abs(j1 - reference_j1()) < J1_TOLERANCE_M2
    # The transcription's own J1 is its quadrature of the same integral: first-order Euler
    # for the combined family (4.3.2), within 2 %; RK4 or collocation, within 0.05 m^2.
    euler = STRATEGIES[strategy].transcribe is transcribe_combined
    assert sol.terms["J1"] == pytest.approx(j1, abs=0.02 * j1 if euler else 0.05)


@pytest.mark.parametrize("strategy", STRATEGY_PARAMS)
def test_path_obeys_bounds_and_its_own_controls(strategy: str) -> None:
    inst = small_case()
    sol = solved(strategy)
    b = inst.bounds
    assert np.all(np.abs(sol.u_rps) <= b.u_max_rps + 1e-7)  # (4.4b)
    assert np.all(b.contains(sol.z[1:, :2], tol_m=1e-4))  # (4.4c-d) at every sample
    speed = inst.speed_mps
    z = sol.z[0].copy()
    np.testing.assert_allclose(z, inst.z0, atol=1e-6)
    for k, u in enumerate(sol.u_rps):  # integrate the returned controls independently
        z = solve_ivp(
            lambda _t, s, u=u: [speed * math.cos(s[2]), speed * math.sin(s[2]), u],
            (0.0, inst.dt_s),
            z,
            rtol=1e-10,
            atol=1e-8,
        ).y[:, -1]
        np.testing.assert_allclose(sol.z[k + 1], z, atol=0.05)


def test_uncertainty_states_match_an_ode_solver() -> None:
    """The multiple-shooting states p (RK4, 2 s) against scipy on the full model."""
    inst = small_case()
    sol = solved("fast")
    model = inst.model
    h = inst.dt_s

    def rhs(t: float, x: np.ndarray) -> np.ndarray:
        k = min(int(t / h), inst.n_intervals - 1)
        return np.asarray(model.rhs(x, sol.u_rps[k], t, inst.theta)).ravel()

    x = inst.x0
    for k in range(inst.n_intervals):
        x = solve_ivp(rhs, (k * h, (k + 1) * h), x, rtol=1e-9, atol=1e-7).y[:, -1]
        np.testing.assert_allclose(sol.p[k + 1], x[3:], rtol=1e-4)


def test_structured_derivatives_equal_automatic_ones() -> None:
    """The hand-assembled gradient, Jacobian and Hessian of the ``fast`` NLP against CasADi's
    derivatives of the same NLP (uncompiled stage functions, so CasADi can differentiate)."""
    inst = small_case()
    tn = transcribe_structured(inst.model, inst.n_intervals, compiled=False)
    auto = ca.nlpsol("auto", "ipopt", tn.nlp, {"ipopt.print_level": 0, "print_time": False})
    rng = np.random.default_rng(1)
    w = tn.initial(inst, order_guess(inst)) + 0.1 * rng.standard_normal(tn.n_w)
    p = tn.parameters(inst)
    lam_g = rng.standard_normal(tn.n_g)
    f_a, g_a = auto.get_function("nlp_grad_f")(w, p)
    f_h, g_h = tn.oracle["grad_f"](w, p)
    assert float(f_a) == pytest.approx(float(f_h), rel=1e-12)
    np.testing.assert_allclose(np.asarray(g_h), np.asarray(g_a), atol=1e-12)
    _, j_a = auto.get_function("nlp_jac_g")(w, p)
    _, j_h = tn.oracle["jac_g"](w, p)
    np.testing.assert_allclose(np.asarray(ca.densify(j_h)), np.asarray(ca.densify(j_a)), atol=1e-12)
    h_a = auto.get_function("nlp_hess_l")(w, p, 0.7, lam_g)
    h_h = tn.oracle["hess_lag"](w, p, 0.7, lam_g)
    assert h_h.sparsity().is_triu()
    np.testing.assert_allclose(np.asarray(ca.densify(h_h)), np.asarray(ca.densify(h_a)), atol=1e-10)


def test_fast_and_plain_multiple_shooting_are_one_nlp() -> None:
    """Compiled, scaled and hand-differentiated, ``fast`` solves the very NLP of ms-rk4 (to its
    looser tolerance: the turn rate weighs only mu2 = 1e-6, so it is the least determined)."""
    a, b = solved("fast"), solved("ms-rk4")
    assert a.objective == pytest.approx(b.objective, rel=1e-6)
    np.testing.assert_allclose(a.z, b.z, atol=0.5)
    np.testing.assert_allclose(a.u_rps, b.u_rps, atol=5e-3)
