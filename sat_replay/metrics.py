"""Mission metrics: the score H (5.35), the mean position uncertainty tr(P_pos) (Fig. 3.6), and
the tracking metrics of :mod:`sat_replay.gospa` (GOSPA and its parts, track purity, id switches,
time to first detection).

H counts, at each sample, the objects whose estimate error is inside the FOV radius; an object
never detected (no track) counts 0 (5.35). With labelled detections a target's estimate is the
track of its id; without (tracks numbered by the tracker), it is the track GOSPA's optimal
assignment gives it. Samples are the times at which both truth and tracks are known: every
estimate time of the mission (1 Hz by default, ``estimate_rate_hz``; set it to 1/dt for the
thesis's every-step count). The error uses the periodic distance when the area wraps (5.7.1).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np
import polars as pl

from sat_replay.gospa import TrackScore, gospa_sample
from sat_replay.types import Area, TrackSet, TruthSet


def observed_flags(truth: TruthSet, tracks: TrackSet, fov_radius_m: float, area: Area | None):
    """h_i(k) of (5.35b) for every true target: 1 when its estimate is within the FOV radius."""
    by_id = {t.target_id: t for t in tracks.tracks}
    flags = np.zeros(len(truth.targets), dtype=bool)
    for i, target in enumerate(truth.targets):
        track = by_id.get(target.target_id)
        if track is None:
            continue
        dx, dy = track.mean[0] - target.x_m, track.mean[1] - target.y_m
        if area is not None and area.wrap:
            dx -= area.width_m * round(dx / area.width_m)
            dy -= area.height_m * round(dy / area.height_m)
        flags[i] = dx * dx + dy * dy <= fov_radius_m**2
    return flags


def mean_position_uncertainty_m2(tracks: TrackSet) -> float:
    """Mean of sigma = tr(P_pos) (3.11) over the tracks (nan when there is none)."""
    if not tracks.tracks:
        return float("nan")
    return float(np.mean([t.position_uncertainty_m2 for t in tracks.tracks]))


@dataclass
class MetricsAccumulator:
    """Collects one row per sample; :meth:`frame` gives the per-sample polars frame and
    :meth:`tracking` the mission's track purity, id switches and first detections.
    ``labelled``: tracks carry their targets' ids (H by id; else by GOSPA's assignment)."""

    fov_radius_m: float
    area: Area | None
    labelled: bool = True

    def __post_init__(self) -> None:
        self._t: list[float] = []
        self._observed: list[int] = []
        self._objects: list[int] = []
        self._uncertainty: list[float] = []
        self._gospa: list[tuple[float, float, int, int]] = []
        self._score = TrackScore()

    def add(self, truth: TruthSet, tracks: TrackSet) -> None:
        sample = gospa_sample(truth, tracks, self.fov_radius_m, self.area)
        if self.labelled:
            observed = int(observed_flags(truth, tracks, self.fov_radius_m, self.area).sum())
        else:
            observed = len(sample.pairs)
        self._t.append(tracks.t_s)
        self._observed.append(observed)
        self._objects.append(len(truth.targets))
        self._uncertainty.append(mean_position_uncertainty_m2(tracks))
        self._gospa.append((sample.distance_m, sample.localisation_m2, sample.missed, sample.false))
        self._score.add(tracks.t_s, [g.target_id for g in truth.targets], sample.pairs)

    def tracking(self) -> dict[str, float | int]:
        return self._score.summary()

    def frame(self) -> pl.DataFrame:
        g: list[tuple[Any, ...]] = (
            list(zip(*self._gospa, strict=True)) if self._gospa else [(), (), (), ()]
        )
        return pl.DataFrame(
            {
                "t_s": self._t,
                "observed": self._observed,
                "objects": self._objects,
                "mean_position_uncertainty_m2": self._uncertainty,
                "gospa_m": list(g[0]),
                "gospa_localisation_m2": list(g[1]),
                "gospa_missed": list(g[2]),
                "gospa_false": list(g[3]),
            },
            schema={
                "t_s": pl.Float64,
                "observed": pl.Int64,
                "objects": pl.Int64,
                "mean_position_uncertainty_m2": pl.Float64,
                "gospa_m": pl.Float64,
                "gospa_localisation_m2": pl.Float64,
                "gospa_missed": pl.Int64,
                "gospa_false": pl.Int64,
            },
        )


def gospa_summary(samples: pl.DataFrame) -> dict[str, float]:
    """The time-averages of GOSPA and its parts over the samples (nan without samples)."""
    if not samples.height:
        return dict.fromkeys(GOSPA_COLUMNS, math.nan)
    return {
        "gospa_m": float(samples["gospa_m"].mean()),  # type: ignore[arg-type]
        "gospa_localisation_m2": float(samples["gospa_localisation_m2"].mean()),  # type: ignore[arg-type]
        "gospa_missed": float(samples["gospa_missed"].mean()),  # type: ignore[arg-type]
        "gospa_false": float(samples["gospa_false"].mean()),  # type: ignore[arg-type]
    }


GOSPA_COLUMNS = ("gospa_m", "gospa_localisation_m2", "gospa_missed", "gospa_false")
TRACKING_COLUMNS = (
    "track_purity",
    "id_switches",
    "time_to_first_detection_s",
    "targets_never_detected",
)


def score_h(samples: pl.DataFrame) -> float:
    """H = 1/(n_object n_sim) sum_i sum_k h_i(k) (5.35a), over the samples of ``samples``."""
    total = int(samples["objects"].sum()) if samples.height else 0
    return float(samples["observed"].sum()) / total if total else float("nan")


def mean_uncertainty(samples: pl.DataFrame) -> float:
    """Time-average of the mean position uncertainty (samples without tracks left out)."""
    col = samples["mean_position_uncertainty_m2"].drop_nans().drop_nulls()
    return float(col.mean()) if col.len() else float("nan")  # type: ignore[arg-type]


def quantile(values: Iterable[float], q: float) -> float:
    """The q-quantile (0 <= q <= 1) of ``values``; NaN for no values.

    Linear interpolation between the order statistics: with the n values sorted as
    x_0 <= ... <= x_(n-1) and h = (n - 1) q, x_floor(h) + (h - floor(h)) (x_ceil(h) - x_floor(h))
    (Hyndman and Fan's definition 7). It is the default of numpy.quantile and of polars, so what
    ``simulate``, ``replay``, ``compare`` and a campaign's table report is what a reader computes
    from the log or the table with either, and the campaign plots' quartiles are the same
    quantiles; its median is the usual one (the mean of the two middle values of an even count),
    which the nearest-rank median is not. The price: the p95 of fewer than 20 values lies between
    the two largest rather than being one of them.
    """
    data = np.fromiter(values, dtype=float)
    return float(np.quantile(data, q)) if data.size else math.nan


def metrics_from_pairs(
    pairs: Iterable[tuple[TruthSet, TrackSet]],
    fov_radius_m: float,
    area: Area | None,
    labelled: bool = True,
) -> pl.DataFrame:
    return accumulate(pairs, fov_radius_m, area, labelled).frame()


def accumulate(
    pairs: Iterable[tuple[TruthSet, TrackSet]],
    fov_radius_m: float,
    area: Area | None,
    labelled: bool = True,
) -> MetricsAccumulator:
    acc = MetricsAccumulator(fov_radius_m, area, labelled)
    for truth, tracks in pairs:
        acc.add(truth, tracks)
    return acc
