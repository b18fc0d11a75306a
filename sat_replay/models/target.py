"""Near-constant-velocity targets (1.1)/(5.1), discretised as the thesis does.

The true state xi = (x, y, vx, vy) moves as xi_{k+1} = A xi_k + w_k with A = [[I, dt I], [0, I]]
(5.4a) and w_k ~ N(0, dt * Q) (5.4b, Q_k = dt Q as in (5.11), docs/thesis-notes.md), Q being the
continuous process noise of (5.1).
"""

from __future__ import annotations

import numpy as np

from sat_replay.types import Area, TargetTruth


def transition_matrix(dt_s: float) -> np.ndarray:
    """A of (5.4a)."""
    a = np.eye(4)
    a[0, 2] = a[1, 3] = dt_s
    return a


_AHEAD_VALUES = 1 << 16
"""At most this many target-steps are simulated ahead at once."""


class NcvTargets:
    """A set of true targets, stepped together.

    ``states`` is (m, 4); ``ids`` the unique target identities (5.3's assumption). Noise draws
    come from the generator given to :meth:`step`, which the simulator keeps apart from every
    other random stream.

    The truth does not depend on the flight, so it is simulated ``block`` steps ahead in a few
    array operations (the recursion (5.4) summed with cumulative sums) and :meth:`step` hands
    out the next row; the generator is called once per block, as a :class:`BlockNoise` would.
    Adding a target starts a new block.
    """

    def __init__(
        self, ids: list[int], states: np.ndarray, q_continuous: np.ndarray, block: int = 512
    ) -> None:
        self.ids = list(ids)
        self.states = np.array(states, dtype=float).reshape(len(ids), 4)
        self.q_continuous = np.asarray(q_continuous, dtype=float)
        self.block = block
        self._factors: dict[float, np.ndarray] = {}
        self._ahead = np.empty((0, len(self.ids), 4))
        self._next = 0
        self._ahead_key: tuple[float, int] | None = None
        self._ahead_area: Area | None = None

    def _factor(self, dt_s: float) -> np.ndarray:
        factor = self._factors.get(dt_s)
        if factor is None:
            qk = dt_s * self.q_continuous  # (5.4b): Q_k = dt Q
            # A symmetric square root, not Cholesky: Table 3.2's Q is singular (no position noise).
            w, v = np.linalg.eigh(qk)
            factor = self._factors[dt_s] = v * np.sqrt(np.clip(w, 0.0, None))
        return factor

    def step(self, dt_s: float, rng: np.random.Generator, area: Area | None) -> None:
        """xi_{k+1} = A xi_k + w_k (5.4), positions wrapped when the area is periodic."""
        key = (dt_s, len(self.ids))
        if self._next >= len(self._ahead) or key != self._ahead_key or area is not self._ahead_area:
            self._ahead = self._simulate_ahead(dt_s, rng, area)
            self._ahead_key, self._ahead_area = key, area
            self._next = 0
        self.states = self._ahead[self._next]
        self._next += 1

    def _simulate_ahead(
        self, dt_s: float, rng: np.random.Generator, area: Area | None
    ) -> np.ndarray:
        """The next ``block`` states (block, m, 4) from ``states``: v_k = v_0 + sum of the
        velocity noise, p_k = p_0 + dt sum_{j<k} v_j + sum of the position noise (5.4)."""
        m = len(self.ids)
        if m == 0:
            return np.empty((self.block, 0, 4))
        steps = max(1, min(self.block, _AHEAD_VALUES // m))  # bounded memory for huge m
        z = rng.standard_normal((steps, m, 4))
        w = np.einsum("bij,kj->bik", z, self._factor(dt_s))  # w_k ~ N(0, dt Q)
        s0 = self.states
        out = np.empty((steps, m, 4))
        np.cumsum(w[:, :, 2:], axis=0, out=out[:, :, 2:])
        out[:, :, 2:] += s0[:, 2:]
        v_before = np.concatenate([s0[None, :, 2:], out[:-1, :, 2:]])  # v_{k-1}, k = 1..block
        np.cumsum(dt_s * v_before + w[:, :, :2], axis=0, out=out[:, :, :2])
        out[:, :, :2] += s0[:, :2]
        if area is not None and area.wrap:
            lo = np.array([area.x_min_m, area.y_min_m])
            size = np.array([area.width_m, area.height_m])
            pos = out[:, :, :2]
            pos -= lo
            np.mod(pos, size, out=pos)
            pos += lo
        return out

    def add(self, target_id: int, state: np.ndarray) -> None:
        self.ids = [*self.ids, target_id]  # a new list: earlier truth snapshots keep theirs
        self.states = np.vstack([self.states, np.asarray(state, dtype=float).reshape(1, 4)])
        self._ahead_key = None  # the next step simulates a new block from here

    def truth(self) -> tuple[TargetTruth, ...]:
        return truth_of(self.ids, self.states)


def truth_of(ids: list[int], states: np.ndarray) -> tuple[TargetTruth, ...]:
    """Domain truth records of targets ``ids`` with (m, 4) ``states``."""
    return tuple(
        TargetTruth(tid, s[0], s[1], s[2], s[3])
        for tid, s in zip(ids, states.tolist(), strict=True)
    )
