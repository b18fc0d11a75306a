"""The cost of a campaign's runs and the wall time of a campaign grid on N workers, from the
rows campaigns already wrote (their ``wall_s``: a run's wall time on its worker), JSON lines.

    .venv/bin/python -m tools.campaign_cost /work/scratch/campaigns/paired_600s.parquet \\
        /work/scratch/campaigns/paired_1800s.parquet --project fig5.10=2100:1800 --workers 1 2 8

A ``cost`` line per (folder, planner, duration, objects, uavs): the runs, the median and mean
of ``wall_s``. ``--project NAME=RUNS_PER_PLANNER:DURATION[:PLANNERS]`` prints, per N of
``--workers``, the grid's wall time as the sum of each planner's mean run cost (at that
duration, pooled over the folders) times its runs, divided by N: the runs of a campaign are
independent, so it scales with the workers as long as each has a core of its own.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import polars as pl

from sat_replay.campaign.store import load_results

_KEYS = ("planner", "duration_s", "objects", "uavs")


def runs(folders: list[Path]) -> pl.DataFrame:
    frames = []
    for folder in folders:
        rows = load_results(folder).filter(pl.col("error").is_null())
        if "uavs" not in rows.columns:
            rows = rows.with_columns(pl.lit(1).alias("uavs"))
        cols = [*_KEYS, "wall_s"]
        frames.append(rows.select(cols).with_columns(pl.lit(str(folder)).alias("folder")))
    return pl.concat(frames, how="vertical_relaxed")


def costs(rows: pl.DataFrame) -> list[dict[str, Any]]:
    grouped = rows.group_by(["folder", *_KEYS], maintain_order=True).agg(
        pl.len().alias("runs"),
        pl.col("wall_s").median().alias("wall_median_s"),
        pl.col("wall_s").mean().alias("wall_mean_s"),
    )
    return [{"kind": "cost", **r} for r in grouped.sort(["folder", *_KEYS]).to_dicts()]


def project(rows: pl.DataFrame, spec: str, workers: list[int]) -> list[dict[str, Any]]:
    name, _, rest = spec.partition("=")
    parts = rest.split(":")
    per_planner, duration_s = int(parts[0]), float(parts[1])
    at = rows.filter(pl.col("duration_s") == duration_s)
    planners = parts[2].split(",") if len(parts) > 2 else sorted(set(at["planner"]))
    mean = {p: at.filter(pl.col("planner") == p)["wall_s"].mean() for p in planners}
    missing = [p for p, m in mean.items() if m is None]
    if missing:
        raise SystemExit(f"no {duration_s:g} s runs of {', '.join(missing)} to cost {name}")
    total_s = sum(float(m) * per_planner for m in mean.values())  # type: ignore[arg-type]
    return [
        {
            "kind": "projection",
            "campaign": name,
            "runs": per_planner * len(planners),
            "duration_s": duration_s,
            "run_cost_s": {p: round(float(m), 1) for p, m in mean.items()},  # type: ignore[arg-type]
            "workers": n,
            "wall_h": total_s / n / 3600.0,
        }
        for n in workers
    ]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folders", type=Path, nargs="+")
    ap.add_argument("--project", action="append", default=[])
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    args = ap.parse_args()
    rows = runs(args.folders)
    for line in costs(rows):
        print(json.dumps(line))
    for spec in args.project:
        for line in project(rows, spec, args.workers):
            print(json.dumps(line))


if __name__ == "__main__":
    main()
