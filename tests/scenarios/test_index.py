"""The scenario index: light to read, and in step with the scenario modules."""

from __future__ import annotations

import subprocess
import sys

import pytest

from sat_replay import scenarios
from sat_replay.errors import ScenarioError


@pytest.mark.parametrize("name", scenarios.NAMES)
def test_each_name_is_the_scenario_its_module_defines(name: str) -> None:
    assert scenarios.get_scenario(name).name == name
    assert scenarios.SCENARIOS[name] is scenarios.get_scenario(name)


def test_every_scenario_module_is_indexed() -> None:
    from importlib.resources import files

    modules = {
        p.name.removesuffix(".py")
        for p in files(scenarios).iterdir()
        if p.name.endswith(".py") and "SCENARIO = Scenario(" in p.read_text(encoding="utf-8")
    }
    assert modules == set(scenarios.MODULES.values())
    assert list(scenarios.NAMES) == sorted(scenarios.SCENARIOS)


def test_an_unknown_scenario_names_the_known_ones() -> None:
    with pytest.raises(ScenarioError, match=r"unknown scenario 'nope' \(known: boat, ny-alesund"):
        scenarios.get_scenario("nope")


def test_reading_the_names_imports_no_scenario() -> None:
    code = (
        "import sys; from sat_replay.scenarios import NAMES; "
        "print(NAMES, [m for m in sys.modules if m.startswith('sat_replay.scenarios.')"
        " or m == 'numpy'])"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip().endswith("[]"), out.stdout
