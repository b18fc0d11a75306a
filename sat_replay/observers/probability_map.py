"""The probability map of thesis 5.4: where unknown objects most likely are.

The area is divided into square cells of side ``cell_size_m`` (5.7 uses the FOV radius):
ceil(width / cell) x ceil(height / cell) cells, cell (ix, iy) having its lower-left corner at
(x_min + ix cell, y_min + iy cell) and index iy * nx + ix, the row-major order of
:class:`~sat_replay.types.ProbabilityGrid`. When the area is not a whole number of cells wide
the last column (row) overhangs the area's edge.

Each cell holds p_i, the probability of finding at least one unknown object in it:

    p_0 = 1 - ((n_cell - 1) / n_cell) ** n_unknown                                     (5.6)
    dp_i/dt = -exp(-k0 d_i^2) p_i + q g_i                                              (5.7)
    g_i = p_0 - p_i                     if p_avg,i < p_i
          p_0 + p_avg,i - 2 p_i         otherwise

Choices where the thesis leaves room:

* d_i is the distance from the UAV to cell i's centre, shortest across the edges when the area
  wraps (5.7.1). With several UAVs each contributes its own decay term: the decay rate is
  sum_u exp(-k0 d_{u,i}^2).
* p_avg,i is the mean over the 4-neighbours (left, right, below, above). On a wrapping area the
  neighbours wrap around; on a non-wrapping one a border cell averages the neighbours it has (a
  lone cell uses itself).
* Integration (:meth:`ProbabilityMap.step`) is exponential Euler: over a step the neighbour
  mean, the branch of g_i and the UAV positions are frozen, which makes (5.7) the linear
  equation dp_i/dt = -a_i p_i + q b_i (a_i = decay + q or + 2q, b_i = p_0 or p_0 + p_avg,i),
  solved exactly. Each new p_i is then a convex combination of the old p_i and q b_i / a_i,
  both in (0, 1), so 0 < p < 1 holds for every step length and the scheme is unconditionally
  stable; it is first-order accurate in the coupling (the decay is exact).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sat_replay.observers.wrap import Torus
from sat_replay.types import Area, ProbabilityGrid

# Thesis 5.6.6: (5.30) and (5.31).
K0_PER_M2 = 5e-4
Q_RATE_PER_S = 0.01


def default_probability(n_cell: int, n_unknown: int) -> float:
    """p_0 = 1 - ((n_cell - 1)/n_cell)^n_unknown (5.6): the probability of at least one of the
    ``n_unknown`` objects, each uniform over the ``n_cell`` cells, being in a given cell."""
    if n_cell < 1:
        raise ValueError(f"n_cell must be at least 1, got {n_cell}")
    if n_unknown < 0:
        raise ValueError(f"n_unknown must be non-negative, got {n_unknown}")
    return 1.0 - ((n_cell - 1) / n_cell) ** n_unknown


@dataclass(frozen=True, eq=False)
class GridGeometry:
    """The cells of a probability map: centres and 4-neighbours, in the order of ``values``.

    ``neighbours[i]`` holds 4 cell indices and ``neighbour_weights[i]`` their weights in the
    mean p_avg,i (1/4 each, or 1/count on a non-wrapping border, 0 for a missing neighbour).
    ``torus`` is the periodic area when ``area.wrap``, else None.
    """

    area: Area
    cell_size_m: float
    nx: int
    ny: int
    centres_m: np.ndarray
    neighbours: np.ndarray
    neighbour_weights: np.ndarray
    torus: Torus | None

    @property
    def n_cell(self) -> int:
        return self.nx * self.ny

    @classmethod
    def for_area(cls, area: Area, cell_size_m: float) -> GridGeometry:
        """The grid of square cells of side ``cell_size_m`` (metres) over ``area``."""
        if not (math.isfinite(cell_size_m) and cell_size_m > 0.0):
            raise ValueError(f"cell_size_m must be a positive number of metres, got {cell_size_m}")
        if not (area.width_m > 0.0 and area.height_m > 0.0):
            raise ValueError(
                f"area must have positive size, got {area.width_m} x {area.height_m} m"
            )
        nx = _cell_count(area.width_m, cell_size_m)
        ny = _cell_count(area.height_m, cell_size_m)
        ix_grid, iy_grid = np.meshgrid(np.arange(nx), np.arange(ny))
        ix, iy = ix_grid.ravel(), iy_grid.ravel()
        centres = np.column_stack(
            [area.x_min_m + (ix + 0.5) * cell_size_m, area.y_min_m + (iy + 0.5) * cell_size_m]
        )
        neighbours, weights = _four_neighbours(ix, iy, nx, ny, wrap=area.wrap)
        torus = Torus.from_area(area) if area.wrap else None
        return cls(area, float(cell_size_m), nx, ny, centres, neighbours, weights, torus)


def _cell_count(length_m: float, cell_size_m: float) -> int:
    # ceil(length / cell), forgiving the rounding of e.g. 1000 / (1000 / 3).
    return max(1, math.ceil(length_m / cell_size_m - 1e-9))


def _four_neighbours(
    ix: np.ndarray, iy: np.ndarray, nx: int, ny: int, *, wrap: bool
) -> tuple[np.ndarray, np.ndarray]:
    offsets = ((-1, 0), (1, 0), (0, -1), (0, 1))
    cells = np.arange(nx * ny)
    neighbours = np.empty((nx * ny, 4), dtype=np.int64)
    present = np.empty((nx * ny, 4), dtype=bool)
    for k, (dx, dy) in enumerate(offsets):
        jx, jy = ix + dx, iy + dy
        if wrap:
            jx, jy = jx % nx, jy % ny
        inside = (jx >= 0) & (jx < nx) & (jy >= 0) & (jy < ny)
        neighbours[:, k] = np.where(inside, jy * nx + jx, cells)
        present[:, k] = inside
    count = present.sum(axis=1)
    weights = np.where(present, 1.0 / np.maximum(count, 1)[:, None], 0.0)
    lone = count == 0  # a 1x1 grid on a non-wrapping area: p_avg,i = p_i
    weights[lone, 0] = 1.0
    return neighbours, weights


@dataclass(frozen=True)
class Detectability:
    """The sensor's probability of detection P_D(d) = p_detect (1 - edge_falloff min(d^2 /
    r_fov^2, 1)) at distance d, which thins the map's detection rate (module notes)."""

    p_detect: float = 1.0
    edge_falloff: float = 0.0
    fov_radius_m: float = 1.0

    @property
    def perfect(self) -> bool:
        return self.p_detect == 1.0 and self.edge_falloff == 0.0

    def at(self, d2_m2: np.ndarray) -> np.ndarray:
        ratio = np.minimum(d2_m2 / self.fov_radius_m**2, 1.0)
        return self.p_detect * (1.0 - self.edge_falloff * ratio)


PERFECT = Detectability()


def detection_rates(
    uav_positions_m: np.ndarray,
    geometry: GridGeometry,
    k0_per_m2: float = K0_PER_M2,
    detectability: Detectability = PERFECT,
) -> np.ndarray:
    """(n_cell,) decay rates sum_u P_D(d_{u,i}) exp(-k0 d_{u,i}^2) of (5.7), per second, for
    UAV positions (k, 2) in metres (k may be 0); d is periodic when the area wraps; P_D is 1
    for the thesis's sensor."""
    uavs = np.asarray(uav_positions_m, dtype=float).reshape(-1, 2)
    if len(uavs) == 0:
        return np.zeros(geometry.n_cell)
    delta = geometry.centres_m[None, :, :] - uavs[:, None, :]
    if geometry.torus is not None:
        delta = geometry.torus.delta(delta)  # the distance across the edges (5.7.1)
    d2 = np.einsum("uij,uij->ui", delta, delta)  # d_i^2, (k, n_cell)
    if detectability.perfect:
        return np.exp(-k0_per_m2 * d2).sum(axis=0)
    return (detectability.at(d2) * np.exp(-k0_per_m2 * d2)).sum(axis=0)  # thinned (5.7)


def neighbour_average(p: np.ndarray, geometry: GridGeometry) -> np.ndarray:
    """p_avg,i of (5.7): the mean of cell i's 4-neighbours (see the module notes)."""
    return np.einsum("ij,ij->i", p[geometry.neighbours], geometry.neighbour_weights)


def coupling(p: np.ndarray, p_avg: np.ndarray, p0: float) -> np.ndarray:
    """g_i of (5.7), both branches as printed."""
    return np.where(p_avg < p, p0 - p, p0 + p_avg - 2.0 * p)


def probability_map_rhs(
    p: np.ndarray,
    uav_positions_m: np.ndarray,
    geometry: GridGeometry,
    p0: float,
    k0_per_m2: float = K0_PER_M2,
    q: float = Q_RATE_PER_S,
) -> np.ndarray:
    """dp/dt of (5.7), per second, for cell probabilities ``p`` (n_cell,) and UAV positions
    (k, 2) in metres. Pure, for ODE solvers, e.g.
    ``solve_ivp(lambda t, p: probability_map_rhs(p, uav_at(t), geometry, p0), ...)``."""
    p = np.asarray(p, dtype=float)
    rates = detection_rates(uav_positions_m, geometry, k0_per_m2)
    return -rates * p + q * coupling(p, neighbour_average(p, geometry), p0)  # (5.7)


def exponential_euler_step(
    p: np.ndarray,
    dt_s: float,
    uav_positions_m: np.ndarray,
    geometry: GridGeometry,
    p0: float,
    k0_per_m2: float = K0_PER_M2,
    q: float = Q_RATE_PER_S,
    detectability: Detectability = PERFECT,
) -> np.ndarray:
    """One step of (5.7) with the neighbour mean and the branch of g_i frozen (module notes)."""
    p = np.asarray(p, dtype=float)
    p_avg = neighbour_average(p, geometry)
    first_branch = p_avg < p
    # (5.7) as dp_i/dt = -a_i p_i + q b_i over the step
    rates = detection_rates(uav_positions_m, geometry, k0_per_m2, detectability)
    a = rates + np.where(first_branch, q, 2.0 * q)
    b = np.where(first_branch, p0, p0 + p_avg)
    relax = -np.expm1(-a * dt_s)  # 1 - exp(-a dt), in [0, 1)
    return p + (q * b / a - p) * relax


class ProbabilityMap:
    """The probability map of 5.4 over ``area``, with cells of side ``cell_size_m`` (metres).

    Args:
        area: the search area; ``area.wrap`` makes distances and neighbours periodic.
        cell_size_m: side of the square cells (the thesis uses the FOV radius).
        n_objects: number of objects in the area, all unknown at the start: p_i(0) = p_0 (5.6).
        k0_per_m2: k0 of (5.7), per square metre (5.30).
        q: q of (5.7), per second (5.31).
        p_detect, edge_falloff: the sensor's probability of detection at the FOV centre and
            its fall-off at the edge (:class:`Detectability`; 1 and 0 for the thesis's sensor).
    """

    def __init__(
        self,
        area: Area,
        cell_size_m: float,
        n_objects: int,
        k0_per_m2: float = K0_PER_M2,
        q: float = Q_RATE_PER_S,
        p_detect: float = 1.0,
        edge_falloff: float = 0.0,
    ) -> None:
        if not (k0_per_m2 > 0.0 and q > 0.0):
            raise ValueError(f"k0_per_m2 and q must be positive, got {k0_per_m2} and {q}")
        self._geometry = GridGeometry.for_area(area, cell_size_m)
        self._k0 = float(k0_per_m2)
        self._q = float(q)
        self._detectability = Detectability(p_detect, edge_falloff, float(cell_size_m))
        self._n_unknown = _check_count("n_objects", n_objects)
        self._p0 = default_probability(self._geometry.n_cell, self._n_unknown)
        self._p = np.full(self._geometry.n_cell, self._p0)  # (5.7) p_i(0) = p_0

    @property
    def geometry(self) -> GridGeometry:
        return self._geometry

    @property
    def nx(self) -> int:
        return self._geometry.nx

    @property
    def ny(self) -> int:
        return self._geometry.ny

    @property
    def p0(self) -> float:
        """The current default probability p_0 (5.6)."""
        return self._p0

    @property
    def values(self) -> np.ndarray:
        """(nx * ny,) cell probabilities, cell (ix, iy) at iy * nx + ix (a copy)."""
        return self._p.copy()

    @property
    def cell_centres(self) -> np.ndarray:
        """(nx * ny, 2) cell centres in metres, in the order of :attr:`values` (a copy)."""
        return self._geometry.centres_m.copy()

    def step(self, dt_s: float, uav_positions_m: np.ndarray, n_unknown: int) -> None:
        """Integrate (5.7) over ``dt_s`` seconds with the UAVs at ``uav_positions_m`` (k, 2),
        metres, and ``n_unknown`` objects not yet found (sets p_0 by (5.6))."""
        if not (math.isfinite(dt_s) and dt_s > 0.0):
            raise ValueError(f"dt_s must be a positive number of seconds, got {dt_s!r}")
        uavs = np.asarray(uav_positions_m, dtype=float)
        if uavs.ndim != 2 or uavs.shape[1] != 2:
            raise ValueError(f"uav_positions_m must have shape (k, 2), got {uavs.shape}")
        if n_unknown != self._n_unknown:
            self._n_unknown = _check_count("n_unknown", n_unknown)
            self._p0 = default_probability(self._geometry.n_cell, self._n_unknown)
        self._p = exponential_euler_step(
            self._p, dt_s, uavs, self._geometry, self._p0, self._k0, self._q, self._detectability
        )

    def rhs(self, uav_positions_m: np.ndarray) -> np.ndarray:
        """dp/dt of (5.7) at the current values, per second."""
        return probability_map_rhs(
            self._p, uav_positions_m, self._geometry, self._p0, self._k0, self._q
        )

    def grid(self, t_s: float) -> ProbabilityGrid:
        """The map as a :class:`ProbabilityGrid` stamped ``t_s``."""
        g = self._geometry
        return ProbabilityGrid(
            t_s=float(t_s),
            origin_x_m=g.area.x_min_m,
            origin_y_m=g.area.y_min_m,
            cell_size_m=g.cell_size_m,
            nx=g.nx,
            ny=g.ny,
            values=tuple(self._p.tolist()),
        )


def _check_count(name: str, value: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 0:
        raise ValueError(f"{name} must be a non-negative integer, got {value!r}")
    return int(value)


__all__ = [
    "K0_PER_M2",
    "Q_RATE_PER_S",
    "Detectability",
    "GridGeometry",
    "ProbabilityMap",
    "coupling",
    "default_probability",
    "detection_rates",
    "exponential_euler_step",
    "neighbour_average",
    "probability_map_rhs",
]
