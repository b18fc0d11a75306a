"""Scalars of the mission and its events: the score H so far (5.35), the number of targets
observed, the mean position uncertainty (3.11), and the events as a text log."""

from __future__ import annotations

import numpy as np
import rerun as rr

from sat_replay.metrics import observed_flags
from sat_replay.types import Event
from sat_replay.views import entities as ent
from sat_replay.views.context import LogContext


def score_series(ctx: LogContext) -> np.ndarray:
    """(n, 3) rows (t, observed, objects) at each track set with a truth to compare with: the
    h_i(k) of (5.35b) summed over the true targets (metrics.observed_flags)."""
    if ctx.fov_radius_m is None or not ctx.data.truth:
        return np.zeros((0, 3))
    sets = ctx.data.tracks
    truth_rows = ctx.truth_rows_at(np.fromiter((s.t_s for s in sets), float, len(sets)))
    rows = []
    for tracks, k in zip(sets, truth_rows, strict=True):
        if k >= 0:
            truth = ctx.data.truth[k]
            flags = observed_flags(truth, tracks, ctx.fov_radius_m, ctx.area)  # (5.35b)
            rows.append((tracks.t_s, int(flags.sum()), len(truth.targets)))
    return np.asarray(rows, dtype=float).reshape(-1, 3)


def h_so_far(samples: np.ndarray) -> np.ndarray:
    """(5.35a) over the samples up to each one: H(k) = sum_{j<=k} observed_j / sum_{j<=k}
    objects_j (n_object n_sim in the thesis, with a varying object count); NaN before any."""
    observed = np.cumsum(samples[:, 1])
    objects = np.cumsum(samples[:, 2])
    return np.divide(observed, objects, out=np.full(len(samples), np.nan), where=objects > 0)


def mean_uncertainty_m2(
    covariances: np.ndarray, rows: np.ndarray, counts: np.ndarray
) -> np.ndarray:
    """Per row, the mean over its tracks of sigma = tr(P_pos) (3.11) (metrics.
    mean_position_uncertainty_m2, vectorised); NaN for a row without tracks. ``covariances``
    (m, 16) row-major 4x4, ``rows`` (m,) the row of each, ``counts`` tracks per row."""
    trace = covariances[:, 0] + covariances[:, 5]
    total = np.bincount(rows, weights=trace, minlength=len(counts))
    return np.divide(total, counts, out=np.full(len(counts), np.nan), where=counts > 0)


def log_scores(ctx: LogContext) -> None:
    p, sets = ctx.paths, ctx.data.tracks
    if not sets:
        return
    flat = ctx.tracks
    t_s = flat.t_s
    uncertainty = mean_uncertainty_m2(flat.values[:, 4:], flat.rows, flat.counts)
    ok = np.isfinite(uncertainty)
    ctx.static(
        p.metric(ent.MEAN_UNCERTAINTY), rr.SeriesLines(names=[ctx.name("mean tr(P_pos) m2")])
    )
    ctx.columns(
        p.metric(ent.MEAN_UNCERTAINTY), t_s[ok], rr.Scalars.columns(scalars=uncertainty[ok])
    )
    samples = score_series(ctx)
    if not len(samples):
        return
    h = h_so_far(samples)
    good = np.isfinite(h)
    ctx.static(p.metric(ent.H_SO_FAR), rr.SeriesLines(names=[ctx.name("H so far")], widths=2.0))
    ctx.columns(p.metric(ent.H_SO_FAR), samples[good, 0], rr.Scalars.columns(scalars=h[good]))
    ctx.static(p.metric(ent.OBSERVED), rr.SeriesLines(names=[ctx.name("observed now")]))
    ctx.columns(p.metric(ent.OBSERVED), samples[:, 0], rr.Scalars.columns(scalars=samples[:, 1]))


_LEVELS = {
    "trace": "TRACE",
    "debug": "DEBUG",
    "info": "INFO",
    "warn": "WARN",
    "warning": "WARN",
    "error": "ERROR",
    "fatal": "CRITICAL",
    "critical": "CRITICAL",
}


def text_level(event: Event) -> str:
    """Rerun's TextLog level of an event's free-form level (unknown ones upper-cased)."""
    return _LEVELS.get(event.level.lower(), event.level.upper() or "INFO")


def log_events(ctx: LogContext) -> None:
    events = ctx.data.events
    if not events:
        return
    ctx.columns(
        ctx.paths.events,
        np.fromiter((e.t_s for e in events), float, len(events)),
        rr.TextLog.columns(
            text=[f"{e.name}: {e.message}" if e.message else e.name for e in events],
            level=[text_level(e) for e in events],
        ),
    )
