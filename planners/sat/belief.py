"""Where the objects not located yet may be: the search belief of the ``sat`` 2 planner.

The thesis's probability map (5.6)-(5.7) clears a cell only when the UAV passes within about
60 m of its centre (its decay rate exp(-k0 d^2) with k0 = 5e-4 m^-2 is e^-5 at 100 m), while
the sensor (5.2)-(5.3) sees everything within the FOV radius, 200 m: a pass along a row of
cells clears that row in the map and the rows either side in the world. Planned on the map, the
UAV sweeps the area in lanes one cell apart instead of two. This belief follows the sensor
instead; it is the planner's own and is not recorded.

State: the expected number of unlocated objects in each cell of a grid tiling the area
(``cells_per_block`` per search block, :mod:`planners.sat.blocks`), split over a square of
velocity classes v_c (uniform bins over +-``speed_mps``; Table 5.1: +-3 m/s), so that a cleared
region refills the way moving objects refill it. Between two replans, in steps of at most
``step_s``:

    b_c(x, t + dt) = b_c(x - v_c dt, t)           (advection, periodic on a wrapping area)
    b_c(x) <- b_c(x) (1 - seen(x))                (the sensor: detection is certain in the FOV)

where seen(x) is the share of cell x inside the FOV of the UAVs' positions in that step (a
linear ramp over one cell width around the FOV radius). Unlocated objects are the unknown ones
(never detected, uniform prior) and the *lost* tracks (a track whose probability of lying in
the FOV at its estimate has fallen below the planner's ``lost_probability``): a lost track
adds its Gaussian N(estimate, P) (position and velocity, (5.4)) to the belief once, when it is
first found lost. After each step the belief is scaled to the number of unlocated objects
(perfect detection and independent objects make this the Bayes posterior of each). A track
found again takes its object out of the count.

Where the UAVs flew since the last replan is taken from this planner's own previous plan (the
path it handed the autopilot), up to the time now; when the UAV is now more than one FOV radius
from where that plan put it (it did not fly the plan: an open-loop replay of another planner's
flight), the straight line from its previous position is used instead.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from sat_replay.types import Area, TrackEstimate


@dataclass(frozen=True, eq=False)
class BeliefGrid:
    """The cells: ``nx`` x ``ny`` over the area, sides ``dx_m`` x ``dy_m``, centres (n, 2) in
    row-major order (index iy * nx + ix), and the velocity classes ``velocities`` (k, 2)."""

    area: Area
    nx: int
    ny: int
    dx_m: float
    dy_m: float
    centres_m: np.ndarray
    velocities: np.ndarray

    @classmethod
    def for_area(cls, area: Area, nx: int, ny: int, speed_mps: float, classes: int) -> BeliefGrid:
        dx, dy = area.width_m / nx, area.height_m / ny
        ix, iy = np.meshgrid(np.arange(nx), np.arange(ny))
        centres = np.column_stack(
            [area.x_min_m + (ix.ravel() + 0.5) * dx, area.y_min_m + (iy.ravel() + 0.5) * dy]
        )
        edges = np.linspace(-speed_mps, speed_mps, classes + 1)
        mids = 0.5 * (edges[1:] + edges[:-1])
        vx, vy = np.meshgrid(mids, mids)
        return cls(area, nx, ny, dx, dy, centres, np.column_stack([vx.ravel(), vy.ravel()]))

    @property
    def n(self) -> int:
        return self.nx * self.ny

    def delta(self, points_m: np.ndarray) -> np.ndarray:
        """(p, n, 2) offsets from the points (p, 2) to every cell centre, periodic on a
        wrapping area."""
        d = self.centres_m[None, :, :] - np.asarray(points_m, dtype=float).reshape(-1, 2)[:, None]
        if self.area.wrap:
            period = np.array([self.area.width_m, self.area.height_m])
            d -= period * np.floor(d / period + 0.5)
        return d


@dataclass
class SearchBelief:
    """The belief of the module docstring; :meth:`advance` moves it to a replan time."""

    grid: BeliefGrid
    fov_radius_m: float
    step_s: float = 10.0
    density: np.ndarray = field(init=False)  # (k, n): expected objects per class and cell
    t_s: float = 0.0
    lost: set[int] = field(default_factory=set)

    def __post_init__(self) -> None:
        self.density = np.zeros((self.grid.velocities.shape[0], self.grid.n))

    def reset(self, t_s: float, n_unknown: int) -> None:
        """The uniform prior of ``n_unknown`` objects over cells and velocity classes."""
        k, n = self.density.shape
        self.density = np.full((k, n), n_unknown / (k * n))
        self.t_s = t_s
        self.lost = set()

    @property
    def cell_mass(self) -> np.ndarray:
        """(n,) expected unlocated objects per cell."""
        return self.density.sum(axis=0)

    # --- the pieces of one step ---------------------------------------------------------------
    def seen(self, uav_xy_m: np.ndarray) -> np.ndarray:
        """(n,) share of each cell inside the FOV of any of the positions (p, 2)."""
        pts = np.asarray(uav_xy_m, dtype=float).reshape(-1, 2)
        if pts.shape[0] == 0:
            return np.zeros(self.grid.n)
        d = self.grid.delta(pts)
        r = np.sqrt(np.einsum("pni,pni->pn", d, d)).min(axis=0)
        width = math.hypot(self.grid.dx_m, self.grid.dy_m) / 2.0
        return np.clip((self.fov_radius_m + width / 2.0 - r) / width, 0.0, 1.0)

    def advect(self, dt_s: float) -> None:
        """Move each velocity class by v dt (bilinear, periodic or filled from outside)."""
        g = self.grid
        out = np.empty_like(self.density)
        for c, (vx, vy) in enumerate(g.velocities):
            field_ = self.density[c].reshape(g.ny, g.nx)
            out[c] = _shift(field_, vx * dt_s / g.dx_m, vy * dt_s / g.dy_m, g.area.wrap).ravel()
        self.density = out

    def clear(self, uav_xy_m: np.ndarray) -> None:
        self.density *= 1.0 - self.seen(uav_xy_m)[None, :]

    def normalise(self, n_unlocated: float) -> None:
        total = float(self.density.sum())
        if n_unlocated <= 0.0:
            self.density[:] = 0.0
        elif total > 1e-12:
            self.density *= n_unlocated / total
        else:  # everything cleared yet objects unaccounted for: back to the prior
            self.density[:] = n_unlocated / self.density.size

    def add_track(self, track: TrackEstimate) -> None:
        """A lost track's Gaussian over cells and velocity classes, mass 1 ((5.4) mean and P)."""
        g = self.grid
        P = track.covariance_matrix
        pos = _gaussian(g.delta(track.position)[0], P[:2, :2])
        vel = _gaussian(g.velocities - track.velocity[None, :], P[2:, 2:])
        if pos.sum() <= 0.0 or vel.sum() <= 0.0:
            return
        self.density += np.outer(vel / vel.sum(), pos / pos.sum())

    def advance(
        self, t_s: float, flown: list[tuple[float, np.ndarray]], n_unlocated: float
    ) -> None:
        """From ``self.t_s`` to ``t_s`` along ``flown`` ((time, UAV positions (u, 2)) in time
        order), in steps of at most ``step_s``; then scaled to ``n_unlocated``."""
        t = self.t_s
        if t_s <= t + 1e-9:  # no time has passed (the first replan): what the UAVs see now
            now = [p for tt, p in flown if abs(tt - t_s) <= 1e-6]
            if now:
                self.clear(np.concatenate(now))
        while t < t_s - 1e-9:
            t_next = min(t_s, t + self.step_s)
            self.advect(t_next - t)
            window = [p for tt, p in flown if t - 1e-9 <= tt <= t_next + 1e-9]
            if window:
                self.clear(np.concatenate(window))
            t = t_next
        self.t_s = t_s
        self.normalise(n_unlocated)


def _shift(field_: np.ndarray, sx: float, sy: float, wrap: bool) -> np.ndarray:
    """``field_`` (ny, nx) moved by (sx, sy) cells, bilinear; outside a non-wrapping area the
    cells moving in take the field's mean (objects entering from beyond the edge)."""
    out = field_
    for axis, s in ((1, sx), (0, sy)):
        k = math.floor(s)
        f = s - k
        a = _roll(out, k, axis, wrap, field_.mean())
        b = _roll(out, k + 1, axis, wrap, field_.mean())
        out = (1.0 - f) * a + f * b
    return out


def _roll(a: np.ndarray, k: int, axis: int, wrap: bool, fill: float) -> np.ndarray:
    if wrap or k == 0:
        return np.roll(a, k, axis=axis)
    out = np.full_like(a, fill)
    n = a.shape[axis]
    if abs(k) >= n:
        return out
    src = [slice(None)] * 2
    dst = [slice(None)] * 2
    if k > 0:
        src[axis], dst[axis] = slice(0, n - k), slice(k, n)
    else:
        src[axis], dst[axis] = slice(-k, n), slice(0, n + k)
    out[tuple(dst)] = a[tuple(src)]
    return out


def _gaussian(delta: np.ndarray, cov: np.ndarray) -> np.ndarray:
    """Unnormalised N(0, cov) at the offsets ``delta`` (m, 2); a singular cov is widened."""
    c = np.asarray(cov, dtype=float) + 1e-6 * np.eye(2)
    try:
        inv = np.linalg.inv(c)
    except np.linalg.LinAlgError:
        return np.zeros(delta.shape[0])
    q = np.einsum("mi,ij,mj->m", delta, inv, delta)
    return np.exp(-0.5 * q)
