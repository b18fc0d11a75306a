"""Re-simulate a control sequence finely and score it: the common yardstick for every
transcription ("equal objective" in 4.5 is judged on these numbers, never on a transcription's
own quadrature)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planners.ocp.integrators import rk4_interval
from planners.ocp.problem import OcpInstance
from planners.ocp.result import Trajectory


@dataclass(frozen=True)
class Evaluation:
    """The objective terms of a control sequence integrated with a fine step, and the states."""

    terms: dict[str, float]
    trajectory: Trajectory

    @property
    def objective(self) -> float:
        return float(sum(self.terms.values()))


def simulate(instance: OcpInstance, u_rps: np.ndarray, substeps: int = 16) -> Evaluation:
    """Integrate the model from the instance's initial state under the piecewise-constant turn
    rate ``u_rps`` (one value per interval of the instance's grid) with ``substeps`` RK4 steps
    per interval, and evaluate every objective term (4.1a)."""
    model = instance.model
    u = np.asarray(u_rps, dtype=float).reshape(-1)
    n = u.shape[0]
    h = instance.horizon_s / n
    step = rk4_interval(model, substeps)
    xs = np.empty((n + 1, model.n_x))
    xs[0] = instance.x0
    q = np.zeros(len(model.lagrange_names))
    for k in range(n):
        xf, qk = step(xs[k], u[k], k * h, instance.theta, h)
        xs[k + 1] = np.asarray(xf).ravel()
        q += np.asarray(qk).ravel()
    mayer = np.atleast_1d(np.asarray(model.mayer(xs[-1], instance.theta)).ravel())
    values = np.concatenate([q, mayer])
    terms = {name: float(v) for name, v in zip(model.term_names, values, strict=True)}
    traj = Trajectory(
        t_s=np.arange(n + 1) * h, z=xs[:, :3], p=xs[:, 3:], u_rps=u, speed_mps=instance.speed_mps
    )
    return Evaluation(terms=terms, trajectory=traj)
