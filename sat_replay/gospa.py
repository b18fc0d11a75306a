"""Multi-target tracking metrics beside H (5.35): GOSPA, track purity, id switches and the time
to first detection.

GOSPA (generalised optimal sub-pattern assignment, Rahmathullah, Garcia-Fernandez and Svensson
2017, with alpha = 2) between the true positions X and the confirmed tracks' positions Y:

    d(X, Y) = (min_gamma sum_{(i,j) in gamma} d(x_i, y_j)^p + c^p/2 (|X| + |Y| - 2|gamma|))^(1/p)

over assignments gamma of pairs closer than the cut-off c. Its three parts: the localisation
sum_{gamma} d^p, the missed targets |X| - |gamma| and the false tracks |Y| - |gamma|, each
missed target or false track costing c^p / 2. The project uses c = the FOV radius (the
distance within which (5.35) counts a target observed) and p = 2 (a localisation error in
metres, root-mean-square like); d is the periodic distance on a wrapping area (5.7.1).

The sample's assignment (the optimal gamma) also says which track follows which target: a
target's *id switch* is a sample where the track assigned to it differs from the last track that
was; a track's *purity* is the fraction of its assigned samples spent on its most frequent
target; a target's *time to first detection* is the first sample time it is assigned.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import linear_sum_assignment

from sat_replay.types import Area, TrackSet, TruthSet

GOSPA_P = 2.0


@dataclass(frozen=True)
class GospaSample:
    """One sample's GOSPA, its parts and its assignment (truth id, track id)."""

    distance_m: float
    localisation_m2: float
    missed: int
    false: int
    pairs: tuple[tuple[int, int], ...]


def gospa(
    truth_xy: np.ndarray,
    track_xy: np.ndarray,
    c_m: float,
    p: float = GOSPA_P,
    area: Area | None = None,
) -> tuple[float, float, list[tuple[int, int]]]:
    """(GOSPA, localisation sum d^p, assigned (truth row, track row) pairs) for positions
    (n, 2) and (m, 2) in metres (module notes)."""
    n, m = len(truth_xy), len(track_xy)
    pairs: list[tuple[int, int]] = []
    localisation = 0.0
    if n and m:
        delta = truth_xy[:, None, :] - track_xy[None, :, :]
        if area is not None and area.wrap:
            period = np.array([area.width_m, area.height_m])
            delta = delta - period * np.rint(delta / period)
        d = np.sqrt(np.einsum("ijk,ijk->ij", delta, delta))
        rows, cols = _assignment(d, c_m, p)
        for i, j in zip(rows.tolist(), cols.tolist(), strict=True):
            if d[i, j] < c_m:
                pairs.append((i, j))
                localisation += float(d[i, j] ** p)
    unassigned = n + m - 2 * len(pairs)
    return (localisation + 0.5 * c_m**p * unassigned) ** (1.0 / p), localisation, pairs


def _assignment(d: np.ndarray, c_m: float, p: float) -> tuple[np.ndarray, np.ndarray]:
    """The optimal assignment's (truth rows, track rows) for distances d (n, m), every pair
    closer than c among them. When the close pairs are a matching (no truth or track in two,
    as in most samples: targets are far apart against c), they are the optimum's close
    pairs, whatever its other pairs: each saves c^p - d^p > 0 over any pair it would displace;
    the assignment is solved only otherwise."""
    rows, cols = np.nonzero(d < c_m)  # in increasing row, as linear_sum_assignment gives them
    if len(set(rows.tolist())) == len(rows) and len(set(cols.tolist())) == len(cols):
        return rows, cols
    return linear_sum_assignment(np.minimum(d, c_m) ** p)


def gospa_sample(
    truth: TruthSet, tracks: TrackSet, c_m: float, area: Area | None, p: float = GOSPA_P
) -> GospaSample:
    truth_xy = np.array([(g.x_m, g.y_m) for g in truth.targets]).reshape(-1, 2)
    track_xy = np.array([tr.mean[:2] for tr in tracks.tracks]).reshape(-1, 2)
    distance, localisation, pairs = gospa(truth_xy, track_xy, c_m, p, area)
    n_assigned = len(pairs)
    ids = tuple((truth.targets[i].target_id, tracks.tracks[j].target_id) for i, j in pairs)
    return GospaSample(
        distance, localisation, len(truth_xy) - n_assigned, len(track_xy) - n_assigned, ids
    )


@dataclass
class TrackScore:
    """Id switches, purity and first detections over a mission's samples (module notes)."""

    _last_track: dict[int, int] = field(default_factory=dict)
    _first_s: dict[int, float] = field(default_factory=dict)
    _targets_of: dict[int, Counter[int]] = field(default_factory=dict)
    _targets: set[int] = field(default_factory=set)
    id_switches: int = 0

    def add(self, t_s: float, truth_ids: list[int], pairs: tuple[tuple[int, int], ...]) -> None:
        self._targets.update(truth_ids)
        for target, track in pairs:
            last = self._last_track.get(target)
            if last is not None and last != track:
                self.id_switches += 1
            self._last_track[target] = track
            self._first_s.setdefault(target, t_s)
            self._targets_of.setdefault(track, Counter())[target] += 1

    def purity(self) -> float:
        """Assigned samples on each track's most frequent target over all assigned samples
        (nan without any)."""
        total = sum(sum(c.values()) for c in self._targets_of.values())
        best = sum(max(c.values()) for c in self._targets_of.values())
        return best / total if total else math.nan

    def time_to_first_detection_s(self) -> float:
        """Mean over the targets ever assigned of their first assigned sample time."""
        times = list(self._first_s.values())
        return float(np.mean(times)) if times else math.nan

    def never_detected(self) -> int:
        return len(self._targets - set(self._first_s))

    def summary(self) -> dict[str, float | int]:
        return {
            "track_purity": self.purity(),
            "id_switches": self.id_switches,
            "time_to_first_detection_s": self.time_to_first_detection_s(),
            "targets_never_detected": self.never_detected(),
        }
