"""``sat-replay planners``: the installed planner plug-ins."""

from __future__ import annotations

from dataclasses import asdict

import typer
from rich.console import Console
from rich.table import Table

from sat_replay.cli.app import app
from sat_replay.cli.json_output import json_text
from sat_replay.planning import registry


@app.command("planners")
def planners_command(
    as_json: bool = typer.Option(False, "--json", help="Print a JSON list."),
) -> None:
    """List the installed planners (name, version, description)."""
    infos = registry.available()
    if as_json:
        typer.echo(json_text([asdict(i) for i in infos]))
        return
    table = Table("name", "version", "oracle", "description")
    for info in infos:
        table.add_row(info.name, info.version, "yes" if info.oracle else "", info.description)
    Console().print(table)
