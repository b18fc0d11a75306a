"""``sat-replay planners``: the installed planner plug-ins and their parameters."""

from __future__ import annotations

from dataclasses import asdict
from typing import TYPE_CHECKING, Any

import typer

from sat_replay.cli.app import app
from sat_replay.cli.json_output import json_text

if TYPE_CHECKING:
    from sat_replay.params import Params
    from sat_replay.planning.contract import PlannerFactory


def _params_type(factory: PlannerFactory) -> type[Params] | None:
    from sat_replay.params import Params

    found = getattr(factory, "Params", None)
    return found if isinstance(found, type) and issubclass(found, Params) else None


@app.command("planners")
def planners_command(
    as_json: bool = typer.Option(False, "--json", help="Print a JSON list."),
    with_params: bool = typer.Option(False, "--params", help="Also list each one's parameters."),
) -> None:
    """List the installed planners (name, version, description) and their parameters (name,
    type, default, unit, valid range, doc)."""
    from sat_replay.planning import registry

    installed = registry.installed()
    if as_json:
        rows: list[dict[str, Any]] = []
        for info, factory in installed:
            params_type = _params_type(factory)
            rows.append({**asdict(info), "params": params_type.describe() if params_type else []})
        typer.echo(json_text(rows))
        return
    from rich.console import Console
    from rich.table import Table

    from sat_replay.cli.params_table import params_table

    console = Console()
    table = Table("name", "version", "oracle", "parameters", "description")
    for info, factory in installed:
        params_type = _params_type(factory)
        count = str(len(params_type.specs())) if params_type else "-"
        table.add_row(
            info.name, info.version, "yes" if info.oracle else "", count, info.description
        )
    console.print(table)
    if not with_params:
        console.print("sat-replay planners --params lists each planner's parameters")
        return
    for info, factory in installed:
        params_type = _params_type(factory)
        if params_type is not None:
            console.print(params_table(f"{info.name}@{info.version}", params_type))
