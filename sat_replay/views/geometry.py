"""Geometry drawn in the 2D view: covariance ellipses, FOV circles over a periodic area,
trail segments, the area and its cells. All in the local planar frame (metres); vectorised
over many instances at once (one row per instance)."""

from __future__ import annotations

import math

import numpy as np

from sat_replay.types import Area


def chi2_2_quantile(probability: float) -> float:
    """The p-quantile of chi-square with 2 degrees of freedom, -2 ln(1 - p) (exact for 2 dof:
    its CDF is 1 - exp(-x/2)). 5.991 for p = 0.95."""
    if not 0.0 <= probability < 1.0:
        raise ValueError(f"probability must be in [0, 1), got {probability!r}")
    return -2.0 * math.log1p(-probability)


CHI2_2_95 = chi2_2_quantile(0.95)
"""chi2_2(0.95) = 5.991: the 95 % confidence ellipse of a 2D Gaussian."""


def covariance_ellipses(
    means_m: np.ndarray,
    covariances_m2: np.ndarray,
    chi2: float = CHI2_2_95,
    samples: int = 48,
) -> np.ndarray:
    """Closed line strips of the ellipses {x : (x - mu)^T P^-1 (x - mu) = chi2}.

    ``means_m`` (n, 2) and ``covariances_m2`` (n, 2, 2) (the position block of each track's
    covariance, m^2). With P = V diag(l) V^T (eigendecomposition; P symmetric), the ellipse is
    x(theta) = mu + V diag(sqrt(chi2 l)) [cos theta, sin theta]: semi-axes sqrt(chi2 l_i) along
    the eigenvectors. Negative eigenvalues from rounding are clipped to 0. Returns
    (n, samples + 1, 2); the last point repeats the first.
    """
    means = np.asarray(means_m, dtype=float).reshape(-1, 2)
    covs = np.asarray(covariances_m2, dtype=float).reshape(-1, 2, 2)
    if samples < 3:
        raise ValueError(f"samples must be >= 3, got {samples}")
    sym = 0.5 * (covs + np.swapaxes(covs, 1, 2))
    eigenvalues, eigenvectors = np.linalg.eigh(sym)  # ascending, columns are eigenvectors
    semi_axes = np.sqrt(chi2 * np.clip(eigenvalues, 0.0, None))  # (n, 2)
    theta = np.linspace(0.0, 2.0 * np.pi, samples + 1)
    unit = np.stack([np.cos(theta), np.sin(theta)], axis=-1)  # (s, 2)
    scaled = unit[None, :, :] * semi_axes[:, None, :]  # (n, s, 2)
    points = means[:, None, :] + scaled @ np.swapaxes(eigenvectors, 1, 2)  # V @ (scaled)^T
    points[:, -1] = points[:, 0]  # exactly closed
    return points


_OFFSETS = np.array([(i, j) for i in (-1, 0, 1) for j in (-1, 0, 1)], dtype=float)


def fov_centres(
    xy_m: np.ndarray, fov_radius_m: float, area: Area | None
) -> tuple[np.ndarray, np.ndarray]:
    """Centres of the FOV circles to draw for UAV positions ``xy_m`` (n, 2).

    Over a periodic area (5.7.1: the sensor sees across the edges) a circle that crosses an
    edge is drawn again, shifted by the area's width and/or height, wherever that copy overlaps
    the area. Returns (centres (m, 2), counts (n,)): the centres of row k are the ``counts[k]``
    consecutive rows starting at ``counts[:k].sum()``; the unshifted circle comes first.
    """
    xy = np.asarray(xy_m, dtype=float).reshape(-1, 2)
    if area is None or not area.wrap:
        return xy.copy(), np.ones(len(xy), dtype=np.int64)
    # (0, 0) first, then the eight shifts
    offsets = np.concatenate([_OFFSETS[4:5], _OFFSETS[:4], _OFFSETS[5:]])
    shifted = xy[:, None, :] + offsets[None, :, :] * np.array([area.width_m, area.height_m])
    lo = np.array([area.x_min_m, area.y_min_m])
    hi = np.array([area.x_max_m, area.y_max_m])
    nearest = np.clip(shifted, lo, hi)  # closest point of the area to each centre
    overlaps = np.sum((shifted - nearest) ** 2, axis=-1) < fov_radius_m**2
    overlaps[:, 0] = True
    return shifted[overlaps], overlaps.sum(axis=1)


def trail_segments(
    rows: np.ndarray,
    ids: np.ndarray,
    xy_m: np.ndarray,
    n_rows: int,
    max_jump_m: tuple[float, float] | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Segments joining each object's consecutive positions, grouped by the later row.

    ``rows`` (m,) the row (time index, ascending in [0, n_rows)) of each position, ``ids`` (m,)
    the object id, ``xy_m`` (m, 2). A segment joins an object's positions in rows k - 1 and k;
    none is drawn where the object jumps by more than ``max_jump_m`` (dx, dy) in either axis
    (a wrap across a periodic edge). Returns (segments (s, 2, 2), segment ids (s,), counts per
    row (n_rows,)), segments ordered by row.
    """
    rows = np.asarray(rows, dtype=np.int64)
    ids = np.asarray(ids, dtype=np.int64)
    xy = np.asarray(xy_m, dtype=float).reshape(-1, 2)
    order = np.lexsort((rows, ids))  # by id, then by row
    r, i, p = rows[order], ids[order], xy[order]
    joined = (i[1:] == i[:-1]) & (r[1:] == r[:-1] + 1)
    if max_jump_m is not None:
        d = np.abs(p[1:] - p[:-1])
        joined &= (d[:, 0] <= max_jump_m[0]) & (d[:, 1] <= max_jump_m[1])
    idx = np.flatnonzero(joined)
    segments = np.stack([p[idx], p[idx + 1]], axis=1)
    seg_rows = r[idx + 1]
    seg_ids = i[idx + 1]
    by_row = np.argsort(seg_rows, kind="stable")
    counts = np.bincount(seg_rows, minlength=n_rows)
    return segments[by_row], seg_ids[by_row], counts


def rectangle_strip(area: Area) -> np.ndarray:
    """The area's outline as one closed strip (5, 2)."""
    x0, y0, x1, y1 = area.x_min_m, area.y_min_m, area.x_max_m, area.y_max_m
    return np.array([(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)], dtype=float)


def cell_lines(
    origin_x_m: float, origin_y_m: float, cell_size_m: float, nx: int, ny: int
) -> np.ndarray:
    """The interior lines between cells, as (nx - 1 + ny - 1, 2, 2) segments."""
    x1 = origin_x_m + nx * cell_size_m
    y1 = origin_y_m + ny * cell_size_m
    xs = origin_x_m + cell_size_m * np.arange(1, nx)
    ys = origin_y_m + cell_size_m * np.arange(1, ny)
    vertical = [((x, origin_y_m), (x, y1)) for x in xs]
    horizontal = [((origin_x_m, y), (x1, y)) for y in ys]
    return np.asarray(vertical + horizontal, dtype=float).reshape(-1, 2, 2)


def nearest_image(from_xy_m: np.ndarray, to_xy_m: np.ndarray, area: Area | None) -> np.ndarray:
    """``to_xy_m`` moved by whole area sizes to the copy nearest ``from_xy_m`` (periodic area,
    5.7.1); unchanged when the area does not wrap. Both (n, 2)."""
    to = np.asarray(to_xy_m, dtype=float).reshape(-1, 2)
    if area is None or not area.wrap:
        return to.copy()
    size = np.array([area.width_m, area.height_m])
    d = to - np.asarray(from_xy_m, dtype=float).reshape(-1, 2)
    return to - size * np.round(d / size)
