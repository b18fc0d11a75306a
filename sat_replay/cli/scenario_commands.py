"""``sat-replay scenarios``: the scenarios and their parameters."""

from __future__ import annotations

import typer

from sat_replay.cli.app import app
from sat_replay.cli.json_output import json_text


@app.command("scenarios")
def scenarios_command(
    as_json: bool = typer.Option(False, "--json", help="Print a JSON list."),
) -> None:
    """List the scenarios with their parameters (name, type, default, unit, valid range, doc),
    which ``--set key=value`` changes."""
    from sat_replay.scenarios import NAMES, get_scenario

    scenarios = [get_scenario(name) for name in NAMES]
    if as_json:
        rows = [
            {
                "name": s.name,
                "description": s.description,
                "default_planner": s.default_planner,
                "params": s.params_type.describe(),
            }
            for s in scenarios
        ]
        typer.echo(json_text(rows))
        return
    from rich.console import Console

    from sat_replay.cli.params_table import params_table

    console = Console()
    for s in scenarios:
        title = f"{s.name}: {s.description} (default planner: {s.default_planner})"
        console.print(params_table(title, s.params_type))
