"""What a solve returns: a trajectory you sample, the objective and its terms, and statistics."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from planners.ocp.dubins_model import dubins_arc


@dataclass(frozen=True, eq=False)
class Trajectory:
    """States at the grid times and the piecewise-constant turn rate between them.

    ``t_s`` (N+1,) s from the solve time; ``z`` (N+1, 3) = (x m, y m, psi rad); ``p`` (N+1, n_p)
    the system states; ``u_rps`` (N,) the turn rate held on [t_k, t_{k+1}).
    """

    t_s: np.ndarray
    z: np.ndarray
    p: np.ndarray
    u_rps: np.ndarray
    speed_mps: float

    def __post_init__(self) -> None:
        n = self.u_rps.shape[0]
        if self.t_s.shape != (n + 1,) or self.z.shape != (n + 1, 3) or self.p.shape[0] != n + 1:
            raise ValueError(
                f"trajectory with {n} intervals needs {n + 1} times and states, got "
                f"{self.t_s.shape}, {self.z.shape}, {self.p.shape}"
            )

    @property
    def horizon_s(self) -> float:
        return float(self.t_s[-1] - self.t_s[0])

    def interval_of(self, t_s: np.ndarray) -> np.ndarray:
        """Index k of the interval [t_k, t_{k+1}) holding each time (clipped to the grid)."""
        k = np.searchsorted(self.t_s, np.asarray(t_s, dtype=float), side="right") - 1
        return np.clip(k, 0, self.u_rps.shape[0] - 1)

    def u_at(self, t_s: np.ndarray) -> np.ndarray:
        return self.u_rps[self.interval_of(t_s)]

    def z_at(self, t_s: np.ndarray) -> np.ndarray:
        """(k, 3): the exact Dubins arc (4.4a) from the grid state before each time."""
        times = np.atleast_1d(np.asarray(t_s, dtype=float))
        ks = self.interval_of(times)
        return dubins_arc(self.z[ks], self.u_rps[ks], self.speed_mps, times - self.t_s[ks])

    def p_at(self, t_s: np.ndarray) -> np.ndarray:
        """(k, n_p): the system states interpolated linearly between grid times."""
        times = np.atleast_1d(np.asarray(t_s, dtype=float))
        return np.column_stack(
            [np.interp(times, self.t_s, self.p[:, i]) for i in range(self.p.shape[1])]
        )


@dataclass(frozen=True)
class SolveStats:
    """What the NLP solver reported; ``status`` uses :class:`sat_replay.types.SolverStats`'s
    words (optimal, feasible, time_limit, infeasible, failed). Times in seconds of wall clock:
    ``wall_s`` is the whole solve call (warm start, solver, extraction), ``solver_s`` the NLP
    solver alone, ``build_s`` the one-off transcription and compilation (0 when cached)."""

    status: str
    success: bool
    iterations: int
    wall_s: float
    solver_s: float
    build_s: float
    guess_s: float
    solver: str
    message: str = ""
    cpu_s: float = 0.0
    """Process CPU time of the solve call (on a shared machine wall time can be far larger)."""
    variables: int = 0
    """Number of NLP decision variables."""
    timings: dict[str, float] = field(default_factory=dict)
    """Solver-reported ``t_proc_<fn>``/``t_wall_<fn>`` seconds and ``n_call_<fn>`` counts of
    the NLP functions (nlp_f, nlp_g, nlp_grad_f, nlp_jac_g, nlp_hess_l)."""


@dataclass(frozen=True, eq=False)
class OcpSolution:
    """A solved OCP: sample it, read its objective terms, and warm-start the next solve from it.

    ``terms`` are the transcription's own values of the objective terms (e.g. J1, J2, J3 of
    (4.7)); ``objective`` their sum.
    """

    strategy: str
    trajectory: Trajectory
    objective: float
    terms: dict[str, float]
    stats: SolveStats
    n_intervals: int
    substeps: int = 1
    model_key: tuple[object, ...] = ()
    primal: np.ndarray | None = field(default=None, repr=False)
    """The NLP's variables at the solution (in its own, possibly scaled, coordinates)."""
    multipliers: tuple[np.ndarray, np.ndarray] | None = field(default=None, repr=False)

    @property
    def t_s(self) -> np.ndarray:
        return self.trajectory.t_s

    @property
    def z(self) -> np.ndarray:
        return self.trajectory.z

    @property
    def p(self) -> np.ndarray:
        return self.trajectory.p

    @property
    def u_rps(self) -> np.ndarray:
        return self.trajectory.u_rps

    def sample(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(z (k, 3), p (k, n_p), u (k,)) at the times ``t_s``."""
        tr = self.trajectory
        return tr.z_at(t_s), tr.p_at(t_s), tr.u_at(t_s)

    def path_xy(self, dt_s: float) -> np.ndarray:
        """(k, 2) positions every ``dt_s`` seconds over the horizon, end included."""
        tr = self.trajectory
        times = np.arange(tr.t_s[0], tr.t_s[-1] + 1e-9, dt_s)
        if times[-1] < tr.t_s[-1] - 1e-9:
            times = np.append(times, tr.t_s[-1])
        return tr.z_at(times)[:, :2]
