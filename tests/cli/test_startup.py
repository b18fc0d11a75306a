"""What ``sat-replay`` imports to start, and ``--version``.

The commands a user types most (``--help``, ``info``, ``planners``, a command's ``--help``)
import none of the heavy libraries: each command imports its machinery when it runs, and
running a command registers only the module that declares it. This is a property of the import
graph, read from ``python -X importtime``; how long a start takes is measured by
``tools/bench_cli_startup.py``, not asserted here.
"""

from __future__ import annotations

import subprocess
import sys
from importlib.metadata import version
from pathlib import Path

import pytest

import sat_replay
from sat_replay.cli.app import COMMAND_MODULES, _register_commands, app, main
from tests.support.synthetic_mission import write_mission

HEAVY = (
    "casadi",
    "dask",
    "distributed",
    "rerun",
    "matplotlib",
    "pymavlink",
    "polars",
    "scipy",
    "highspy",
    "pulp",
    "pyulog",
    "pyproj",
    "numpy",
)
COMMANDS = {
    "help": ["--help"],
    "version": ["--version"],
    "info": ["info", "{log}"],
    "info-json": ["info", "{log}", "--json"],
    "planners": ["planners"],
    "planners-json": ["planners", "--json"],
    "planners-params": ["planners", "--params"],
    "simulate-help": ["simulate", "--help"],
    "import-help": ["import", "--help"],
    "campaign-help": ["campaign", "--help"],
}


@pytest.fixture(scope="module")
def sample_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("startup") / "sample.mcap"
    write_mission(path)  # the log tests' sample mission
    return path


# `python -m sat_replay ARGS`, then the names in sys.modules on the way out: -X importtime does
# not see a module loaded through importlib.import_module (entry points, the lazy factories).
RUN_AND_LIST = """
import runpy, sys
sys.argv = ["sat-replay", *sys.argv[1:]]
try:
    runpy.run_module("sat_replay", run_name="__main__", alter_sys=True)
finally:
    print("sys.modules:", *sorted(sys.modules), file=sys.stderr)
"""


def imported_modules(args: list[str]) -> set[str]:
    """Every module ``python -m sat_replay ARGS`` imports: the ``-X importtime`` list and what
    is in ``sys.modules`` when it exits."""
    proc = subprocess.run(
        [sys.executable, "-X", "importtime", "-c", RUN_AND_LIST, *args],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    lines = proc.stderr.splitlines()
    rows = [line.split("|") for line in lines if line.startswith("import time:")]
    at_exit = next(line for line in lines if line.startswith("sys.modules:")).split()[1:]
    return {row[-1].strip() for row in rows[1:]} | set(at_exit)  # rows[0] is the header


@pytest.mark.parametrize("args", COMMANDS.values(), ids=COMMANDS.keys())
def test_a_start_imports_no_heavy_module(args: list[str], sample_log: Path) -> None:
    modules = imported_modules([a.format(log=sample_log) for a in args])
    assert "sat_replay.cli.app" in modules, "the import list was not read"
    heavy = sorted({m for m in modules if m.split(".")[0] in HEAVY})
    assert heavy == [], f"sat-replay {' '.join(args)} imports {heavy}"


def test_a_command_registers_only_its_own_module(sample_log: Path) -> None:
    modules = imported_modules(["info", str(sample_log), "--json"])
    command_modules = sorted(m for m in modules if m.startswith("sat_replay.cli.") and "_comm" in m)
    assert command_modules == ["sat_replay.cli.log_commands"]


def test_the_command_table_names_the_module_declaring_each_command() -> None:
    _register_commands()
    declared = {c.name: c.callback.__module__ for c in app.registered_commands if c.callback}
    assert declared == {name: f"sat_replay.cli.{m}" for name, m in COMMAND_MODULES.items()}


def test_version_prints_the_installed_distributions_version(
    capsys: pytest.CaptureFixture[str],
) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["--version"])
    assert exit_info.value.code in (0, None)
    assert capsys.readouterr().out == f"sat-replay {version('sat-replay')}\n"
    assert sat_replay.__version__ == version("sat-replay")


def test_version_as_a_process_exits_0() -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "sat_replay", "--version"], capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == f"sat-replay {sat_replay.__version__}"
