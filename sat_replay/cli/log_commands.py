"""``sat-replay info | doctor | recover``: look into, check and save mission logs.

Errors a user can cause (a missing file, a file that is not MCAP, an MCAP that is not a mission
log) are SatReplayErrors: ``sat_replay.cli.app.main`` prints them as one line and exits 2.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from sat_replay.cli.app import app
from sat_replay.cli.json_output import json_text

if TYPE_CHECKING:
    from sat_replay.log.recovery import LogInfo

LogArg = Annotated[Path, typer.Argument(help="An MCAP mission log.", show_default=False)]


@app.command("info")
def info_command(
    log: LogArg,
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """What a mission log holds: topics and counts, duration, scenario, planner; with --json
    also the digest of its deterministic content (docs/log-format.md, Determinism)."""
    from sat_replay.log.recovery import inspect

    info = inspect(log)
    if as_json:
        typer.echo(json_text({**info.to_json(), **_digest(log)}))
        return
    from rich.console import Console
    from rich.table import Table

    console = Console()
    console.print(f"[bold]{info.path}[/]: {end_text(info)}", highlight=False, soft_wrap=True)
    planner = f"{info.planner['name']} {info.planner['version']}" if info.planner else "-"
    console.print(f"scenario {info.scenario or '-'}, planner {planner}")
    span = "" if info.start_s is None else f" ({info.start_s:.3f} s to {info.end_s:.3f} s)"
    console.print(f"{info.messages} messages over {info.duration_s:.3f} s{span}")
    table = Table("topic", "messages")
    for topic, count in info.topics.items():
        table.add_row(topic, str(count))
    console.print(table)
    for problem in info.problems:
        console.print(f"[yellow]problem[/]: {problem}", highlight=False)


def end_text(info: LogInfo) -> str:
    """ "complete", "cut short at 439 s of 600 s (stopped by SIGINT)", or the damage."""
    from sat_replay.log.recovery import COMPLETE, CUT_SHORT, NO_SUMMARY

    if info.complete:
        return COMPLETE
    if info.has_summary and info.status != CUT_SHORT:  # damaged: doctor and recover say more
        return f"[bold red]{info.status}[/]"
    planned = info.planned_duration_s
    of = "" if planned is None or not math.isfinite(planned) else f" of {_seconds(planned)}"
    at = f"cut short at {_seconds(info.cut_short_at_s or 0.0)}{of}"
    if not info.has_summary:
        return (
            f"[bold red]incomplete[/]: {at} ({NO_SUMMARY}; "
            "`sat-replay recover` makes a complete log of it)"
        )
    why = info.cut_reason
    why = f"stopped by {why}" if why.startswith("SIG") else why
    return f"[bold red]{at}[/] ({why})"


def _seconds(t_s: float) -> str:
    return f"{round(t_s, 1):g} s"


def _digest(log: Path) -> dict[str, str | None]:
    """``digest``: the SHA-256 of the log's deterministic content, or None (and why, in
    ``digest_error``) when a message cannot be read."""
    from sat_replay.log.digest import content_digest
    from sat_replay.log.errors import LogError

    try:
        return {"digest": content_digest(log)}
    except LogError as exc:
        return {"digest": None, "digest_error": exc.detail}


@app.command("doctor")
def doctor_command(log: LogArg) -> None:
    """Check a mission log. Exit 0 healthy, 1 damaged (says what), 2 not a mission log."""
    from sat_replay.log.recovery import doctor

    report = doctor(log)
    if report.healthy:
        typer.echo(f"healthy: {report.path} ({report.messages_checked} messages checked)")
        return
    typer.echo(f"damaged: {report.path}")
    for problem in report.problems:
        typer.echo(f"  {problem}")
    typer.echo(f"  (run `sat-replay recover {report.path} OUT.mcap` to save what can be read)")
    raise typer.Exit(code=1)


@app.command("recover")
def recover_command(
    input_log: Annotated[Path, typer.Argument(metavar="IN", help="The damaged or cut-short log.")],
    output_log: Annotated[Path, typer.Argument(metavar="OUT", help="The new log to write.")],
    force: Annotated[bool, typer.Option("--force", help="Replace OUT if it exists.")] = False,
) -> None:
    """Write a complete log with every message that can still be read from IN."""
    from sat_replay.log.recovery import recover
    from sat_replay.outputs import check_output, write_error

    check_output(output_log, [input_log], what="OUT")
    try:
        report = recover(input_log, output_log, overwrite=force)
    except OSError as exc:  # a full disk while writing: the old OUT is kept as it was
        raise write_error(output_log, exc, "OUT") from None
    last = "-" if report.last_good_t_s is None else f"{report.last_good_t_s:.3f} s"
    salvaged = f" ({report.messages_salvaged} from a chunk cut short)" * bool(
        report.messages_salvaged
    )
    typer.echo(
        f"recovered {report.output}: kept {report.messages_kept} messages{salvaged}, "
        f"last good time {last}"
    )
    if not report.dropped:
        typer.echo("dropped: nothing")
    for line in report.dropped:
        typer.echo(f"dropped: {line}")
    for line in report.warnings:
        typer.echo(f"warning: {line}")
