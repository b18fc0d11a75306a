"""The transcribed NLP shared by every transcription: where the variables sit, their bounds,
how a guess fills them, and how a solution is read back.

Every transcription keeps the same control grid: N equal intervals of length h, the turn rate
constant on each (so every solution can be re-simulated exactly, see :mod:`simulate`). The NLP
parameters are P = (theta, x0, h), so one NLP serves every instance with the same model and N.
All constraints are equalities (lbg = ubg = 0); the path bounds (4.1d) are variable bounds.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from planners.ocp.problem import N_Z, OcpInstance, OcpModel
from planners.ocp.result import Trajectory

TRANSCRIPTION_CACHE_SIZE = 4
"""Transcribed NLPs (and their solvers) kept per transcription, most recent first: a large
SX NLP with its derivatives takes tens of MB, and a receding horizon or a benchmark meets a new
grid size at every case, so an unbounded cache runs out of memory."""


@dataclass(frozen=True, eq=False)
class TranscribedNlp:
    """An NLP in CasADi SX with the index maps to fill and read it.

    ``z_index`` (m, 3) are the positions in w of UAV states at times ``z_frac`` x h (in units
    of intervals); ``z_bounded`` marks which carry the area bounds (all but the initial state,
    which the initial condition fixes). ``p_index``/``p_frac`` likewise for system states (may be
    empty when they are eliminated), ``u_index`` (N,) the turn rates. ``extract(w, P)`` returns
    (X (n_x, N+1) states at the grid times, U (1, N), terms) with terms the objective terms
    in the model's order.
    """

    transcription: str
    model: OcpModel
    n_intervals: int
    nlp: dict[str, Any]
    """The NLP for nlpsol: x, f, g, p (SX or MX expressions)."""
    extract: ca.Function
    z_index: np.ndarray
    z_frac: np.ndarray
    z_bounded: np.ndarray
    p_index: np.ndarray
    p_frac: np.ndarray
    u_index: np.ndarray
    stage_sizes: tuple[tuple[int, int, int], ...] = field(default=())
    """(nx, nu, ng) per stage when w and g are ordered stage by stage (for structure-exploiting
    solvers); empty otherwise."""
    w_scale: np.ndarray | None = None
    """The NLP's variables are the true ones divided by this (None: unscaled)."""
    f_scale: float = 1.0
    """The NLP's objective is the true one divided by this."""
    oracle: dict[str, ca.Function] = field(default_factory=dict)
    """Hand-made derivative functions (``grad_f``, ``jac_g``, ``hess_lag``) given to nlpsol in
    place of the ones it would derive; empty to let CasADi derive them."""

    @property
    def n_w(self) -> int:
        return int(self.nlp["x"].numel())

    @property
    def n_g(self) -> int:
        return int(self.nlp["g"].numel())

    def parameters(self, instance: OcpInstance) -> np.ndarray:
        return np.concatenate([instance.theta, instance.x0, [instance.dt_s]])

    def bounds(self, instance: OcpInstance) -> tuple[np.ndarray, np.ndarray]:
        """lbw, ubw: the area (4.4c-d) on bounded UAV positions and |u| <= u_max (4.4b)."""
        b = instance.bounds
        lbw = np.full(self.n_w, -np.inf)
        ubw = np.full(self.n_w, np.inf)
        rows = self.z_index[self.z_bounded]
        lbw[rows[:, 0]], ubw[rows[:, 0]] = b.x_min_m, b.x_max_m
        lbw[rows[:, 1]], ubw[rows[:, 1]] = b.y_min_m, b.y_max_m
        lbw[self.u_index], ubw[self.u_index] = -b.u_max_rps, b.u_max_rps
        if self.w_scale is not None:
            lbw, ubw = lbw / self.w_scale, ubw / self.w_scale
        return lbw, ubw

    def initial(self, instance: OcpInstance, guess: Trajectory) -> np.ndarray:
        """w0 from a guess trajectory sampled at each variable's time."""
        h = instance.dt_s
        w0 = np.zeros(self.n_w)
        w0[self.z_index] = guess.z_at(self.z_frac * h)
        if self.p_index.size:
            w0[self.p_index] = guess.p_at(self.p_frac * h)
        w0[self.u_index] = guess.u_at((np.arange(self.n_intervals) + 0.5) * h)
        return w0 if self.w_scale is None else w0 / self.w_scale

    def read(self, w: np.ndarray, instance: OcpInstance) -> tuple[Trajectory, dict[str, float]]:
        """The grid trajectory and the transcription's own objective terms."""
        x, u, terms = self.extract(w, self.parameters(instance))
        xs = np.asarray(x).T
        t = np.arange(self.n_intervals + 1) * instance.dt_s
        traj = Trajectory(
            t_s=t,
            z=xs[:, :N_Z],
            p=xs[:, N_Z:],
            u_rps=np.asarray(u).ravel(),
            speed_mps=instance.speed_mps,
        )
        vals = np.asarray(terms).ravel()
        return traj, {k: float(v) for k, v in zip(self.model.term_names, vals, strict=True)}


class VariableLayout:
    """Collects decision variables in order, remembering the kind and time of each block."""

    def __init__(self) -> None:
        self.blocks: list[ca.SX] = []
        self.size = 0
        self.z: list[tuple[int, float, bool]] = []
        self.p: list[tuple[int, float]] = []
        self.u: list[int] = []

    def _add(self, name: str, n: int) -> tuple[ca.SX, int]:
        sym = ca.SX.sym(name, n)
        self.blocks.append(sym)
        start = self.size
        self.size += n
        return sym, start

    def z_var(self, name: str, frac: float, bounded: bool = True) -> ca.SX:
        sym, start = self._add(name, N_Z)
        self.z.append((start, frac, bounded))
        return sym

    def p_var(self, name: str, n_p: int, frac: float) -> ca.SX:
        sym, start = self._add(name, n_p)
        self.p.append((start, frac))
        return sym

    def x_var(self, name: str, n_p: int, frac: float, bounded: bool = True) -> ca.SX:
        """A full state (z; p) block, as multiple shooting uses."""
        sym, start = self._add(name, N_Z + n_p)
        self.z.append((start, frac, bounded))
        self.p.append((start + N_Z, frac))
        return sym

    def u_var(self, name: str) -> ca.SX:
        sym, start = self._add(name, 1)
        self.u.append(start)
        return sym

    def finish(
        self,
        transcription: str,
        model: OcpModel,
        n_intervals: int,
        objective: ca.SX,
        constraints: list[ca.SX],
        params: ca.SX,
        states: ca.SX,
        controls: ca.SX,
        terms: ca.SX,
        stage_sizes: tuple[tuple[int, int, int], ...] = (),
    ) -> TranscribedNlp:
        w = ca.vertcat(*self.blocks)
        g = ca.vertcat(*constraints)
        extract = ca.Function("extract", [w, params], [states, controls, terms])
        z_index = np.array([[s, s + 1, s + 2] for s, _, _ in self.z], dtype=int)
        n_p = model.n_p
        p_index = np.array([list(range(s, s + n_p)) for s, _ in self.p], dtype=int).reshape(-1, n_p)
        return TranscribedNlp(
            transcription=transcription,
            model=model,
            n_intervals=n_intervals,
            nlp={"x": w, "f": objective, "g": g, "p": params},
            extract=extract,
            z_index=z_index,
            z_frac=np.array([f for _, f, _ in self.z]),
            z_bounded=np.array([b for _, _, b in self.z], dtype=bool),
            p_index=p_index,
            p_frac=np.array([f for _, f in self.p]),
            u_index=np.array(self.u, dtype=int),
            stage_sizes=stage_sizes,
        )


def nlp_parameters(model: OcpModel) -> tuple[ca.SX, ca.SX, ca.SX, ca.SX]:
    """P = (theta, x0, h) as one symbol, and its three parts."""
    params = ca.SX.sym("P", model.n_theta + model.n_x + 1)
    theta = params[: model.n_theta]
    x0 = params[model.n_theta : model.n_theta + model.n_x]
    h = params[-1]
    return params, theta, x0, h


def actuator_rhs(model: OcpModel, z: ca.SX, u: ca.SX, theta: ca.SX) -> ca.SX:
    """f2(z, u) (4.1c): the UAV rows of the model's right-hand side, which do not depend on p."""
    return model.rhs(ca.vertcat(z, ca.SX.zeros(model.n_p)), u, 0.0, theta)[:N_Z]


def system_rhs(model: OcpModel, p: ca.SX, z: ca.SX, u: ca.SX, t: ca.SX, theta: ca.SX) -> ca.SX:
    """f1(p, z, u, t) (4.1b): the system-state rows of the model's right-hand side."""
    return model.rhs(ca.vertcat(z, p), u, t, theta)[N_Z:]
