"""Near-constant-velocity targets (1.1)/(5.1), discretised as the thesis does.

The true state xi = (x, y, vx, vy) moves as xi_{k+1} = A xi_k + w_k with
A = [[I, dt I], [0, I]] (5.4a) and w_k ~ N(0, dt * Q) (5.4b, Q_k = dt Q as in (5.11) and ERRATA),
Q being the continuous process noise of (5.1).
"""

from __future__ import annotations

import numpy as np

from sat_replay.models.noise import BlockNoise
from sat_replay.types import Area, TargetTruth


def transition_matrix(dt_s: float) -> np.ndarray:
    """A of (5.4a)."""
    a = np.eye(4)
    a[0, 2] = a[1, 3] = dt_s
    return a


class NcvTargets:
    """A set of true targets, stepped together.

    ``states`` is (m, 4); ``ids`` the unique target identities (5.3's assumption). Noise draws
    come from the generator given to :meth:`step`, which the simulator keeps apart from every
    other random stream.
    """

    def __init__(self, ids: list[int], states: np.ndarray, q_continuous: np.ndarray) -> None:
        self.ids = list(ids)
        self.states = np.array(states, dtype=float).reshape(len(ids), 4)
        self.q_continuous = np.asarray(q_continuous, dtype=float)
        self._noise: dict[float, BlockNoise] = {}

    def _noise_for(self, dt_s: float) -> BlockNoise:
        noise = self._noise.get(dt_s)
        if noise is None:
            qk = dt_s * self.q_continuous  # (5.4b): Q_k = dt Q
            # A symmetric square root, not Cholesky: Table 3.2's Q is singular (no position noise).
            w, v = np.linalg.eigh(qk)
            noise = self._noise[dt_s] = BlockNoise(v * np.sqrt(np.clip(w, 0.0, None)))
        return noise

    def step(self, dt_s: float, rng: np.random.Generator, area: Area | None) -> None:
        """xi_{k+1} = A xi_k + w_k (5.4), then wrap positions when the area is periodic."""
        s = self.states
        pos = s[:, :2]
        pos += dt_s * s[:, 2:]
        if len(self.ids):
            s += self._noise_for(dt_s).draw(rng, len(self.ids))
        if area is not None and area.wrap:
            lo = (area.x_min_m, area.y_min_m)
            size = (area.width_m, area.height_m)
            pos -= lo
            np.mod(pos, size, out=pos)
            pos += lo

    def add(self, target_id: int, state: np.ndarray) -> None:
        self.ids.append(target_id)
        self.states = np.vstack([self.states, np.asarray(state, dtype=float).reshape(1, 4)])

    def truth(self) -> tuple[TargetTruth, ...]:
        return tuple(
            TargetTruth(tid, float(s[0]), float(s[1]), float(s[2]), float(s[3]))
            for tid, s in zip(self.ids, self.states.tolist(), strict=True)
        )
