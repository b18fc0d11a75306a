"""``sat-replay simulate`` and ``sat-replay demo``."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

import typer

from sat_replay.cli.app import app
from sat_replay.cli.json_output import json_text
from sat_replay.scenarios import NAMES as SCENARIO_NAMES

if TYPE_CHECKING:
    from rich.progress import Progress

    from sat_replay.mission.run import PreparedMission


def mission_progress(quiet: bool) -> Progress:
    """A progress bar in mission seconds on stderr, shown only in a terminal and not when
    ``quiet`` (``--json``)."""
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    return Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        TextColumn("{task.completed:.0f}/{task.total:.0f} s"),
        TimeElapsedColumn(),
        console=Console(stderr=True),
        disable=quiet or not sys.stderr.isatty(),
        transient=True,
    )


def run_with_progress(mission: PreparedMission, out: Path | None, quiet: bool) -> dict[str, Any]:
    from sat_replay.mission.run import run_prepared

    duration = mission.world.duration_s
    with mission_progress(quiet) as progress:
        task = progress.add_task(
            f"{mission.config.scenario} / {mission.config.planner}", total=duration
        )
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
    from rich.console import Console
    from rich.table import Table

    table = Table(title=title, show_header=False)
    for key, value in summary.items():
        if value in ([], None) and key in ("notes", "rrd", "log"):
            continue
        table.add_row(key, f"{value:.4g}" if isinstance(value, float) else str(value))
    Console().print(table)


@app.command("simulate")
def simulate_command(
    scenario: str = typer.Argument(..., help=f"One of: {', '.join(SCENARIO_NAMES)}."),
    planner: str | None = typer.Option(None, "--planner", help="Planner NAME[@VERSION]."),
    seed: int = typer.Option(0, "--seed", help="World seed (same seed, same log)."),
    duration: float | None = typer.Option(None, "--duration", help="Mission length in s."),
    set_: list[str] = typer.Option([], "--set", help="Scenario parameter key=value."),
    planner_param: list[str] = typer.Option([], "--planner-param", help="Planner key=value."),
    out: Path = typer.Option(..., "--out", help="Mission log to write (.mcap)."),
    rrd: Path | None = typer.Option(None, "--rrd", help="Also write a Rerun recording (.rrd)."),
    as_json: bool = typer.Option(False, "--json", help="Print the summary as JSON."),
) -> None:
    """Fly a simulated mission with a planner and record it to an MCAP mission log."""
    from sat_replay.cli.options import check_mission_options
    from sat_replay.outputs import check_output
    from sat_replay.views.rrd_path import check_rrd_path

    check_mission_options(seed, duration)
    check_output(out, what="--out")
    if rrd is not None:
        check_rrd_path(rrd, [out])

    from sat_replay.mission.run import prepare
    from sat_replay.scenarios.base import parse_assignments

    mission = prepare(
        scenario,
        planner,
        seed,
        parse_assignments(set_),
        parse_assignments(planner_param),
        duration,
    )
    summary = run_with_progress(mission, out, quiet=as_json)
    if rrd is not None:
        from sat_replay.views.recording import write_recording

        write_recording([out], rrd)
        summary["rrd"] = str(rrd)
    if as_json:
        typer.echo(json_text(summary))
    else:
        print_summary(f"mission {scenario} with {mission.config.planner}", summary)


DEMO_RECORDED = "lawnmower"
DEMO_CANDIDATE = "sat"


@app.command("demo")
def demo_command(
    out_dir: Path = typer.Option(Path("out"), "--out-dir", help="Where the demo writes its files."),
    duration: float = typer.Option(600.0, "--duration", help="Mission length in s."),
    candidate: str = typer.Option(DEMO_CANDIDATE, "--candidate", help="Planner to replay with."),
) -> None:
    """The main job on embedded defaults: fly a ``sat`` mission (Table 5.1) with the lawnmower
    base case, replay it closed-loop with the search-and-track planner on the same world, print
    the comparison and write a Rerun recording of both side by side."""
    from sat_replay.cli.options import check_mission_options
    from sat_replay.outputs import check_output_dir

    check_mission_options(1, duration)
    check_output_dir(out_dir, what="--out-dir")
    name = _installed_planner(candidate)

    from rich.console import Console

    from sat_replay.cli.replay_commands import transposed_table
    from sat_replay.mission.run import prepare
    from sat_replay.replay.compare import compare_missions
    from sat_replay.replay.engine import replay
    from sat_replay.views.recording import write_recording

    out_dir.mkdir(parents=True, exist_ok=True)
    recorded = out_dir / f"demo-{DEMO_RECORDED}.mcap"
    replayed = out_dir / f"demo-{name}{'-replayed' * (name == DEMO_RECORDED)}.mcap"
    rrd = out_dir / "demo.rrd"
    mission = prepare("sat", DEMO_RECORDED, 1, {}, {}, duration)
    print_summary(
        f"1. simulated: sat mission with {DEMO_RECORDED}",
        run_with_progress(mission, recorded, False),
    )
    result = replay(recorded, candidate, replayed, mode="closed")
    print_summary(f"2. closed-loop replay of the same world with {candidate}", result.summary())
    frame = compare_missions([recorded, replayed])
    Console().print(transposed_table("3. comparison", frame))
    write_recording([recorded, replayed], rrd, names=[DEMO_RECORDED, name])
    typer.echo(f"logs: {recorded}, {replayed}; inspect with: sat-replay info {recorded}")
    typer.echo(f"Rerun recording of both side by side: {rrd}; open it with: rerun {rrd}")


def _installed_planner(ref: str) -> str:
    """The name of the installed planner ``ref`` (NAME[@VERSION]); PlannerError when none."""
    from sat_replay.errors import PlannerError
    from sat_replay.planning import registry

    try:
        info, _ = registry.get(ref)
    except registry.UnknownPlannerError as exc:
        raise PlannerError(f"--candidate: {exc}") from None
    return info.name
