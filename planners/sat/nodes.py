"""The nodes of the SaT planner (5.6.1): object nodes from Theorem 1, cell nodes from the map.

An object node is a tracked object placed where its estimate will be when its necessary visitation
period at probability p_ideal runs out: with estimate s and velocity v now and
t_ideal = t_nvp(P, p_ideal) (Theorem 1, (5.12)-(5.13)), the node sits at s + t_ideal v (the 5.6.1
example "(400, 500) x 100[1, 1] = (500, 600)" read as (400, 500) + 100 [1, 1], thesis-notes.md).
On a periodic area (5.7.1) that point is mapped back into the area; otherwise it is clipped onto
the area. A cell node is a cell centre of the probability map with prize p_i (5.7).

p_ideal = min(0.85, 1 - mean_i p_i)   (5.32)

Choices (the thesis leaves them open):

* A track whose estimate is already so poor that the probability of finding the object within
  the FOV at the estimate is below ``lost_probability`` (its NVP at that probability is 0) is
  treated as lost and gets no node: visiting it is unlikely to help, and the thesis drops
  targets "not likely to be found" (5.9). The map search may find it again.
* t_ideal is capped at ``t_ideal_max_s`` (the NVP is infinite only without velocity noise).
* A track whose covariance is not finite, or has a negative variance, is left out.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from planners.sat.params import P_IDEAL_CAP
from sat_replay.observers.nvp import necessary_visitation_periods
from sat_replay.observers.wrap import Torus
from sat_replay.types import Area, ProbabilityGrid, TrackEstimate


@dataclass(frozen=True, eq=False)
class ObjectNode:
    """A tracked object for the mPCTSP: its estimate now (``position_m`` (2,), m, in the area,
    ``velocity_mps`` (2,)), its t_ideal (s from the planning time) and ``ideal_m`` (2,), the
    node position s + t_ideal v used by the mPCTSP (5.6.1)."""

    target_id: int
    position_m: np.ndarray
    velocity_mps: np.ndarray
    t_ideal_s: float
    ideal_m: np.ndarray

    def at(self, t_s: float) -> np.ndarray:
        """The estimate's position t_s seconds after the planning time (unwrapped)."""
        return self.position_m + t_s * self.velocity_mps


@dataclass(frozen=True, eq=False)
class CellNodes:
    """The probability map's cells as nodes: ``centres_m`` (n, 2) and prizes p_i (n,)."""

    centres_m: np.ndarray
    prizes: np.ndarray

    @property
    def n(self) -> int:
        return int(self.prizes.shape[0])


def ideal_probability(cell_probabilities: np.ndarray, cap: float = P_IDEAL_CAP) -> float:
    """p_ideal = min(0.85, 1 - (1/n_cell) sum_i p(i))  (5.32); ``cap`` is the 0.85."""
    p = np.asarray(cell_probabilities, dtype=float)
    if p.size == 0:
        return cap
    return float(min(cap, 1.0 - float(p.mean())))


def cell_nodes(grid: ProbabilityGrid) -> CellNodes:
    """Every cell of the map, centre and prize p_i (5.24a)."""
    return CellNodes(centres_m=grid.cell_centres(), prizes=np.asarray(grid.values, dtype=float))


def place_in_area(point_m: np.ndarray, area: Area) -> np.ndarray:
    """Wrap (periodic area, 5.7.1) or clip ``point_m`` (..., 2) into the area."""
    point = np.asarray(point_m, dtype=float)
    if area.wrap:
        return Torus.from_area(area).wrap(point)
    lo = np.array([area.x_min_m, area.y_min_m])
    hi = np.array([area.x_max_m, area.y_max_m])
    return np.clip(point, lo, hi)


def _valid_covariance(P: np.ndarray) -> bool:
    """Theorem 1 needs a finite covariance with non-negative variances (a track that has not
    got one is left out rather than stopping the planner)."""
    return bool(np.all(np.isfinite(P)) and np.all(np.diag(P) >= 0.0))


def object_nodes(
    tracks: Sequence[TrackEstimate],
    q_process: np.ndarray,
    filter_dt_s: float,
    fov_radius_m: float,
    p_ideal: float,
    area: Area,
    *,
    lost_probability: float = 0.2,
    t_ideal_max_s: float = 600.0,
) -> list[ObjectNode]:
    """Object nodes of 5.6.1 for ``tracks`` (lost tracks left out, see the module notes).

    ``q_process`` is the continuous process noise Q of (5.1) and ``filter_dt_s`` the Kalman
    filter's step; t_ideal is Theorem 1's t_nvp at probability ``p_ideal`` (5.13).
    """
    tracks = [t for t in tracks if _valid_covariance(t.covariance_matrix)]
    if not tracks:
        return []
    covs = np.stack([t.covariance_matrix for t in tracks])
    t_ideal = necessary_visitation_periods(covs, q_process, filter_dt_s, fov_radius_m, p_ideal)
    alive = necessary_visitation_periods(
        covs, q_process, filter_dt_s, fov_radius_m, lost_probability
    )
    nodes = []
    for track, t_s, t_lost in zip(tracks, t_ideal.tolist(), alive.tolist(), strict=True):
        if t_lost <= 0.0 and t_s <= 0.0:
            continue  # lost: below lost_probability already (module notes)
        t_s = min(t_s, t_ideal_max_s) if math.isfinite(t_s) else t_ideal_max_s
        position = place_in_area(track.position, area)
        velocity = track.velocity
        nodes.append(
            ObjectNode(
                target_id=track.target_id,
                position_m=position,
                velocity_mps=velocity,
                t_ideal_s=float(t_s),
                ideal_m=place_in_area(position + t_s * velocity, area),  # 5.6.1
            )
        )
    return nodes
