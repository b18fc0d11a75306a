"""``sat-replay replay``, ``compare`` and ``check``."""

from __future__ import annotations

import math
import sys
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING

import typer

from sat_replay.cli.app import app
from sat_replay.cli.json_output import json_text
from sat_replay.errors import OptionError

if TYPE_CHECKING:
    import polars as pl
    from rich.table import Table


def _frame_table(title: str, frame: pl.DataFrame) -> Table:
    from rich.table import Table

    table = Table(title=title)
    for col in frame.columns:
        table.add_column(col)
    for row in frame.iter_rows():
        table.add_row(*(f"{v:.4g}" if isinstance(v, float) else str(v) for v in row))
    return table


def transposed_table(title: str, frame: pl.DataFrame) -> Table:
    """One column per mission, one row per metric: fits a terminal for any number of metrics."""
    from rich.table import Table

    table = Table(title=title)
    table.add_column("")
    for name in frame["log"].to_list():
        table.add_column(str(name))
    for col in frame.columns[1:]:
        values = frame[col].to_list()
        table.add_row(col, *(f"{v:.4g}" if isinstance(v, float) else str(v) for v in values))
    return table


@app.command("replay")
def replay_command(
    log: Path = typer.Argument(..., help="The recorded mission log."),
    planner: str = typer.Option(..., "--planner", help="Candidate planner NAME[@VERSION]."),
    mode: str | None = typer.Option(
        None, "--mode", help="open or closed (default: closed for simulated logs, open otherwise)."
    ),
    set_: list[str] = typer.Option([], "--set", help="Candidate planner parameter key=value."),
    replan: str = typer.Option(
        "auto",
        "--replan",
        help="Open loop: replan at the recorded "
        "times (recorded), by the candidate's own rule (planner), or "
        "auto (recorded when the log has plans).",
    ),
    horizon: float = typer.Option(100.0, "--horizon", help="Divergence horizon in s."),
    out: Path = typer.Option(..., "--out", help="The replayed mission log to write."),
    rrd: Path | None = typer.Option(
        None, "--rrd", help="Also write a Rerun recording of the replay beside its input (.rrd)."
    ),
    as_json: bool = typer.Option(False, "--json", help="Print the result as JSON."),
) -> None:
    """Replay a recorded mission with another planner (open or closed loop)."""
    from sat_replay.outputs import check_output
    from sat_replay.views.rrd_path import check_rrd_path

    check_output(out, [log], what="--out")
    if rrd is not None:
        check_rrd_path(rrd, [log, out])

    from rich.console import Console
    from rich.table import Table

    from sat_replay.cli.sim_commands import mission_progress
    from sat_replay.replay.engine import replay
    from sat_replay.scenarios.base import parse_assignments

    with mission_progress(quiet=as_json) as progress:
        task = progress.add_task(f"replay {log.name} / {planner}", total=0.0)
        result = replay(
            log,
            planner,
            out,
            mode,
            parse_assignments(set_),
            replan,
            horizon,
            on_progress=lambda t: progress.update(task, completed=t),
            on_start=lambda total: progress.update(task, total=total),
        )
    summary = result.summary()
    summary["out"] = str(out)
    if rrd is not None:
        from sat_replay.views.recording import write_recording

        write_recording([log, out], rrd, names=["recorded", "replayed"])
        summary["rrd"] = str(rrd)
    if as_json:
        typer.echo(json_text(summary))
        return
    for note in result.notes:
        print(f"sat-replay: note: {note}", file=sys.stderr)
    table = Table(
        title=f"{result.mode}-loop replay of {log.name} with {summary['planner']}",
        show_header=False,
    )
    for key, value in summary.items():
        if key != "notes":
            table.add_row(key, f"{value:.4g}" if isinstance(value, float) else str(value))
    Console().print(table)


@app.command("compare")
def compare_command(
    logs: list[Path] = typer.Argument(..., help="Mission logs to compare."),
    as_json: bool = typer.Option(False, "--json", help="Print JSON."),
    as_csv: bool = typer.Option(False, "--csv", help="Print CSV."),
) -> None:
    """A side-by-side table of the missions' metrics, and per-replan differences when the logs
    fly the same mission."""
    from rich.console import Console

    from sat_replay.replay.compare import compare_missions, length_warnings, per_replan_differences

    notes: list[str] = []
    missions = compare_missions(logs, notes)
    replans = per_replan_differences(logs)
    for line in length_warnings(logs):
        print(f"sat-replay: warning: {line}", file=sys.stderr)
    if as_json:
        out = {
            "missions": missions.to_dicts(),
            "replans": replans.to_dicts() if replans is not None else None,
            "notes": notes,
        }
        typer.echo(json_text(out, default=lambda v: None))
        return
    for note in notes:
        print(f"sat-replay: note: {note}", file=sys.stderr)
    if as_csv:
        typer.echo(missions.write_csv(), nl=False)
    else:
        console = Console()
        console.print(transposed_table("missions", missions))
        if replans is not None:
            console.print(_frame_table("per-replan differences (against the first log)", replans))


@app.command("check")
def check_command(
    baseline: Path = typer.Option(..., "--baseline", help="Folder of recorded mission logs."),
    candidate: str = typer.Option(..., "--candidate", help="Candidate planner NAME[@VERSION]."),
    tolerance: float = typer.Option(
        0.02, "--tolerance", help="Allowed drop in the score H, in [0, 1]."
    ),
    as_json: bool = typer.Option(False, "--json", help="Print JSON."),
) -> None:
    """Regression gate: exit 1 when the candidate scores worse than the recorded planner by more
    than the tolerance on any log."""
    from sat_replay.cli.options import CheckOptions

    CheckOptions(tolerance=tolerance)

    from rich.console import Console
    from rich.table import Table

    from sat_replay.planning.registry import UnknownPlannerError, get
    from sat_replay.replay.check import baseline_logs, check_baseline

    baseline_logs(baseline)
    try:
        get(candidate)
    except UnknownPlannerError as exc:
        raise OptionError("--candidate", str(exc)) from None
    rows = check_baseline(baseline, candidate, tolerance)
    if as_json:
        typer.echo(json_text([asdict(r) for r in rows], default=lambda v: None))
    else:
        table = Table("log", "recorded planner", "recorded H", "candidate H", "mode", "result")
        for r in rows:
            verdict = "ok" if r.passed else "WORSE"
            table.add_row(
                r.log,
                r.recorded_planner,
                f"{r.recorded_h:.4f}",
                "-" if math.isnan(r.candidate_h) else f"{r.candidate_h:.4f}",
                r.mode,
                verdict + (f" ({r.note})" if r.note else ""),
            )
        Console().print(table)
    failed = [r.log for r in rows if not r.passed]
    if failed:
        print(f"sat-replay: {candidate} scores worse on: {', '.join(failed)}", file=sys.stderr)
        raise typer.Exit(1)
