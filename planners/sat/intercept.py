"""The intercept of a moving node by the UAV flying straight at constant speed (5.27).

The printed (5.27) is garbled (docs/thesis-notes.md); derived here. The UAV is at p_k at time t_k
and flies a straight line at speed U; the node moves as s(t) = s0 + v t (s0 its position at the
planning time t = 0, v its velocity; a cell node has v = 0). With w = s0 + v t_k - p_k and
tau = t_{k+1} - t_k, meeting means |w + v tau| = U tau, i.e.

    (U^2 - |v|^2) tau^2 - 2 (w . v) tau - |w|^2 = 0,                                  (5.27a)

whose positive root is taken; then p_{k+1} = s0 + v t_{k+1}                          (5.27b)
(t_0 = 0 and p_0 the UAV position, (5.27c)). With U > |v| the leading coefficient is positive
and the constant term non-positive, so there is exactly one root tau >= 0:

    tau = ((w . v) + sqrt((w . v)^2 + a |w|^2)) / a,  a = U^2 - |v|^2,

evaluated as |w|^2 / (sqrt(...) - (w . v)) when w . v < 0 (no cancellation).

The periodic area of 5.7.1 (choice, the thesis does not treat it): the node's position at t_k
is first mapped into the area; the UAV may also meet one of the eight images of the node across
the edges when that meeting point lies within the OCP's flyable box (the area widened by eta,
(5.29d-e)); the earliest meeting wins. If the plain image's meeting point has drifted out of
the area (the object crossed an edge on the way), it is clipped onto the edge, and the UAV
flies there (tau = distance / U): the sensor sees across the edge (5.7.1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sat_replay.observers.wrap import Torus
from sat_replay.types import Area


@dataclass(frozen=True)
class Intercept:
    """Where and when the UAV meets the node: ``tau_s`` after leaving, at ``point_m`` (2,)."""

    tau_s: float
    point_m: np.ndarray


def intercept_time_s(w_m: np.ndarray, v_mps: np.ndarray, speed_mps: float) -> float:
    """The root tau >= 0 of (U^2 - |v|^2) tau^2 - 2 (w . v) tau - |w|^2 = 0 (5.27a), seconds.

    ``w_m`` is the node's offset from the UAV at departure (m), ``v_mps`` its velocity. Raises
    ValueError when the node is as fast as the UAV or faster (no intercept is guaranteed).
    """
    w = np.asarray(w_m, dtype=float)
    v = np.asarray(v_mps, dtype=float)
    a = speed_mps**2 - float(v @ v)
    if not a > 0.0:
        raise ValueError(
            f"the node moves at {math.sqrt(float(v @ v)):.3g} m/s, not slower than the UAV's "
            f"{speed_mps:.3g} m/s: no intercept"
        )
    wv = float(w @ v)
    ww = float(w @ w)
    if ww == 0.0:
        return 0.0
    root = math.sqrt(wv * wv + a * ww)
    if wv >= 0.0:
        return (wv + root) / a
    return ww / (root - wv)


def intercept(
    p_uav_m: np.ndarray,
    t_k_s: float,
    s0_m: np.ndarray,
    v_mps: np.ndarray,
    speed_mps: float,
    area: Area | None = None,
    eta_m: float = 0.0,
) -> Intercept:
    """The UAV at ``p_uav_m`` at time ``t_k_s`` meets the node s(t) = s0 + v t (5.27).

    Without ``area`` (or with a non-wrapping one) this is the plain formula. With a wrapping
    area, the images of the node are considered as the module docstring says.
    """
    p = np.asarray(p_uav_m, dtype=float)
    s0 = np.asarray(s0_m, dtype=float)
    v = np.asarray(v_mps, dtype=float)
    if area is None or not area.wrap:
        tau = intercept_time_s(s0 + v * t_k_s - p, v, speed_mps)
        return Intercept(tau, s0 + v * (t_k_s + tau))
    torus = Torus.from_area(area)
    here = torus.wrap(s0 + v * t_k_s)  # the node's position in the area at t_k
    best: Intercept | None = None
    for kx in (-1, 0, 1):
        for ky in (-1, 0, 1):
            image = here + torus.period_m * np.array([kx, ky], dtype=float)
            tau = intercept_time_s(image - p, v, speed_mps)
            point = image + v * tau
            if (kx, ky) == (0, 0) and not _inside(point, area, 0.0):
                point = _clip(point, area, 0.0)
                tau = float(np.hypot(*(point - p))) / speed_mps  # flown to the edge point
            elif (kx, ky) != (0, 0) and not _inside(point, area, eta_m):
                continue
            if best is None or tau < best.tau_s:
                best = Intercept(tau, point)
    assert best is not None  # the (0, 0) image is always a candidate
    return best


def _inside(point: np.ndarray, area: Area, margin_m: float) -> bool:
    return bool(
        area.x_min_m - margin_m <= point[0] <= area.x_max_m + margin_m
        and area.y_min_m - margin_m <= point[1] <= area.y_max_m + margin_m
    )


def _clip(point: np.ndarray, area: Area, margin_m: float) -> np.ndarray:
    return np.array(
        [
            min(max(point[0], area.x_min_m - margin_m), area.x_max_m + margin_m),
            min(max(point[1], area.y_min_m - margin_m), area.y_max_m + margin_m),
        ]
    )


def intercept_times_s(w_m: np.ndarray, v_mps: np.ndarray, speed_mps: float) -> np.ndarray:
    """Vectorised :func:`intercept_time_s`: ``w_m`` and ``v_mps`` (..., 2) -> tau (...,) s."""
    w = np.asarray(w_m, dtype=float)
    v = np.asarray(v_mps, dtype=float)
    a = speed_mps**2 - np.einsum("...i,...i->...", v, v)
    if np.any(a <= 0.0):
        raise ValueError(f"a node is not slower than the UAV's {speed_mps:.3g} m/s: no intercept")
    wv = np.einsum("...i,...i->...", w, v)
    ww = np.einsum("...i,...i->...", w, w)
    root = np.sqrt(wv * wv + a * ww)
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = np.where(wv >= 0.0, (wv + root) / a, ww / (root - wv))
    return np.where(ww == 0.0, 0.0, tau)


def intercept_batch(
    p_uav_m: np.ndarray,
    t_k_s: np.ndarray,
    s0_m: np.ndarray,
    v_mps: np.ndarray,
    speed_mps: float,
    area: Area | None = None,
    eta_m: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Vectorised :func:`intercept` over rows: ``p_uav_m`` (r, 2), ``t_k_s`` (r,), ``s0_m`` and
    ``v_mps`` (r, 2) -> (tau (r,), meeting points (r, 2)), the same rules for the images."""
    p = np.asarray(p_uav_m, dtype=float).reshape(-1, 2)
    t = np.asarray(t_k_s, dtype=float).reshape(-1)
    s0 = np.asarray(s0_m, dtype=float).reshape(-1, 2)
    v = np.asarray(v_mps, dtype=float).reshape(-1, 2)
    if area is None or not area.wrap:
        tau = intercept_times_s(s0 + v * t[:, None] - p, v, speed_mps)
        return tau, s0 + v * (t + tau)[:, None]
    torus = Torus.from_area(area)
    here = torus.wrap(s0 + v * t[:, None])
    shifts = np.array([[kx, ky] for kx in (-1, 0, 1) for ky in (-1, 0, 1)], dtype=float)
    images = here[:, None, :] + shifts[None, :, :] * torus.period_m  # (r, 9, 2)
    tau = intercept_times_s(
        images - p[:, None, :], np.broadcast_to(v[:, None, :], images.shape), speed_mps
    )
    points = images + v[:, None, :] * tau[:, :, None]
    lo = np.array([area.x_min_m, area.y_min_m])
    hi = np.array([area.x_max_m, area.y_max_m])
    inside = np.all((points >= lo - eta_m) & (points <= hi + eta_m), axis=2)
    centre = 4  # (0, 0) in the shift list: always a candidate, clipped onto the area
    inside[:, centre] = True
    clipped = np.clip(points[:, centre], lo, hi)
    moved = np.any(clipped != points[:, centre], axis=1)
    points[:, centre] = clipped
    tau[moved, centre] = np.hypot(*(clipped[moved] - p[moved]).T) / speed_mps
    tau = np.where(inside, tau, np.inf)
    best = np.argmin(tau, axis=1)
    rows = np.arange(p.shape[0])
    return tau[rows, best], points[rows, best]
