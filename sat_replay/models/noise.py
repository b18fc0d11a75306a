"""Gaussian noise drawn in blocks: one generator call per ``block`` steps instead of one per
step, which is most of a small step's cost. Draws are taken in the same order as one call per
step would take them, so results do not depend on the block size; a change of the number of
rows (a target added) starts a new block."""

from __future__ import annotations

import numpy as np


class BlockNoise:
    def __init__(self, factor: np.ndarray, block: int = 512) -> None:
        self.factor = np.asarray(factor, dtype=float)  # x = z @ factor.T, z ~ N(0, I)
        self.block = block
        self._buf = np.empty((0, 0, self.factor.shape[0]))
        self._i = 0

    def draw(self, rng: np.random.Generator, rows: int) -> np.ndarray:
        """(rows, dim) noise for one step."""
        if self._i >= self._buf.shape[0] or self._buf.shape[1] != rows:
            z = rng.standard_normal((self.block, rows, self.factor.shape[0]))
            self._buf = np.einsum("bij,kj->bik", z, self.factor)
            self._i = 0
        out = self._buf[self._i]
        self._i += 1
        return out
