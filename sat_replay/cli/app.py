"""The ``sat-replay`` application: one typer app; each command family lives in its own module
and registers itself here. Known errors become one line on stderr and exit code 2; a command
stopped by SIGINT, SIGTERM or SIGHUP exits with 128 + the signal's number (:mod:`sat_replay.stop`:
130, 143, 129)."""

from __future__ import annotations

import contextlib
import os
import sys

import typer

from sat_replay import stop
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
