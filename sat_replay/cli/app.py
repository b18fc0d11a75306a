"""The ``sat-replay`` application: one typer app; each command family lives in its own module
and registers itself here. Known errors become one line on stderr and exit code 2; a command
stopped by SIGINT, SIGTERM or SIGHUP exits with 128 + the signal's number (:mod:`sat_replay.stop`:
130, 143, 129).

Start-up is kept short: a command module imports only typer and what its help texts read, and
imports its machinery when the command runs; running a command registers only the module that
declares it (:data:`COMMAND_MODULES`), ``--help`` registers them all (tests/cli/test_startup.py
keeps both so).
"""

from __future__ import annotations

import contextlib
import importlib
import os
import sys
from typing import Annotated

import typer

import sat_replay
from sat_replay import stop
from sat_replay.errors import SatReplayError

app = typer.Typer(
    name="sat-replay",
    help="Plan, record and replay UAV search-and-track missions.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _print_version(value: bool) -> None:
    if value:
        typer.echo(f"sat-replay {sat_replay.__version__}")
        raise typer.Exit()


@app.callback()
def _options(
    version: Annotated[
        bool,
        typer.Option(
            "--version", callback=_print_version, is_eager=True, help="Print the version and exit."
        ),
    ] = False,
) -> None:
    """Plan, record and replay UAV search-and-track missions."""


COMMAND_MODULES: dict[str, str] = {
    "campaign": "campaign_commands",
    "import": "import_commands",
    "info": "log_commands",
    "doctor": "log_commands",
    "recover": "log_commands",
    "planners": "planner_commands",
    "record": "record_commands",
    "sim-vehicle": "record_commands",
    "replay": "replay_commands",
    "compare": "replay_commands",
    "check": "replay_commands",
    "scenarios": "scenario_commands",
    "simulate": "sim_commands",
    "demo": "sim_commands",
    "view": "view_commands",
}
"""The module of :mod:`sat_replay.cli` that declares each command. A command missing here
still runs: its name is unknown, so every module is registered."""


def _register_command(argv: list[str]) -> None:
    """Register the module of the command ``argv`` names, or every module when it names none
    (``--help``) or one not in :data:`COMMAND_MODULES`. The app's own options take no values,
    so the command is the first argument that is not an option."""
    name = next((arg for arg in argv if not arg.startswith("-")), None)
    module = COMMAND_MODULES.get(name or "")
    if module is None:
        _register_commands()
    else:
        importlib.import_module(f"sat_replay.cli.{module}")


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
    _register_command(sys.argv[1:] if argv is None else argv)
    stop.reset()
    stop.install()
    try:
        code = _run(argv)
    finally:
        stop.uninstall()
    if stop.requested():
        print(f"sat-replay: stopped by {stop.signal_name()}", file=sys.stderr)
        code = stop.exit_code()
        if argv is None:  # the program itself, not a caller in this process: exit at once
            _exit_now(code)
    sys.exit(code)


def _exit_now(code: int | None) -> None:
    """Exit without the interpreter's teardown, which frees the solvers' expression graphs
    for most of a second; every output is closed by now, only the streams need flushing."""
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(OSError, ValueError):
            stream.flush()
    os._exit(code or 0)


def _run(argv: list[str] | None) -> int | str | None:
    try:
        app(args=argv, standalone_mode=True)
    except SatReplayError as exc:
        print(f"sat-replay: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except SystemExit as exc:
        return exc.code
    return 0
