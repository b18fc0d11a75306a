"""The ``sat-replay`` application: one typer app; each command family lives in its own module
and registers itself here. Known errors become one line on stderr and exit code 2."""

from __future__ import annotations

import os
import sys

import typer

from sat_replay.errors import SatReplayError

app = typer.Typer(
    name="sat-replay",
    help="Plan, record and replay UAV search-and-track missions.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _register_commands() -> None:
    # Imported for their side effect of adding commands to `app`.
    from sat_replay.cli import (  # noqa: F401
        campaign_commands,
        estimate_commands,
        import_commands,
        log_commands,
        planner_commands,
        record_commands,
        replay_commands,
        scenario_commands,
        sim_commands,
        view_commands,
    )


def main(argv: list[str] | None = None) -> None:
    os.environ.setdefault("RERUN_ANALYTICS", "0")  # never phone home from the tool
    _register_commands()
    try:
        app(args=argv, standalone_mode=True)
    except SatReplayError as exc:
        print(f"sat-replay: error: {exc}", file=sys.stderr)
        sys.exit(exc.exit_code)
