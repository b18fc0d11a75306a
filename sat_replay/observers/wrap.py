"""Periodic-boundary helpers for the cylindrical / toroidal area of thesis 5.7.1.

When ``Area.wrap`` is true, objects leaving one side of the rectangle reappear on the other and
the sensor sees across the edges. Positions are then points of a torus with periods
``(width_m, height_m)``: differences are taken as the shortest periodic difference, and
positions are mapped back into ``[x_min, x_max) x [y_min, y_max)``.

All functions accept arrays whose last axis has length 2 (x, y), in metres, and broadcast over
the leading axes. With ``area`` None or ``area.wrap`` false they are the plain Euclidean
operations, so callers need not branch. Hot loops build a :class:`Torus` once instead.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from sat_replay.types import Area

_FLOAT_ROWS = 10
"""Up to this many positions :meth:`Torus.wrap` takes them one by one in floats (the same
numbers): cheaper than its five array calls (a Kalman bank of a few tracks, every step)."""


def is_periodic(area: Area | None) -> bool:
    """True when ``area`` has the periodic boundary of 5.7.1."""
    return area is not None and area.wrap


@dataclass(frozen=True, eq=False)
class Torus:
    """The periodic area: lower-left corner ``lower_m`` and periods ``period_m`` (2,), metres."""

    lower_m: np.ndarray
    period_m: np.ndarray
    _lower_xy: tuple[float, float] = field(init=False, repr=False)
    _period_xy: tuple[float, float] = field(init=False, repr=False)
    _short_xy: tuple[float, float] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        # delta_xy and wrap_xy run per detection: the corner and the periods as floats, once.
        object.__setattr__(self, "_lower_xy", (float(self.lower_m[0]), float(self.lower_m[1])))
        object.__setattr__(self, "_period_xy", (float(self.period_m[0]), float(self.period_m[1])))
        # A difference shorter than this is its own shortest periodic one: |d / p| < 0.4
        # keeps floor(d / p + 0.5) at 0 with room for the rounding of d / p.
        object.__setattr__(self, "_short_xy", (0.4 * self._period_xy[0], 0.4 * self._period_xy[1]))

    @classmethod
    def from_area(cls, area: Area) -> Torus:
        period = np.array([area.width_m, area.height_m], dtype=float)
        if not np.all(period > 0.0):
            raise ValueError(
                f"area must have positive width and height to wrap, got {period[0]} x {period[1]} m"
            )
        return cls(np.array([area.x_min_m, area.y_min_m], dtype=float), period)

    @property
    def short_xy(self) -> tuple[float, float]:
        """(x, y) lengths below which a difference is its own :meth:`delta_xy` (0.4 periods)."""
        return self._short_xy

    @property
    def period_xy(self) -> tuple[float, float]:
        """The periods (width, height) in metres, as floats."""
        return self._period_xy

    def delta(self, delta_m: np.ndarray) -> np.ndarray:
        """Shortest periodic representative of a difference, each component in
        [-period/2, period/2)."""
        return delta_m - self.period_m * np.floor(delta_m / self.period_m + 0.5)

    def wrap(self, position_m: np.ndarray) -> np.ndarray:
        """Positions mapped into [x_min, x_max) x [y_min, y_max)."""
        if position_m.ndim == 2 and len(position_m) <= _FLOAT_ROWS:
            wrapped = [self.wrap_xy(x, y) for x, y in position_m.tolist()]
            return np.array(wrapped, dtype=float).reshape(-1, 2)
        offset = np.mod(position_m - self.lower_m, self.period_m)
        # np.mod of a tiny negative number can round to exactly the period: fold that back.
        offset = np.where(offset < self.period_m, offset, 0.0)
        return self.lower_m + offset

    def wraps_to_itself(self, position_m: np.ndarray) -> bool:
        """Whether :meth:`wrap` returns the positions (k, 2) unchanged, to the bit, by a test
        cheaper than the wrap: true when the area's corner is the origin and every position is
        strictly inside (x % p is x for 0 < x < p, and 0 + x is x); false otherwise, also for a
        corner elsewhere, where x0 + (x - x0) may round away from x."""
        if self._lower_xy != (0.0, 0.0):
            return False
        px, py = self._period_xy
        if len(position_m) <= _FLOAT_ROWS:
            return all(0.0 < x < px and 0.0 < y < py for x, y in position_m.tolist())
        return bool(np.all((position_m > 0.0) & (position_m < self.period_m)))

    def delta_xy(self, dx_m: float, dy_m: float) -> tuple[float, float]:
        """:meth:`delta` of one difference, in floats (for per-target hot paths)."""
        sx, sy = self._short_xy
        if -sx < dx_m < sx and -sy < dy_m < sy:  # floor(d / p + 0.5) is 0: d itself
            return dx_m, dy_m
        px, py = self._period_xy
        return dx_m - px * math.floor(dx_m / px + 0.5), dy_m - py * math.floor(dy_m / py + 0.5)

    def wrap_xy(self, x_m: float, y_m: float) -> tuple[float, float]:
        """:meth:`wrap` of one position, in floats."""
        (x0, y0), (px, py) = self._lower_xy, self._period_xy
        ox, oy = (x_m - x0) % px, (y_m - y0) % py  # Python's % is >= 0 for a positive period
        return x0 + (ox if ox < px else 0.0), y0 + (oy if oy < py else 0.0)


def periodic_delta(delta_m: np.ndarray, area: Area | None) -> np.ndarray:
    """Shortest periodic representative of the difference ``delta_m`` (..., 2), in metres.

    Each component is mapped into ``[-period/2, period/2)``; a non-wrapping area returns the
    difference unchanged (as a float array).
    """
    delta = np.asarray(delta_m, dtype=float)
    if area is None or not area.wrap:
        return delta
    return Torus.from_area(area).delta(delta)


def wrap_position(position_m: np.ndarray, area: Area | None) -> np.ndarray:
    """Map positions (..., 2), in metres, into ``[x_min, x_max) x [y_min, y_max)``.

    A non-wrapping area returns the positions unchanged (as a float array).
    """
    position = np.asarray(position_m, dtype=float)
    if area is None or not area.wrap:
        return position
    return Torus.from_area(area).wrap(position)


def periodic_distance_m(a_m: np.ndarray, b_m: np.ndarray, area: Area | None) -> np.ndarray:
    """Distance between points ``a_m`` and ``b_m`` (..., 2), shortest across the edges when the
    area wraps, in metres."""
    diff = periodic_delta(np.asarray(a_m, dtype=float) - np.asarray(b_m, dtype=float), area)
    return np.hypot(diff[..., 0], diff[..., 1])
