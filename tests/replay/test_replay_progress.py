"""``replay`` shows progress like ``simulate``: on stderr, only in a terminal, not with --json."""

from __future__ import annotations

import os
import pty
import subprocess
import sys
from pathlib import Path

import pytest

from tests.support.paths import LOGS


def _replay_stderr(tmp_path: Path, *extra: str) -> str:
    """The stderr of a replay whose stderr is a terminal (a pseudo-terminal)."""
    primary, secondary = pty.openpty()
    args = [sys.executable, "-m", "sat_replay", "replay", str(LOGS / "golden-sat-random.mcap")]
    args += ["--planner", "random", "--mode", "open", "--out", str(tmp_path / "out.mcap")]
    env = {**os.environ, "COLUMNS": "120", "TERM": "xterm"}
    proc = subprocess.Popen([*args, *extra], stdout=subprocess.DEVNULL, stderr=secondary, env=env)
    os.close(secondary)
    chunks = []
    while True:
        try:
            data = os.read(primary, 65536)
        except OSError:  # the terminal closed with the process
            break
        if not data:
            break
        chunks.append(data)
    os.close(primary)
    assert proc.wait(timeout=120) == 0
    return b"".join(chunks).decode(errors="replace")


@pytest.mark.slow
def test_replay_shows_progress_in_a_terminal_and_not_with_json(tmp_path: Path) -> None:
    shown = _replay_stderr(tmp_path)
    assert "replay golden-sat-random.mcap / random" in shown and "/180 s" in shown
    assert "replay golden-sat-random" not in _replay_stderr(tmp_path, "--json")
