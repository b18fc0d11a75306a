"""Direct collocation transcriptions of 4.3: ``collocation`` (both parts of the cascade by
collocation, 4.3.1) and ``combined`` (UAV by collocation, system states by Euler single shooting
merged into the objective, 4.3.2).

Gauss-Legendre points (the thesis's choice), degree 4 for the UAV and 2 for the icebergs; one
polynomial per control interval, the turn rate constant on the interval.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import casadi as ca
import numpy as np

from planners.ocp.nlp import (
    TRANSCRIPTION_CACHE_SIZE,
    TranscribedNlp,
    VariableLayout,
    actuator_rhs,
    nlp_parameters,
    system_rhs,
)
from planners.ocp.problem import OcpModel


@dataclass(frozen=True)
class CollocationCoefficients:
    """For points tau_0 = 0 < tau_1..tau_d on [0, 1] and their Lagrange basis l_j:
    ``C[j, r]`` = l_j'(tau_r), ``D[j]`` = l_j(1) (continuity), ``B[j]`` = integral of l_j."""

    tau: np.ndarray
    C: np.ndarray
    D: np.ndarray
    B: np.ndarray

    def basis_at(self, s: np.ndarray) -> np.ndarray:
        """(d+1, len(s)): l_j(s) for each basis polynomial j."""
        return np.array([_basis(self.tau, j)(s) for j in range(len(self.tau))])


def _basis(tau: np.ndarray, j: int) -> np.poly1d:
    poly = np.poly1d([1.0])
    for r, tr in enumerate(tau):
        if r != j:
            poly *= np.poly1d([1.0, -tr]) / (tau[j] - tr)
    return poly


@functools.cache
def coefficients(degree: int, scheme: str = "legendre") -> CollocationCoefficients:
    tau = np.array([0.0, *ca.collocation_points(degree, scheme)])
    d = len(tau)
    C = np.zeros((d, d))
    D = np.zeros(d)
    B = np.zeros(d)
    for j in range(d):
        lj = _basis(tau, j)
        D[j] = lj(1.0)
        C[j] = np.polyder(lj)(tau)
        B[j] = np.polyint(lj)(1.0)
    return CollocationCoefficients(tau=tau, C=C, D=D, B=B)


def _combination(weights: np.ndarray, values: list[ca.SX]) -> ca.SX:
    """sum_r weights[r] values[r]: a polynomial's value or slope from its values at the nodes."""
    total = weights[0] * values[0]
    for w, v in zip(weights[1:], values[1:], strict=True):
        total = total + w * v
    return total


def _uav_collocation(
    lay: VariableLayout,
    model: OcpModel,
    k: int,
    zk: ca.SX,
    uk: ca.SX,
    h: ca.SX,
    theta: ca.SX,
    cz: CollocationCoefficients,
    g: list[ca.SX],
) -> tuple[list[ca.SX], ca.SX]:
    """The UAV polynomial on interval k: its collocation variables and equations; returns the
    values at tau_0..tau_d and the end value."""
    zs = [zk] + [lay.z_var(f"Z_{k}_{j}", k + cz.tau[j]) for j in range(1, len(cz.tau))]
    for j in range(1, len(cz.tau)):
        slope = _combination(cz.C[:, j], zs)
        g.append(h * actuator_rhs(model, zs[j], uk, theta) - slope)  # collocation of (4.4a)
    z_end = _combination(cz.D, zs)
    return zs, z_end


@functools.lru_cache(maxsize=TRANSCRIPTION_CACHE_SIZE)
def transcribe_collocation(
    model: OcpModel, n_intervals: int, degree_z: int = 4, degree_p: int = 2
) -> TranscribedNlp:
    """Pure collocation (4.2): UAV and system states both collocated; the Lagrange terms by
    the system polynomial's Gauss quadrature (the thesis writes a rectangle sum in (4.2a); the
    quadrature is the collocation method's own, exact to degree 2 d_p - 1)."""
    cz, cp = coefficients(degree_z), coefficients(degree_p)
    lz_at_p = cz.basis_at(cp.tau)  # UAV basis at the system collocation points
    params, theta, x0, h = nlp_parameters(model)
    lay = VariableLayout()
    g: list[ca.SX] = []
    n_terms = len(model.lagrange_names)
    q = ca.SX.zeros(n_terms)
    zk = lay.z_var("z_0", 0.0, bounded=False)
    pk = lay.p_var("p_0", model.n_p, 0.0)
    g.append(ca.vertcat(zk, pk) - x0)
    z_nodes, p_nodes, u_nodes = [zk], [pk], []
    for k in range(n_intervals):
        uk = lay.u_var(f"u_{k}")
        zs, z_end = _uav_collocation(lay, model, k, zk, uk, h, theta, cz, g)
        ps = [pk] + [
            lay.p_var(f"P_{k}_{j}", model.n_p, k + cp.tau[j]) for j in range(1, len(cp.tau))
        ]
        for m in range(len(cp.tau)):
            z_m = _combination(lz_at_p[:, m], zs)
            t_m = (k + cp.tau[m]) * h
            if m > 0:
                slope = _combination(cp.C[:, m], ps)
                g.append(h * system_rhs(model, ps[m], z_m, uk, t_m, theta) - slope)  # (4.5a)
            if cp.B[m] != 0.0:
                q += cp.B[m] * h * model.lagrange(ca.vertcat(z_m, ps[m]), uk, t_m, theta)
        p_end = _combination(cp.D, ps)
        zk = lay.z_var(f"z_{k + 1}", k + 1.0)
        pk = lay.p_var(f"p_{k + 1}", model.n_p, k + 1.0)
        g.append(zk - z_end)
        g.append(pk - p_end)
        z_nodes.append(zk)
        p_nodes.append(pk)
        u_nodes.append(uk)
    mayer = model.mayer(ca.vertcat(zk, pk), theta)
    terms = ca.vertcat(q, mayer)
    states = ca.vertcat(ca.horzcat(*z_nodes), ca.horzcat(*p_nodes))
    return lay.finish(
        "collocation",
        model,
        n_intervals,
        ca.sum1(terms),
        g,
        params,
        states,
        ca.horzcat(*u_nodes),
        terms,
    )


@functools.lru_cache(maxsize=TRANSCRIPTION_CACHE_SIZE)
def transcribe_combined(model: OcpModel, n_intervals: int, degree_z: int = 4) -> TranscribedNlp:
    """The combined approach (4.3): the UAV by collocation (4.3b-c), the system states by
    forward Euler single shooting, p_{k+1} = p_k + h f1(p_k, z_k, u_k, t_k), and the Lagrange
    terms by the matching rectangle rule, so the states p are expressions of the UAV variables
    inside one scalar objective c(z, u; p0) (4.3a)."""
    cz = coefficients(degree_z)
    params, theta, x0, h = nlp_parameters(model)
    lay = VariableLayout()
    g: list[ca.SX] = []
    q = ca.SX.zeros(len(model.lagrange_names))
    zk = lay.z_var("z_0", 0.0, bounded=False)
    g.append(zk - x0[:3])
    pk = x0[3:]
    z_nodes, p_nodes, u_nodes = [zk], [pk], []
    for k in range(n_intervals):
        uk = lay.u_var(f"u_{k}")
        _, z_end = _uav_collocation(lay, model, k, zk, uk, h, theta, cz, g)
        tk = k * h
        q += h * model.lagrange(ca.vertcat(zk, pk), uk, tk, theta)  # rectangle rule
        pk = pk + h * system_rhs(model, pk, zk, uk, tk, theta)  # Euler single shooting
        zk_next = lay.z_var(f"z_{k + 1}", k + 1.0)
        g.append(zk_next - z_end)
        zk = zk_next
        z_nodes.append(zk)
        p_nodes.append(pk)
        u_nodes.append(uk)
    terms = ca.vertcat(q, model.mayer(ca.vertcat(zk, pk), theta))
    states = ca.vertcat(ca.horzcat(*z_nodes), ca.horzcat(*p_nodes))
    return lay.finish(
        "combined",
        model,
        n_intervals,
        ca.sum1(terms),
        g,
        params,
        states,
        ca.horzcat(*u_nodes),
        terms,
    )
