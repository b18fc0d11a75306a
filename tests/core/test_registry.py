"""The planner registry: an entry point is named after its planner (NAME-vSUFFIX for a further
version), `get` loads only the ones of the name asked for, listing loads no planner
implementation, a planner class named directly by an entry point (the way a third-party package
may still do it) works the same; several installed versions of one name, NAME for the newest,
NAME@VERSION for a given one (a prefix of whole components), every version listed."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import dataclass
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
        [
            "planners.base",
            "planners.sat",
            "planners.sat.factory",
            "planners.sat.params",
            "planners.sat.params2",
        ]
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
    info, factory = registry.get("lawnmower@1.1")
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
    with pytest.raises(registry.UnknownPlannerError, match=r"installed: lawnmower@1\.1\.0, loop@"):
        registry.get(ref)


# --- several versions of one name ----------------------------------------------------------
@dataclass(frozen=True)
class FakeEntryPoint:
    name: str
    value: str
    factory: type

    def load(self) -> type:
        return self.factory


def _factory(name: str, version: str) -> type:
    fields = {"name": name, "version": version, "description": "", "oracle": False}
    return type(f"Fake_{version}", (), fields)


FACTORIES = {
    "demo": _factory("demo", "2.0.0"),
    "demo-v1": _factory("demo", "1.0.0"),
    "demo-v1.2": _factory("demo", "1.2.0"),
    "demo-v12": _factory("demo", "12.0.0rc"),
    "other": _factory("other", "0.3.1"),
}


@pytest.fixture
def fake_entry_points(monkeypatch: pytest.MonkeyPatch) -> None:
    eps = [FakeEntryPoint(k, f"fake:{k}", f) for k, f in FACTORIES.items()]
    monkeypatch.setattr(registry, "entry_points", lambda group: eps)


@pytest.mark.parametrize(
    ("ref", "version"),
    [
        ("demo", "12.0.0rc"),
        ("demo@2", "2.0.0"),
        ("demo@2.0.0", "2.0.0"),
        ("demo@1", "1.2.0"),
        ("demo@1.0", "1.0.0"),
        ("demo@1.0.0", "1.0.0"),
        ("demo@12", "12.0.0rc"),
        ("other@0.3", "0.3.1"),
    ],
)
@pytest.mark.usefixtures("fake_entry_points")
def test_a_reference_picks_the_newest_matching_version(ref: str, version: str) -> None:
    info, factory = registry.get(ref)
    assert (info.name, info.version) == (ref.partition("@")[0], version)
    assert factory.version == version


@pytest.mark.parametrize("ref", ["demo@3", "demo@1.1", "demo@1.0.0.1", "nothing", "nothing@1"])
@pytest.mark.usefixtures("fake_entry_points")
def test_a_version_not_installed_is_refused_naming_what_is(ref: str) -> None:
    with pytest.raises(registry.UnknownPlannerError) as err:
        registry.get(ref)
    message = str(err.value)
    assert f"'{ref}' is not installed" in message
    assert "demo@1.0.0, demo@1.2.0, demo@2.0.0, demo@12.0.0rc, other@0.3.1" in message


@pytest.mark.usefixtures("fake_entry_points")
def test_every_version_is_listed_in_order() -> None:
    listed = [(i.name, i.version) for i in registry.available()]
    assert listed == [
        ("demo", "1.0.0"),
        ("demo", "1.2.0"),
        ("demo", "2.0.0"),
        ("demo", "12.0.0rc"),
        ("other", "0.3.1"),
    ]


def test_whole_components_match_and_12_is_not_1() -> None:
    assert registry.matches("1.2.3", "1") and registry.matches("1.2.3", "1.2")
    assert not registry.matches("12.0.0", "1") and not registry.matches("1.2", "1.2.3")
