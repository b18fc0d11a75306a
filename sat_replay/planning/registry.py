"""Planner registry: plug-ins found through the ``sat_replay.planners`` entry-point group.

``sat_replay`` never imports a planner module by name; everything goes through here, so a
user's own planner package replays against the same logs as the built-in ones.

A name may have several installed versions (one entry point each, e.g. ``sat`` and ``sat@1``
naming two factories that both call themselves ``sat``). ``NAME`` means the newest installed
version, ``NAME@VERSION`` a given one; VERSION may be a prefix of whole components (``sat@1``
matches 1.0.0 and 1.2.3, the newest of them is taken; ``sat@1.0`` matches 1.0.x).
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


def version_key(version: str) -> tuple[tuple[int, str], ...]:
    """Sort key of a dotted version: numeric components by value, others as text after them."""
    return tuple((int(p), "") if p.isdigit() else (-1, p) for p in version.split("."))


def matches(version: str, wanted: str) -> bool:
    """Whether ``version`` (e.g. 1.2.3) is ``wanted`` or starts with its whole components
    (1, 1.2); 12.0.0 does not match 1."""
    have, want = version.split("."), wanted.split(".")
    return have[: len(want)] == want


def _load_all() -> dict[tuple[str, str], tuple[PlannerInfo, PlannerFactory]]:
    found: dict[tuple[str, str], tuple[PlannerInfo, PlannerFactory]] = {}
    for ep in entry_points(group=GROUP):
        factory = ep.load()
        info = PlannerInfo(
            name=factory.name,
            version=factory.version,
            description=factory.description,
            oracle=bool(getattr(factory, "oracle", False)),
            entry_point=ep.value,
        )
        found[(info.name, info.version)] = (info, factory)
    return found


def _sorted(
    found: dict[tuple[str, str], tuple[PlannerInfo, PlannerFactory]],
) -> list[tuple[PlannerInfo, PlannerFactory]]:
    return sorted(found.values(), key=lambda pair: (pair[0].name, version_key(pair[0].version)))


def installed() -> list[tuple[PlannerInfo, PlannerFactory]]:
    """Every installed planner version with its factory, sorted by name, then version."""
    return _sorted(_load_all())


def available() -> list[PlannerInfo]:
    """Every installed planner version, sorted by name, then version."""
    return [info for info, _ in installed()]


def parse_ref(ref: str) -> tuple[str, str | None]:
    """``NAME`` or ``NAME@VERSION`` -> (name, version or None)."""
    name, _, version = ref.partition("@")
    return name, (version or None)


def get(ref: str) -> tuple[PlannerInfo, PlannerFactory]:
    """The planner factory for ``NAME[@VERSION]``: the newest installed version of NAME, or
    the newest whose version matches VERSION (see the module docstring)."""
    name, version = parse_ref(ref)
    ordered = _sorted(_load_all())
    known = [f"{i.name}@{i.version}" for i, _ in ordered]
    candidates = [
        pair
        for pair in ordered
        if pair[0].name == name and (version is None or matches(pair[0].version, version))
    ]
    if not candidates:
        raise UnknownPlannerError(name, version, known)
    return candidates[-1]
