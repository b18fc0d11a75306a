"""Planner registry: plug-ins found through the ``sat_replay.planners`` entry-point group.

``sat_replay`` never imports a planner module by name; everything goes through here, so a
user's own planner package replays against the same logs as the built-in ones. An entry point
is named after its planner (``sat = "planners.sat.factory:SAT"``): :func:`get` loads only the
entry point it is asked for, :func:`installed` loads them all.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib.metadata import EntryPoint, entry_points

from sat_replay.errors import PlannerError
from sat_replay.planning.contract import PlannerFactory

GROUP = "sat_replay.planners"


class UnknownPlannerError(PlannerError):
    """A planner name, or a version of it, that is not installed."""

    def __init__(self, name: str, version: str | None, known: list[str]) -> None:
        wanted = f"{name}@{version}" if version else name
        super().__init__(
            f"planner {wanted!r} is not installed (installed: {', '.join(known) or 'none'})"
        )


class PlannerEntryPointError(PlannerError):
    """An entry point whose factory is not named after it."""


@dataclass(frozen=True)
class PlannerInfo:
    name: str
    version: str
    description: str
    oracle: bool
    entry_point: str


def _load(ep: EntryPoint) -> tuple[PlannerInfo, PlannerFactory]:
    factory = ep.load()
    name = getattr(factory, "name", None)
    if name != ep.name:
        raise PlannerEntryPointError(
            f"entry point {ep.name!r} = {ep.value!r} (group {GROUP}) names planner {name!r}; "
            "an entry point takes its planner's name"
        )
    info = PlannerInfo(
        name=factory.name,
        version=factory.version,
        description=factory.description,
        oracle=bool(getattr(factory, "oracle", False)),
        entry_point=ep.value,
    )
    return info, factory


def installed() -> list[tuple[PlannerInfo, PlannerFactory]]:
    """Every installed planner with its factory, sorted by name."""
    found = {ep.name: ep for ep in entry_points(group=GROUP)}
    return [_load(found[name]) for name in sorted(found)]


def available() -> list[PlannerInfo]:
    """Every installed planner, sorted by name."""
    return [info for info, _ in installed()]


def parse_ref(ref: str) -> tuple[str, str | None]:
    """``NAME`` or ``NAME@VERSION`` -> (name, version or None)."""
    name, _, version = ref.partition("@")
    return name, (version or None)


def get(ref: str) -> tuple[PlannerInfo, PlannerFactory]:
    """The planner factory for ``NAME[@VERSION]``, loading only its own entry point; refuses
    a name or a version that is not installed (and then lists what is)."""
    name, version = parse_ref(ref)
    found = [ep for ep in entry_points(group=GROUP) if ep.name == name]
    if found:
        info, factory = _load(found[-1])
        if version is None or version == info.version:
            return info, factory
    known = [f"{i.name}@{i.version}" for i in available()]
    raise UnknownPlannerError(name, version, known)
