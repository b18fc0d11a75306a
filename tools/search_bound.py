"""The most H a planner without the truth can score over a mission of T seconds (a perfect
searcher's found-time bound), per area of Fig. 5.10, beside a campaign's `oracle`.

A UAV at speed U whose FOV has radius r sees at most pi r^2 + 2 r U t square metres of the area
A by time t (its first FOV, then a swath of 2 r). An object starts uniformly in the area, so the
probability that any searcher without the truth has seen it by t is at most
min(1, (pi r^2 + 2 r U N t) / A) for N UAVs, with equality for a sweep that never overlaps
itself, never turns and never leaves its lanes. Its found-time bound (the H it would score had
it kept every object from its first detection on, 5.35) is the mean over [0, T] of that
probability, so no planner without the truth scores above

    B = p0 + (1 - p0) K,  p0 = pi r^2 / A,  C = (A - pi r^2) / (2 r U N),
    K = 1 - C / 2T for C <= T (the area all seen by C), and T / 2C beyond.

The objects' motion is left out: at 3 m/s against the UAV's 22 m/s it changes the relative
sweep rate by under 1 %. A real searcher is below B twice over: it turns and overlaps, and a
tracked object takes it away from the search. `oracle` flies to the objects it knows from the
start, so B / H(oracle) is the nearest to `oracle` any planner without the truth can come.
tests/campaign/test_search_bound.py checks B against a Monte Carlo of a lane sweep.

    .venv/bin/python -m tools.search_bound --duration 600 \\
        --campaign /work/scratch/campaigns/c20/i1_600s.parquet

Prints one JSON object per area (and, with a campaign, one for the seven areas pooled).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import polars as pl

from sat_replay.scenarios.sat import SatScenarioParams

AREAS_M = (1000.0, 1200.0, 1400.0, 1600.0, 1800.0, 2000.0, 2200.0)


def perfect_search_bound(
    area_m2: float, fov_radius_m: float, speed_mps: float, duration_s: float, uavs: int = 1
) -> tuple[float, float]:
    """(B, C): the found-time bound of a perfect sweep over ``duration_s`` and the time C (s) it
    takes to see the whole area (module notes)."""
    first_fov_m2 = min(math.pi * fov_radius_m**2, area_m2)
    p0 = first_fov_m2 / area_m2
    cover_s = (area_m2 - first_fov_m2) / (2.0 * fov_radius_m * speed_mps * uavs)
    if cover_s <= duration_s:
        kept = 1.0 - cover_s / (2.0 * duration_s)
    else:
        kept = duration_s / (2.0 * cover_s)
    return p0 + (1.0 - p0) * kept, cover_s


def campaign_means(path: Path, duration_s: float) -> pl.DataFrame:
    """Mean H per (area, planner) of the runs of ``duration_s`` that did not fail."""
    rows = pl.read_parquet(path)
    rows = rows.filter((pl.col("duration_s") == duration_s) & pl.col("error").is_null())
    return rows.group_by("area_x", "planner").agg(pl.col("score_H").mean().alias("H"))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=600.0, help="mission time T, s")
    parser.add_argument("--uavs", type=int, default=1)
    parser.add_argument("--campaign", type=Path, help="a campaign's Parquet folder (area_x axis)")
    args = parser.parse_args()
    if not (args.duration > 0 and args.uavs >= 1):
        sys.exit("search_bound: --duration must be > 0 and --uavs >= 1")
    p = SatScenarioParams()
    means = campaign_means(args.campaign, args.duration) if args.campaign else None
    pooled: dict[str, list[float]] = {}
    for x in AREAS_M:
        bound, cover_s = perfect_search_bound(
            x * p.area_y, p.fov_radius_m, p.speed_mps, args.duration, args.uavs
        )
        line: dict[str, object] = {
            "area_x": x,
            "duration_s": args.duration,
            "uavs": args.uavs,
            "cover_s": round(cover_s, 1),
            "bound_H": round(bound, 4),
        }
        pooled.setdefault("bound_H", []).append(bound)
        if means is not None:
            h_of = dict(means.filter(pl.col("area_x") == x).select("planner", "H").rows())
            for planner, h in h_of.items():
                line[f"H_{planner}"] = round(h, 4)
                pooled.setdefault(f"H_{planner}", []).append(h)
            if "oracle" in h_of:
                line["bound_over_oracle"] = round(bound / h_of["oracle"], 4)
        print(json.dumps(line))
    if means is not None and "H_oracle" in pooled:
        mean = {k: sum(v) / len(v) for k, v in pooled.items() if len(v) == len(AREAS_M)}
        out = {"area_x": "pooled", **{k: round(v, 4) for k, v in mean.items()}}
        out["bound_over_oracle"] = round(mean["bound_H"] / mean["H_oracle"], 4)
        print(json.dumps(out))


if __name__ == "__main__":
    main()
