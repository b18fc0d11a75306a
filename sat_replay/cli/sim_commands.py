"""``sat-replay simulate`` and ``sat-replay demo``."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from sat_replay.cli.app import app
from sat_replay.mission.run import PreparedMission, prepare, run_prepared
from sat_replay.scenarios import SCENARIOS
from sat_replay.scenarios.base import parse_assignments

err_console = Console(stderr=True)


def run_with_progress(mission: PreparedMission, out: Path | None, quiet: bool) -> dict[str, Any]:
    duration = mission.world.duration_s
    with Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        TextColumn("{task.completed:.0f}/{task.total:.0f} s"),
        TimeElapsedColumn(),
        console=err_console,
        disable=quiet or not sys.stderr.isatty(),
        transient=True,
    ) as progress:
        task = progress.add_task(f"{mission.config.scenario} / {mission.config.planner}", total=duration)
        result = run_prepared(mission, out, lambda t: progress.update(task, completed=t))
    summary = result.summary()
    summary.update(
        scenario=mission.config.scenario,
        planner=mission.config.planner,
        planner_version=mission.config.planner_version,
        seed=mission.config.seed,
        log=str(out) if out is not None else None,
    )
    return summary


def print_summary(title: str, summary: dict[str, Any]) -> None:
    table = Table(title=title, show_header=False)
    for key, value in summary.items():
        table.add_row(key, f"{value:.4g}" if isinstance(value, float) else str(value))
    Console().print(table)


@app.command("simulate")
def simulate_command(
    scenario: str = typer.Argument(..., help=f"One of: {', '.join(sorted(SCENARIOS))}."),
    planner: str | None = typer.Option(None, "--planner", help="Planner NAME[@VERSION]."),
    seed: int = typer.Option(0, "--seed", help="World seed (same seed, same log)."),
    duration: float | None = typer.Option(None, "--duration", help="Mission length in s."),
    set_: list[str] = typer.Option([], "--set", help="Scenario parameter key=value."),
    planner_param: list[str] = typer.Option([], "--planner-param", help="Planner key=value."),
    out: Path = typer.Option(..., "--out", help="Mission log to write (.mcap)."),
    as_json: bool = typer.Option(False, "--json", help="Print the summary as JSON."),
) -> None:
    """Fly a simulated mission with a planner and record it to an MCAP mission log."""
    mission = prepare(
        scenario,
        planner,
        seed,
        parse_assignments(set_),
        parse_assignments(planner_param),
        duration,
    )
    summary = run_with_progress(mission, out, quiet=as_json)
    if as_json:
        typer.echo(json.dumps(summary))
    else:
        print_summary(f"mission {scenario} with {mission.config.planner}", summary)


@app.command("demo")
def demo_command(
    out_dir: Path = typer.Option(Path("out"), "--out-dir", help="Where the demo writes its files."),
    duration: float = typer.Option(600.0, "--duration", help="Mission length in s."),
) -> None:
    """The main job on embedded defaults: simulate a short ``sat`` mission and summarise it."""
    out_dir.mkdir(parents=True, exist_ok=True)
    log = out_dir / "demo-lawnmower.mcap"
    mission = prepare("sat", "lawnmower", 1, {}, {}, duration)
    summary = run_with_progress(mission, log, quiet=False)
    print_summary("demo: sat mission (Table 5.1) with the lawnmower base case", summary)
    typer.echo(f"log written to {log}; inspect it with: sat-replay info {log}")
