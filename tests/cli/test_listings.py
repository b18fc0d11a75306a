"""``sat-replay planners`` and ``sat-replay scenarios``: each one's parameters with type,
default, unit, valid range and doc."""

from __future__ import annotations

import json
import subprocess
import sys

from sat_replay.planning import registry
from sat_replay.scenarios import SCENARIOS

FIELDS = {"name", "type", "default", "unit", "valid", "doc"}


def _cli(*args: str) -> str:
    proc = subprocess.run(
        [sys.executable, "-m", "sat_replay", *args], capture_output=True, text=True, check=True
    )
    return proc.stdout


def test_planners_json_lists_every_parameter() -> None:
    listed = json.loads(_cli("planners", "--json"))
    assert [(r["name"], r["version"]) for r in listed] == [
        (i.name, i.version) for i in registry.available()
    ]
    rows = {f"{row['name']}@{row['version']}": row for row in listed}
    sat = {p["name"]: p for p in rows["sat@1.0.0"]["params"]}
    assert set(sat["time_budget_s"]) >= FIELDS
    assert sat["time_budget_s"]["unit"] == "s" and sat["time_budget_s"]["default"] == 3.0
    assert sat["time_budget_s"]["valid"] == "in (0, 600] s"
    solver = next(p for p in rows["visitation@1.0.0"]["params"] if p["name"] == "solver")
    assert solver["choices"] == ["highs", "cbc"]


def test_planners_params_prints_a_table_per_planner() -> None:
    out = _cli("planners", "--params")
    assert "time_budget_s" in out and "give_up_s" in out and "lane_spacing_m" in out


def test_scenarios_lists_every_parameter() -> None:
    rows = {row["name"]: row for row in json.loads(_cli("scenarios", "--json"))}
    assert set(rows) == set(SCENARIOS)
    area_x = next(p for p in rows["sat"]["params"] if p["name"] == "area_x")
    assert area_x["valid"] == "in [1000, 2200] m" and (area_x["min"], area_x["max"]) == (1000, 2200)
    uavs = next(p for p in rows["boat"]["params"] if p["name"] == "uavs")
    assert uavs["choices"] == [1, 3] and uavs["type"] == "int"
    out = _cli("scenarios")
    assert "ny-alesund" in out and "fifth_at_s" in out
