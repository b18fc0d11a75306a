"""Reproduce Figs. 5.10 / 5.11 (Albert 2018, 5.7.4): run the campaign, draw the figure and print
the numbers of docs/results.md as JSON, one object per line.

    .venv/bin/python -m tools.campaign_thesis --figure 5.10 --runs 10 --duration 1800 --workers 2

runs (and prints) ``sat-replay campaign --scenario sat --planners ... --runs 10
--set area_x=1000,...,2200 --duration 1800 --seed 2018 --workers 2 --resume --out ...
--plot docs/img/fig_5_10.png``; ``--resume`` makes the script continue a campaign cut short
(or extend one: more runs, more planners) without flying finished runs again. ``--report-only``
skips the campaign: it reads the folder and draws the figure itself.

Lines printed: ``{"kind": "command"}``; ``{"kind": "summary"}`` per planner and grid value
(mean, std, quartiles of H over the runs); ``{"kind": "gain"}`` per compared planner pair and
grid value (``--lead``, default ``sat``, over each base case and over ``sat@1``, and under the
perfect-information case: ratio of means - 1 and mean of the paired ratios - 1);
``{"kind": "pooled"}`` per compared pair over every grid value (mean of the paired ratios - 1,
its standard error, the pairs won);
``{"kind": "campaign"}`` with the totals (runs, failures, mission wall time per planner).
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import polars as pl

from sat_replay.campaign.plot import paired_gain, plot_campaign, summarize
from sat_replay.campaign.spec import CampaignSpec, parse_axes
from sat_replay.campaign.store import load_results, select_campaign

REPO = Path(__file__).resolve().parents[1]
FIGURES = {
    # Fig. 5.10: 7 area sizes X, Y = 1600 m, 5 objects (Table 5.1)
    "5.10": ("area_x", "area_x=1000,1200,1400,1600,1800,2000,2200"),
    # Fig. 5.11: 2..10 objects in a 2000 x 1600 m area
    "5.11": ("objects", "objects=2,3,4,5,6,7,8,9,10"),
}
BASE_CASES = ("lawnmower", "loop", "random")


def campaign_argv(args: argparse.Namespace, out: Path, fig: Path) -> list[str]:
    x, grid = FIGURES[args.figure]
    sets = ["--set", grid] + (["--set", "area_x=2000"] if x == "objects" else [])
    return [
        "campaign",
        "--scenario", "sat",
        "--planners", args.planners,
        "--runs", str(args.runs),
        *sets,
        "--duration", f"{args.duration:g}",
        "--seed", str(args.seed),
        "--workers", str(args.workers),
        "--resume",
        "--out", str(out),
        "--plot", str(fig),
    ]  # fmt: skip


def cli_prefix() -> list[str]:
    """``sat-replay`` when it has the campaign command registered, else the same command run
    from its module (identical options and behaviour)."""
    exe = shutil.which("sat-replay", path=str(Path(sys.executable).parent))
    if exe is not None:
        probe = subprocess.run([exe, "campaign", "--help"], capture_output=True, text=True)
        if probe.returncode == 0:
            return [exe]
    return [sys.executable, "-m", "sat_replay.cli.campaign_commands"]


def emit(kind: str, **fields: object) -> None:
    print(json.dumps({"kind": kind, **fields}), flush=True)


def compared(lead: str) -> list[str]:
    """What ``lead`` is compared with: the base cases, the thesis's SaT (for a newer SaT) and
    the perfect-information case."""
    return [*BASE_CASES, *(["sat@1"] if lead == "sat" else []), "oracle"]


def pooled_gain(frame: pl.DataFrame, a: str, b: str) -> dict[str, float | int]:
    """``a`` over ``b`` on every (setting, run) pair both flew: the mean of the per-pair ratios
    - 1, its standard error, and the pairs ``a`` scored higher in."""
    ok = frame.filter(pl.col("error").is_null())
    pairs = ok.filter(pl.col("planner") == a).join(
        ok.filter(pl.col("planner") == b), on=["setting", "run"]
    )
    ratio = (pairs["score_H"] / pairs["score_H_right"] - 1).to_numpy()
    n = int(ratio.size)
    return {
        "pairs": n,
        "mean_paired_gain": float(ratio.mean()) if n else float("nan"),
        "standard_error": float(ratio.std(ddof=1) / math.sqrt(n)) if n > 1 else float("nan"),
        "pairs_higher": int((ratio > 0).sum()),
    }


def report(frame: pl.DataFrame, x: str, lead: str) -> None:
    for row in summarize(frame, x).iter_rows(named=True):
        emit("summary", **row)
    planners = set(frame["planner"].unique().to_list())
    pairs = [(lead, b) for b in compared(lead)]
    pairs += [("oracle", b) for b in BASE_CASES]
    for a, b in pairs:
        if a in planners and b in planners:
            for row in paired_gain(frame, a, b, x).iter_rows(named=True):
                emit("gain", planner=a, baseline=b, **row)
    for b in compared(lead):
        if lead in planners and b in planners:
            emit("pooled", planner=lead, baseline=b, **pooled_gain(frame, lead, b))
    walls = frame.group_by("planner").agg(
        pl.len().alias("runs"),
        pl.col("error").is_not_null().sum().alias("failed"),
        pl.col("wall_s").median().alias("mission_wall_s_median"),
        pl.col("planner_wall_s_median").median().alias("planner_wall_s_median"),
        pl.col("planner_wall_s_p95").max().alias("planner_wall_s_p95_max"),
        pl.col("fallbacks").sum().alias("fallbacks"),
    )
    emit("campaign", rows=frame.height, per_planner=walls.sort("planner").to_dicts())


def markdown(frame: pl.DataFrame, x: str, order: list[str], lead: str) -> None:
    """The tables of docs/results.md: H per planner (in ``order``) and grid value, mean ± std
    (runs), then the gains of ``lead``."""
    stats = summarize(frame, x)
    found = set(stats["planner"].to_list())
    planners = [p for p in order if p in found]
    values = sorted(stats[x].unique().to_list())
    print("| planner | " + " | ".join(f"{v:g}" for v in values) + " |")
    print("|---|" + "---:|" * len(values))
    for planner in planners:
        cells = []
        for v in values:
            row = stats.filter((pl.col("planner") == planner) & (pl.col(x) == v))
            if row.is_empty() or row["n"].item() == 0:
                cells.append("")
                continue
            std = row["std"].item()
            spread = "" if std is None else f" ± {std:.3f}"
            cells.append(f"{row['mean'].item():.3f}{spread} ({row['n'].item()})")
        print(f"| {planner} | " + " | ".join(cells) + " |")
    print()
    names = set(planners)
    pairs = [(lead, b) for b in compared(lead) if lead in names and b in names]
    if not pairs:
        return
    print(f"| {lead} against | " + " | ".join(f"{v:g}" for v in values) + " | all |")
    print("|---|" + "---:|" * (len(values) + 1))
    for a, b in pairs:
        gain = paired_gain(frame, a, b, x)
        cells = []
        for v in values:
            row = gain.filter(pl.col(x) == v)
            cells.append("" if row.is_empty() else f"{100 * row['gain_of_means'].item():+.1f} %")
        ok = frame.filter(pl.col("error").is_null())
        common = ok.filter(pl.col("planner") == a).join(
            ok.filter(pl.col("planner") == b), on=["setting", "run"]
        )
        total = common["score_H"].mean() / common["score_H_right"].mean() - 1  # type: ignore[operator]
        print(f"| {b} | " + " | ".join(cells) + f" | {100 * total:+.1f} % |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--figure", choices=sorted(FIGURES), default="5.10")
    parser.add_argument("--planners", default="sat,lawnmower,loop,random,oracle")
    parser.add_argument("--runs", type=int, default=10)
    parser.add_argument("--duration", type=float, default=1800.0)
    parser.add_argument("--seed", type=int, default=2018)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=Path, help="default out/campaign_fig_<figure>.parquet")
    parser.add_argument("--fig", type=Path, help="default docs/img/fig_<figure>.png")
    parser.add_argument("--report-only", action="store_true", help="read --out, run nothing")
    parser.add_argument("--markdown", action="store_true", help="print the tables as markdown")
    parser.add_argument("--lead", default="sat", help="the planner whose gains are printed")
    args = parser.parse_args()
    tag = args.figure.replace(".", "_")
    # paths relative to the repository, where the campaign runs
    out = args.out or Path("out") / f"campaign_fig_{tag}.parquet"
    fig = args.fig or Path("docs") / "img" / f"fig_{tag}.png"
    argv = campaign_argv(args, out, fig)
    emit("command", argv=["sat-replay", *argv])
    if not args.report_only:
        done = subprocess.run([*cli_prefix(), *argv], stdout=sys.stderr, cwd=REPO)
        if done.returncode != 0:
            sys.exit(done.returncode)
    x, grid = FIGURES[args.figure]
    sets = [grid] + (["area_x=2000"] if x == "objects" else [])
    spec = CampaignSpec(
        "sat", tuple(args.planners.split(",")), parse_axes("sat", sets), args.runs, args.seed,
        args.duration,
    )  # fmt: skip
    frame = select_campaign(load_results(REPO / out), spec)
    if args.report_only:  # the campaign command draws the figure; here the script does
        plot_campaign(frame, REPO / fig, x)
    if args.markdown:
        markdown(frame, x, args.planners.split(","), args.lead)
    else:
        report(frame, x, args.lead)


if __name__ == "__main__":
    main()
