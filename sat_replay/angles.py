"""Angles of the local frame: the wrap into (-π, π], and headings against bearings.

Headings are counter-clockwise from the x axis (east), as everywhere in the project; bearings
(Foxglove's ``LocationFix.heading``, autopilot logs) are clockwise from north.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, overload

if TYPE_CHECKING:  # numpy is imported for arrays only: a float needs none of it
    import numpy as np

TAU = 2.0 * math.pi
"""A full turn, rad."""


@overload
def wrap_pi(angle_rad: float) -> float: ...
@overload
def wrap_pi(angle_rad: np.ndarray) -> np.ndarray: ...
def wrap_pi(angle_rad: float | np.ndarray) -> float | np.ndarray:
    """The angle in (-π, π] that equals ``angle_rad`` modulo 2π, exactly (no rounding).

    A float gives a float, an array an array of floats. The result is the IEEE remainder
    ``math.remainder(angle_rad, 2π)`` (exact by definition), but for -π, which becomes π. For an
    array the same exact value comes from ``fmod`` (exact too) and at most one shift by 2π,
    itself exact (Sterbenz: the operands are within a factor 2). ``(a + π) % 2π - π`` would
    round ``a + π`` and could return -π. NaN stays NaN.
    """
    if isinstance(angle_rad, float | int):
        wrapped = math.remainder(angle_rad, TAU)
        return math.pi if wrapped == -math.pi else wrapped
    import numpy as np

    out = np.fmod(np.asarray(angle_rad, dtype=float), TAU)
    out = np.where(out > math.pi, out - TAU, out)
    return np.where(out <= -math.pi, out + TAU, out)


def bearing_from_heading(heading_rad: float) -> float:
    """Bearing (clockwise from north, in [0, 2π)) of a heading (counter-clockwise from east)."""
    bearing = (0.5 * math.pi - heading_rad) % TAU
    return 0.0 if bearing == TAU else bearing  # % can round up to 2π for tiny negatives


@overload
def heading_from_bearing(bearing_rad: float) -> float: ...
@overload
def heading_from_bearing(bearing_rad: np.ndarray) -> np.ndarray: ...
def heading_from_bearing(bearing_rad: float | np.ndarray) -> float | np.ndarray:
    """Heading (counter-clockwise from east, in (-π, π]) of a bearing (clockwise from north);
    floats or arrays, as :func:`wrap_pi`."""
    return wrap_pi(0.5 * math.pi - bearing_rad)
