"""The search nodes of the ``sat`` 2 planner: blocks of the search belief, one swath wide.

The area is tiled by ceil(X / 2R) x ceil(Y / 2R) equal blocks (R the FOV radius), so a block
is at most one sensor swath wide and tall: a UAV flying through a block's centre along either
axis sees all of it, and a route through adjacent block centres sweeps a continuous swath.
Each block is ``cells_per_block`` x ``cells_per_block`` cells of the belief
(:mod:`planners.sat.belief`); its prize is the expected number of unlocated objects in it, the
objects a pass through its centre would find. These replace the thesis's cell nodes (one per
map cell of side R, (5.24a)), which a route must visit one by one although the sensor sees two
cells across.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planners.sat.belief import BeliefGrid
from sat_replay.types import Area


@dataclass(frozen=True, eq=False)
class Blocks:
    """``nx`` x ``ny`` blocks of ``per`` x ``per`` belief cells; ``centres_m`` (nx ny, 2)."""

    nx: int
    ny: int
    per: int
    centres_m: np.ndarray

    @classmethod
    def for_area(cls, area: Area, fov_radius_m: float, per: int) -> Blocks:
        swath = 2.0 * fov_radius_m
        nx = max(1, math.ceil(area.width_m / swath - 1e-9))
        ny = max(1, math.ceil(area.height_m / swath - 1e-9))
        bx, by = area.width_m / nx, area.height_m / ny
        ix, iy = np.meshgrid(np.arange(nx), np.arange(ny))
        centres = np.column_stack(
            [area.x_min_m + (ix.ravel() + 0.5) * bx, area.y_min_m + (iy.ravel() + 0.5) * by]
        )
        return cls(nx, ny, per, centres)

    @property
    def n(self) -> int:
        return self.nx * self.ny

    def belief_grid(self, area: Area, speed_mps: float, classes: int) -> BeliefGrid:
        return BeliefGrid.for_area(area, self.nx * self.per, self.ny * self.per, speed_mps, classes)

    def prizes(self, cell_mass: np.ndarray) -> np.ndarray:
        """(n,) the belief's mass in each block (``cell_mass`` row-major over the cells)."""
        m = np.asarray(cell_mass, dtype=float).reshape(self.ny, self.per, self.nx, self.per)
        return m.sum(axis=(1, 3)).ravel()
