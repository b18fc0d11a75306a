"""The planner registry: several installed versions of one name, NAME for the newest,
NAME@VERSION for a given one (a prefix of whole components), every version listed."""

from __future__ import annotations

from dataclasses import dataclass

import pytest

from sat_replay.planning import registry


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
    "demo@1": _factory("demo", "1.0.0"),
    "demo@1.2": _factory("demo", "1.2.0"),
    "demo@12": _factory("demo", "12.0.0rc"),
    "other": _factory("other", "0.3.1"),
}


@pytest.fixture(autouse=True)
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
def test_a_reference_picks_the_newest_matching_version(ref: str, version: str) -> None:
    info, factory = registry.get(ref)
    assert (info.name, info.version) == (ref.partition("@")[0], version)
    assert factory.version == version


@pytest.mark.parametrize("ref", ["demo@3", "demo@1.1", "demo@1.0.0.1", "nothing", "nothing@1"])
def test_a_version_not_installed_is_refused_naming_what_is(ref: str) -> None:
    with pytest.raises(registry.UnknownPlannerError) as err:
        registry.get(ref)
    message = str(err.value)
    assert f"'{ref}' is not installed" in message
    assert "demo@1.0.0, demo@1.2.0, demo@2.0.0, demo@12.0.0rc, other@0.3.1" in message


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
