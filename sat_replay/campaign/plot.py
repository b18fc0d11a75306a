"""Figs. 5.10 / 5.11: the score H (5.35) against area size (or number of objects), per planner,
mean over the runs with their spread; and the tables behind the figure and the write-up.

Failed runs (``error`` set) are left out of every statistic and counted in ``failed``.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from pathlib import Path

import polars as pl

from sat_replay.campaign.spec import SPREADS
from sat_replay.errors import ParameterError
from sat_replay.outputs import atomic_output

_LABELS = {
    "area_x": "area size X (m), Y = 1600 m",
    "objects": "number of objects",
    "score_H": "score H (5.35)",
}
_STYLE = {"sat": ("-", 2.4), "oracle": (":", 2.0)}
"""Line style and width by planner; everything else (the base cases) dashed, thinner."""


def summarize(frame: pl.DataFrame, x: str, metric: str = "score_H") -> pl.DataFrame:
    """Per planner and value of ``x``: runs ``n``, ``failed``, and the ``metric``'s mean,
    sample standard deviation (ddof 1), median and quartiles over the successful runs."""
    _need(frame, x, metric)
    ok = pl.col("error").is_null()
    value = pl.col(metric).filter(ok)
    return (
        frame.group_by("planner", x, maintain_order=True)
        .agg(
            ok.sum().alias("n"),
            (~ok).sum().alias("failed"),
            value.mean().alias("mean"),
            value.std(ddof=1).alias("std"),
            value.median().alias("median"),
            value.quantile(0.25, interpolation="linear").alias("q25"),
            value.quantile(0.75, interpolation="linear").alias("q75"),
        )
        .sort("planner", x, maintain_order=True)
    )


def paired_gain(
    frame: pl.DataFrame, planner: str, baseline: str, x: str, metric: str = "score_H"
) -> pl.DataFrame:
    """``planner`` against ``baseline`` per value of ``x``, over the (setting, run) pairs both
    flew with the same world seed: ``gain_of_means`` = mean(planner)/mean(baseline) - 1 (the
    thesis's comparison of Figs. 5.10/5.11) and ``mean_paired_gain`` = mean of the per-pair
    ratios - 1, with ``pairs`` the number of pairs."""
    _need(frame, x, metric)
    ok = frame.filter(pl.col("error").is_null())
    mine = pl.col("planner") == planner
    a = ok.filter(mine).select("setting", "run", x, pl.col(metric).alias("a"))
    b = ok.filter(pl.col("planner") == baseline).select("setting", "run", pl.col(metric).alias("b"))
    pairs = a.join(b, on=["setting", "run"], how="inner")
    return (
        pairs.group_by(x)
        .agg(
            pl.len().alias("pairs"),
            (pl.col("a").mean() / pl.col("b").mean() - 1.0).alias("gain_of_means"),
            (pl.col("a") / pl.col("b") - 1.0).mean().alias("mean_paired_gain"),
        )
        .sort(x)
    )


def varying_axes(frame: pl.DataFrame, axis_keys: Sequence[str]) -> list[str]:
    """The grid axes that take more than one value in ``frame``."""
    return [k for k in axis_keys if k in frame.columns and frame[k].n_unique() > 1]


def plot_campaign(
    frame: pl.DataFrame,
    out_path: Path,
    x: str,
    facet: Sequence[str] = (),
    spread: str = "std",
    title: str | None = None,
) -> Path:
    """Draw H against ``x`` per planner: the mean with bars of ± one std, or (``spread="iqr"``)
    the median with bars over the interquartile range; one panel per combination of the
    ``facet`` columns; save to ``out_path`` (format from its suffix, e.g. .png)."""
    if spread not in SPREADS:
        raise ParameterError(f"--spread must be one of {', '.join(SPREADS)}, got {spread!r}")
    _need(frame, x, "score_H", *facet)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = frame.select(facet).unique(maintain_order=True).sort(facet).rows() if facet else [()]
    fig, axes = plt.subplots(
        1, len(panels), figsize=(6.4 * len(panels), 4.4), squeeze=False, sharey=True
    )
    planners = frame["planner"].unique(maintain_order=True).to_list()
    values = sorted(frame[x].unique().to_list())
    step = min((b - a for a, b in itertools.pairwise(values)), default=1.0)
    for ax, panel in zip(axes[0], panels, strict=True):
        sub = frame
        for key, value in zip(facet, panel, strict=True):
            sub = sub.filter(pl.col(key) == value)
        stats = summarize(sub, x)
        for i, planner in enumerate(planners):
            s = stats.filter((pl.col("planner") == planner) & (pl.col("n") > 0))
            if s.is_empty():
                continue
            if spread == "std":
                mean = s["mean"].to_numpy()
                std = s["std"].fill_null(0.0).to_numpy()
                lo, hi = mean - std, mean + std
            else:  # the mean can lie outside the quartiles: the median is the centre here
                mean = s["median"].to_numpy()
                lo, hi = s["q25"].to_numpy(), s["q75"].to_numpy()
            # planners side by side around each x value, so the bars do not hide each other
            xs = s[x].to_numpy() + (i - (len(planners) - 1) / 2) * 0.06 * step
            style, width = _STYLE.get(planner, ("--", 1.4))
            ax.errorbar(
                xs,
                mean,
                yerr=[mean - lo, hi - mean],
                fmt=style,
                lw=width,
                marker="o",
                ms=4,
                capsize=3,
                elinewidth=1.0,
                color=f"C{i}",
                label=planner,
            )
        ax.set_xlabel(_LABELS.get(x, x))
        ax.grid(alpha=0.3)
        if facet:
            ax.set_title(", ".join(f"{k} = {v}" for k, v in zip(facet, panel, strict=True)))
    axes[0][0].set_ylabel(_LABELS["score_H"])
    band = "mean ± 1 std" if spread == "std" else "median, bars: interquartile range"
    axes[0][-1].legend(title=f"planner ({band})", fontsize=8, title_fontsize=8)
    counts = frame.filter(pl.col("error").is_null()).group_by("planner", x).len()["len"]
    lo_n, hi_n = int(counts.min() or 0), int(counts.max() or 0)  # type: ignore[arg-type]
    n_text = f"{lo_n}" if lo_n == hi_n else f"{lo_n}–{hi_n}"
    fig.suptitle(title or f"Score H against {_LABELS.get(x, x)}: {n_text} runs per point")
    fig.tight_layout()
    try:
        with atomic_output(out_path, what="--plot") as partial:
            fig.savefig(partial, dpi=120, format=out_path.suffix.lstrip(".").lower() or "png")
    finally:
        plt.close(fig)
    return out_path


def _need(frame: pl.DataFrame, *columns: str) -> None:
    missing = [c for c in ("planner", "error", *columns) if c not in frame.columns]
    if missing:
        raise ParameterError(f"campaign results have no column(s) {', '.join(missing)}")
