"""The planner registry: an entry point is named after its planner, `get` loads only the one
asked for, listing loads no planner implementation, and a planner class named directly by an
entry point (the way a third-party package may still do it) works the same."""

from __future__ import annotations

import subprocess
import sys
from importlib.metadata import EntryPoint

import numpy as np
import pytest

from planners.baselines.factories import LAWNMOWER
from planners.baselines.lawnmower import LawnmowerPlanner
from sat_replay.planning import registry
from sat_replay.planning.contract import LazyFactory, Planner


def _only(*eps: EntryPoint) -> object:
    def entry_points(group: str) -> list[EntryPoint]:
        assert group == registry.GROUP
        return list(eps)

    return entry_points


def _ep(name: str, value: str) -> EntryPoint:
    return EntryPoint(name=name, value=value, group=registry.GROUP)


def test_get_loads_only_its_entry_point_and_not_the_planner() -> None:
    code = (
        "import sys; from sat_replay.planning import registry; registry.get('sat'); "
        "print(sorted(m for m in sys.modules if m.startswith('planners.')))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    loaded = out.stdout.strip()
    assert loaded == str(
        ["planners.base", "planners.sat", "planners.sat.factory", "planners.sat.params"]
    )


def test_installed_lists_light_factories() -> None:
    code = (
        "import sys; from sat_replay.planning import registry; registry.installed(); "
        "print([m for m in sys.modules if m.endswith('.planner') or m.split('.')[0] in "
        "('numpy', 'casadi', 'scipy', 'highspy', 'pulp')])"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_a_lazy_factory_builds_its_planner() -> None:
    info, factory = registry.get("lawnmower@1.0.0")
    assert factory is LAWNMOWER and isinstance(factory, LazyFactory)
    planner = factory(factory.Params(), np.random.default_rng(0))
    assert isinstance(planner, LawnmowerPlanner) and isinstance(planner, Planner)
    assert (planner.name, planner.version, planner.description, planner.oracle) == (
        info.name,
        info.version,
        info.description,
        info.oracle,
    )


def test_a_planner_class_named_directly_still_works(monkeypatch: pytest.MonkeyPatch) -> None:
    value = "planners.baselines.lawnmower:LawnmowerPlanner"
    monkeypatch.setattr(registry, "entry_points", _only(_ep("lawnmower", value)))
    info, factory = registry.get("lawnmower")
    assert factory is LawnmowerPlanner and info.entry_point == value
    assert isinstance(factory(factory.Params(), np.random.default_rng(0)), LawnmowerPlanner)
    assert [i.name for i in registry.available()] == ["lawnmower"]


def test_an_entry_point_not_named_after_its_planner_is_refused(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    ep = _ep("mower", "planners.baselines.factories:LAWNMOWER")
    monkeypatch.setattr(registry, "entry_points", _only(ep))
    with pytest.raises(
        registry.PlannerEntryPointError, match=r"'mower'.*names planner 'lawnmower'"
    ):
        registry.get("mower")


@pytest.mark.parametrize("ref", ["nope", "lawnmower@9.9.9"])
def test_an_unknown_name_or_version_lists_what_is_installed(ref: str) -> None:
    with pytest.raises(registry.UnknownPlannerError, match=r"installed: lawnmower@1\.0\.0, loop@"):
        registry.get(ref)
