"""``sat-replay campaign``: Monte Carlo campaigns over simulated missions (Figs. 5.10 / 5.11)."""

from __future__ import annotations

import sys
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from sat_replay.cli.app import app
from sat_replay.cli.json_output import json_text

if TYPE_CHECKING:
    from sat_replay.campaign.spec import CampaignSpec


@app.command("campaign")
def campaign_command(
    planners: Annotated[
        str, typer.Option("--planners", help="Comma list of planners, NAME or NAME@VERSION.")
    ],
    runs: Annotated[int, typer.Option("--runs", help="Runs per setting (world seeds).")],
    out: Annotated[
        Path, typer.Option("--out", help="Result folder (Parquet parts), e.g. r.parquet.")
    ],
    scenario: Annotated[str, typer.Option("--scenario", help="Scenario name.")] = "sat",
    set_: Annotated[
        list[str] | None,
        typer.Option("--set", help="Grid axis key=v1,v2,... (repeat; cartesian product)."),
    ] = None,
    duration: Annotated[
        float | None, typer.Option("--duration", help="Mission length in s.")
    ] = None,
    plot: Annotated[
        Path | None, typer.Option("--plot", help="Write Fig. 5.10/5.11 here (.png).")
    ] = None,
    plot_x: Annotated[
        str | None, typer.Option("--plot-x", help="Axis on x (default: first varying).")
    ] = None,
    spread: Annotated[
        str, typer.Option("--spread", help="Plot bars: std (mean ± std) or iqr (quartiles).")
    ] = "std",
    logs: Annotated[
        Path | None, typer.Option("--logs", help="Write each run's MCAP log under DIR.")
    ] = None,
    scheduler: Annotated[
        str | None,
        typer.Option("--scheduler", help="Dask scheduler tcp://host:port (default: local)."),
    ] = None,
    workers: Annotated[
        int | None, typer.Option("--workers", help="Local worker processes (default: cores).")
    ] = None,
    resume: Annotated[bool, typer.Option("--resume", help="Continue --out.")] = False,
    retry_failed: Annotated[
        bool, typer.Option("--retry-failed", help="With --resume, run failed runs again.")
    ] = False,
    seed: Annotated[int, typer.Option("--seed", help="Campaign seed (world seeds from it).")] = 0,
    planner_param: Annotated[
        list[str] | None,
        typer.Option("--planner-param", help="PLANNER.key=value for one planner (repeat)."),
    ] = None,
    batch: Annotated[int, typer.Option("--batch", help="Rows per Parquet part file.")] = 10,
    no_worker_timeout: Annotated[
        float,
        typer.Option(
            "--no-worker-timeout",
            help="End the campaign (naming the runs left) once the cluster has had no worker "
            "for this many seconds.",
        ),
    ] = 60.0,  # the runner's NO_WORKER_S, written here: sat_replay.campaign imports dask
    as_json: Annotated[bool, typer.Option("--json", help="Print the report as JSON.")] = False,
) -> None:
    """Fly every (planner, setting, run) of a grid through Dask and stream one row per run to
    a Parquet folder; the same world seed for every planner in a (setting, run) pair. Exits 1
    when any run of the campaign failed (naming them)."""
    _check_options(out, plot, logs, scheduler, runs, batch, workers, seed, duration, spread)
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    from sat_replay.campaign.plot import plot_campaign, varying_axes
    from sat_replay.campaign.runner import run_campaign
    from sat_replay.campaign.spec import CampaignSpec, parse_axes, parse_planner_params
    from sat_replay.campaign.store import load_results, select_campaign
    from sat_replay.cli.campaign_progress import ProgressBar
    from sat_replay.errors import ParameterError

    err_console = Console(stderr=True)
    if scheduler is not None and workers is not None:
        raise ParameterError("--workers sizes the local cluster; it cannot go with --scheduler")
    names = tuple(p.strip() for p in planners.split(",") if p.strip())
    spec = CampaignSpec(
        scenario=scenario,
        planners=names,
        axes=parse_axes(scenario, set_ or []),
        runs=runs,
        campaign_seed=seed,
        duration_s=duration,
        planner_params=parse_planner_params(planner_param or [], names),
    )
    _check_plot_x(plot_x, spec)
    with Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("runs, {task.fields[failed]} failed"),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        console=err_console,
        disable=as_json or not sys.stderr.isatty(),
    ) as progress:
        report = run_campaign(
            spec,
            out,
            scheduler=scheduler,
            workers=workers,
            resume=resume,
            retry_failed=retry_failed,
            log_dir=logs,
            batch_rows=batch,
            callbacks=ProgressBar(progress),
            no_worker_s=no_worker_timeout,
        )
    frame = select_campaign(load_results(out), spec)
    x = plot_x or _default_x(frame, spec)
    if plot is not None and not frame.is_empty():
        facet = [k for k in varying_axes(frame, spec.axis_keys) if k != x]
        plot_campaign(frame, plot, x, facet, spread)
    if as_json:
        typer.echo(json_text({**asdict(report), "out": str(out), "plot": plot and str(plot)}))
    else:
        _print_table(frame, x)
        err_console.print(
            f"{report.ran} runs done ({report.failed} failed), {report.skipped} skipped,"
            f" {report.planned} in the campaign; results in {out}"
            + (f", figure {plot}" if plot is not None else "")
        )
    if report.interrupted:
        err_console.print(f"interrupted: finished runs are kept in {out}; continue with --resume")
        raise typer.Exit(130)
    failed = _failed_runs(frame)
    if failed:
        shown = "; ".join(failed[:FAILED_SHOWN]) + "; ..." * (len(failed) > FAILED_SHOWN)
        print(f"sat-replay: {len(failed)} run(s) failed: {shown}", file=sys.stderr)
        raise typer.Exit(1)


FAILED_SHOWN = 5
"""Failed runs named on stderr; the rest are in the results' ``error`` column."""


def _check_options(
    out: Path,
    plot: Path | None,
    logs: Path | None,
    scheduler: str | None,
    runs: int,
    batch: int,
    workers: int | None,
    seed: int,
    duration: float | None,
    spread: str,
) -> None:
    """Every option that needs no scenario, before any work."""
    from sat_replay.campaign.spec import PLOT_FORMATS
    from sat_replay.cli.options import check_campaign_options, check_scheduler
    from sat_replay.errors import OptionError
    from sat_replay.outputs import check_output, check_output_dir

    check_campaign_options(runs, batch, workers, seed, duration, spread)
    if scheduler is not None:
        check_scheduler(scheduler)
    check_output_dir(out, what="--out")
    if logs is not None:
        check_output_dir(logs, what="--logs")
    if plot is not None:
        if plot.suffix.lstrip(".").lower() not in PLOT_FORMATS:
            raise OptionError(
                "--plot", f"{plot}: the suffix must be one of {', '.join(PLOT_FORMATS)}"
            )
        check_output(plot, what="--plot")


def _check_plot_x(plot_x: str | None, spec: CampaignSpec) -> None:
    """``--plot-x``: a grid axis, or a scenario parameter every row carries."""
    from sat_replay.campaign.execute import COMMON_PARAMS
    from sat_replay.errors import OptionError

    known = list(dict.fromkeys((*spec.axis_keys, *COMMON_PARAMS)))
    if plot_x is not None and plot_x not in known:
        raise OptionError("--plot-x", f"must be one of {', '.join(known)}, got {plot_x!r}")


def _failed_runs(frame: Any) -> list[str]:
    if frame.is_empty():
        return []
    import polars as pl

    rows = frame.filter(pl.col("error").is_not_null()).select("planner", "setting", "run", "error")
    return [f"{p} {s or '-'} run {r} ({e})" for p, s, r, e in rows.iter_rows()]


def _default_x(frame: Any, spec: CampaignSpec) -> str:
    from sat_replay.campaign.plot import varying_axes

    varying = varying_axes(frame, spec.axis_keys) if not frame.is_empty() else []
    if varying:
        return varying[0]
    return spec.axis_keys[0] if spec.axis_keys else "area_x"


def _print_table(frame: Any, x: str) -> None:
    if frame.is_empty() or x not in frame.columns:
        return
    from rich.console import Console
    from rich.table import Table

    from sat_replay.campaign.plot import summarize

    stats = summarize(frame, x)
    table = Table("planner", x, "runs", "failed", "H mean", "H std", title="score H (5.35)")
    for row in stats.iter_rows(named=True):
        mean = "" if row["mean"] is None else f"{row['mean']:.4f}"
        std = "" if row["std"] is None else f"{row['std']:.4f}"
        table.add_row(row["planner"], str(row[x]), str(row["n"]), str(row["failed"]), mean, std)
    Console().print(table)


if __name__ == "__main__":  # `python -m sat_replay.cli.campaign_commands campaign ...`
    from sat_replay.cli.app import main

    main()
