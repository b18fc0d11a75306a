"""Summarise and draw the lines of :mod:`tools.sat_diagnose`: per planner and area, the mean H
over the first 10 minutes and the whole mission, the coverage after 5 minutes, the coverage
rate, the first detections and the losses (JSON lines), and a figure of H per minute and
coverage over mission time.

Each line also gives the *found-time bound* of the first minutes: the H a planner would score
had it kept every object from the moment of its first detection, the mean over the objects of
(T - t_first) / T (0 for an object not found by T). A planner whose H is close to its bound
loses nothing by tracking and everything by searching; one whose bound is high and H low finds
objects early and loses them.

    .venv/bin/python -m tools.sat_diagnose_report out/diagnose_v1.jsonl out/diag_v2c.jsonl \\
        --fig docs/img/sat_early.png

A file's lines of ``sat`` are labelled by their version (``sat@1``, ``sat 2.0.0``); a planner
found in two files keeps the first file's lines. Pairs: only the (area, run) pairs every
planner flew enter the means.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np


def load(paths: list[Path]) -> dict[tuple[str, float, int], dict]:
    rows: dict[tuple[str, float, int], dict] = {}
    for path in paths:
        for line in path.read_text().splitlines():
            r = json.loads(line)
            name = r["planner"] if r["planner"] != "sat" else f"sat {r['version']}"
            rows.setdefault((name, r["area_x"], r["run"]), r)
    return rows


def found_time_bound(row: dict, horizon_s: float) -> float:
    """Mean over the objects of (T - t_first) / T, 0 for an object not found by T."""
    first = list(row["first_detection_s"].values())
    kept = [(horizon_s - t) / horizon_s for t in first if t is not None and t < horizon_s]
    return sum(kept) / max(1, len(first))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("files", type=Path, nargs="+")
    ap.add_argument("--fig", type=Path)
    ap.add_argument("--minutes", type=int, default=10)
    args = ap.parse_args()
    rows = load(args.files)
    planners = sorted({k[0] for k in rows})
    areas = sorted({k[1] for k in rows})
    pairs = {
        a: sorted(
            run
            for run in {k[2] for k in rows if k[1] == a}
            if all((p, a, run) in rows for p in planners)
        )
        for a in areas
    }
    m = args.minutes
    for a in areas:
        for p in planners:
            rs = [rows[(p, a, run)] for run in pairs[a]]
            if not rs:
                continue
            first = [v for r in rs for v in r["first_detection_s"].values()]
            found = [v for v in first if v is not None and v <= 60 * m]
            print(
                json.dumps(
                    {
                        "planner": p,
                        "area_x": a,
                        "runs": len(rs),
                        f"H_{60 * m}s": float(
                            np.mean([r["h_cumulative_by_minute"][m - 1] for r in rs])
                        ),
                        "H_mission": float(np.mean([r["score_H"] for r in rs])),
                        f"found_time_bound_{60 * m}s": float(
                            np.mean([found_time_bound(r, 60.0 * m) for r in rs])
                        ),
                        "coverage_5min": float(np.mean([r["coverage_by_minute"][4] for r in rs])),
                        "km2_per_km_5min": float(
                            np.mean([r["new_coverage_km2_per_km_5min"] for r in rs])
                        ),
                        f"found_by_{60 * m}s": len(found) / max(1, len(first)),
                        "first_detection_median_s": float(np.median(found)) if found else None,
                        "losses_per_mission": float(
                            np.mean([sum(r["losses"].values()) for r in rs])
                        ),
                        "time_near_tracks": float(
                            np.mean([r["time_near_tracks_fraction"] for r in rs])
                        ),
                    }
                )
            )
    if args.fig is None:
        return
    fig, axes = plt.subplots(2, len(areas), figsize=(4.2 * len(areas), 6.5), squeeze=False)
    for j, a in enumerate(areas):
        for p in planners:
            rs = [rows[(p, a, run)] for run in pairs[a]]
            if not rs:
                continue
            n = min(len(r["h_by_minute"]) for r in rs)
            t = np.arange(1, n + 1)
            h = np.mean([r["h_cumulative_by_minute"][:n] for r in rs], axis=0)
            c = np.mean([r["coverage_by_minute"][:n] for r in rs], axis=0)
            axes[0, j].plot(t, h, label=p)
            axes[1, j].plot(t, c, label=p)
        axes[0, j].set_title(f"X = {a:.0f} m ({len(pairs[a])} runs)")
        axes[0, j].set_ylabel("H from the start (5.35)")
        axes[1, j].set_ylabel("share of the area seen")
        axes[1, j].set_xlabel("mission time (min)")
        for ax in axes[:, j]:
            ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    args.fig.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.fig, dpi=90)


if __name__ == "__main__":
    main()
