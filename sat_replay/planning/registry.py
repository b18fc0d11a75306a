"""Planner registry: plug-ins found through the ``sat_replay.planners`` entry-point group.

``sat_replay`` never imports a planner module by name; everything goes through here, so a
user's own planner package replays against the same logs as the built-in ones.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib.metadata import entry_points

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


@dataclass(frozen=True)
class PlannerInfo:
    name: str
    version: str
    description: str
    oracle: bool
    entry_point: str


def _load_all() -> dict[str, tuple[PlannerInfo, PlannerFactory]]:
    found: dict[str, tuple[PlannerInfo, PlannerFactory]] = {}
    for ep in entry_points(group=GROUP):
        factory = ep.load()
        info = PlannerInfo(
            name=factory.name,
            version=factory.version,
            description=factory.description,
            oracle=bool(getattr(factory, "oracle", False)),
            entry_point=ep.value,
        )
        found[info.name] = (info, factory)
    return found


def installed() -> list[tuple[PlannerInfo, PlannerFactory]]:
    """Every installed planner with its factory, sorted by name."""
    return sorted(_load_all().values(), key=lambda pair: pair[0].name)


def available() -> list[PlannerInfo]:
    """Every installed planner, sorted by name."""
    return [info for info, _ in installed()]


def parse_ref(ref: str) -> tuple[str, str | None]:
    """``NAME`` or ``NAME@VERSION`` -> (name, version or None)."""
    name, _, version = ref.partition("@")
    return name, (version or None)


def get(ref: str) -> tuple[PlannerInfo, PlannerFactory]:
    """The planner factory for ``NAME[@VERSION]``; refuses a version that is not installed."""
    name, version = parse_ref(ref)
    found = _load_all()
    known = [f"{i.name}@{i.version}" for i, _ in sorted(found.values(), key=lambda p: p[0].name)]
    if name not in found:
        raise UnknownPlannerError(name, version, known)
    info, factory = found[name]
    if version is not None and version != info.version:
        raise UnknownPlannerError(name, version, known)
    return info, factory
