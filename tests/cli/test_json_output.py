"""``--json`` prints strict JSON: non-finite numbers become null."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from sat_replay.cli.json_output import json_text, strict


def _refuse(constant: str) -> None:
    raise ValueError(f"non-standard JSON constant {constant}")


def test_non_finite_floats_become_null_at_any_depth() -> None:
    value = {"a": math.nan, "b": [1.0, math.inf, {"c": -math.inf}], "d": (2, "x")}
    assert strict(value) == {"a": None, "b": [1.0, None, {"c": None}], "d": [2, "x"]}
    assert json.loads(json_text(value), parse_constant=_refuse)["b"] == [1.0, None, {"c": None}]


@pytest.mark.slow
def test_simulate_json_with_no_track_is_strict_json(tmp_path: Path) -> None:
    # 20 s of the sat scenario: nothing is found yet, so the mean uncertainty is undefined.
    command = ["simulate", "sat", "--planner", "lawnmower", "--duration", "20"]
    proc = subprocess.run(
        [sys.executable, "-m", "sat_replay", *command, "--out", str(tmp_path / "m.mcap"), "--json"],
        capture_output=True,
        text=True,
        check=True,
    )
    summary = json.loads(proc.stdout, parse_constant=_refuse)
    assert summary["mean_position_uncertainty_m2"] is None
