"""Planner registry: plug-ins found through the ``sat_replay.planners`` entry-point group.

``sat_replay`` never imports a planner module by name; everything goes through here, so a
user's own planner package replays against the same logs as the built-in ones.

An entry point is named after its planner (``sat = "planners.sat.factory:SAT"``), and a further
installed version of it after the planner and a ``-v`` suffix (``sat-v1``): :func:`get` loads
only the entry points of the name it is asked for, :func:`installed` loads them all. ``NAME``
means the newest installed version, ``NAME@VERSION`` a given one; VERSION may be a prefix of
whole components (``sat@1`` matches 1.0.0 and 1.2.3, the newest of them is taken; ``sat@1.0``
matches 1.0.x).
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib.metadata import EntryPoint, entry_points

from sat_replay.errors import PlannerError
from sat_replay.planning.contract import PlannerFactory

GROUP = "sat_replay.planners"
VERSION_SUFFIX = "-v"
"""``NAME-vSUFFIX``: the entry point of a further installed version of planner NAME."""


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


def version_key(version: str) -> tuple[tuple[int, str], ...]:
    """Sort key of a dotted version: numeric components by value, others as text after them."""
    return tuple((int(p), "") if p.isdigit() else (-1, p) for p in version.split("."))


def matches(version: str, wanted: str) -> bool:
    """Whether ``version`` (e.g. 1.2.3) is ``wanted`` or starts with its whole components
    (1, 1.2); 12.0.0 does not match 1."""
    have, want = version.split("."), wanted.split(".")
    return have[: len(want)] == want


def planner_name(ep: EntryPoint) -> str:
    """The planner an entry point declares: its name without a ``-vSUFFIX``."""
    name, sep, _ = ep.name.rpartition(VERSION_SUFFIX)
    return name if sep and name else ep.name


def _load(ep: EntryPoint) -> tuple[PlannerInfo, PlannerFactory]:
    factory = ep.load()
    name = getattr(factory, "name", None)
    if name != planner_name(ep):
        raise PlannerEntryPointError(
            f"entry point {ep.name!r} = {ep.value!r} (group {GROUP}) names planner {name!r}; "
            f"an entry point takes its planner's name (and {VERSION_SUFFIX}SUFFIX for a "
            "further version)"
        )
    info = PlannerInfo(
        name=factory.name,
        version=factory.version,
        description=factory.description,
        oracle=bool(getattr(factory, "oracle", False)),
        entry_point=ep.value,
    )
    return info, factory


def _sorted(
    pairs: list[tuple[PlannerInfo, PlannerFactory]],
) -> list[tuple[PlannerInfo, PlannerFactory]]:
    unique = {(info.name, info.version): (info, f) for info, f in pairs}
    return sorted(unique.values(), key=lambda p: (p[0].name, version_key(p[0].version)))


def installed() -> list[tuple[PlannerInfo, PlannerFactory]]:
    """Every installed planner version with its factory, sorted by name, then version."""
    return _sorted([_load(ep) for ep in entry_points(group=GROUP)])


def available() -> list[PlannerInfo]:
    """Every installed planner version, sorted by name, then version."""
    return [info for info, _ in installed()]


def parse_ref(ref: str) -> tuple[str, str | None]:
    """``NAME`` or ``NAME@VERSION`` -> (name, version or None)."""
    name, _, version = ref.partition("@")
    return name, (version or None)


def get(ref: str) -> tuple[PlannerInfo, PlannerFactory]:
    """The planner factory for ``NAME[@VERSION]``: the newest installed version of NAME, or
    the newest whose version matches VERSION, loading only NAME's entry points; refuses a name
    or a version that is not installed (and then lists what is)."""
    name, version = parse_ref(ref)
    own = [ep for ep in entry_points(group=GROUP) if planner_name(ep) == name]
    candidates = [
        pair
        for pair in _sorted([_load(ep) for ep in own])
        if version is None or matches(pair[0].version, version)
    ]
    if not candidates:
        known = [f"{i.name}@{i.version}" for i in available()]
        raise UnknownPlannerError(name, version, known)
    return candidates[-1]
