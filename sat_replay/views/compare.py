"""Comparing missions in one recording: an entity root per log, and what differs between them.

Each log goes under its own root (``/a``, ``/b``, ... or the names given), all on the shared
``mission_time`` timeline, so a replay and its original (or two planners on the same scenario
and seed) play in lockstep side by side (the layout is in :mod:`sat_replay.views.blueprint`).
"""

from __future__ import annotations

import string
from collections.abc import Sequence

from sat_replay.errors import SatReplayError
from sat_replay.types import MissionConfig
from sat_replay.views.entities import safe_part


class RootNameError(SatReplayError):
    """Names for the missions of a comparison that cannot be used."""


def _letters(index: int) -> str:
    """a, b, ..., z, aa, ab, ... for 0, 1, ..."""
    out = ""
    index += 1
    while index:
        index, rem = divmod(index - 1, 26)
        out = string.ascii_lowercase[rem] + out
    return out


def mission_roots(count: int, names: Sequence[str] | None = None) -> list[str]:
    """Entity roots for ``count`` missions: ``[""]`` for one unnamed mission, else ``/<name>``
    for each given name (made safe for an entity path), else ``/a``, ``/b``, ...

    Raises RootNameError when the number of names differs from ``count`` or two names collide.
    """
    if count < 1:
        raise RootNameError("at least one mission log is needed")
    if names is None or len(names) == 0:
        return [""] if count == 1 else [f"/{_letters(i)}" for i in range(count)]
    if len(names) != count:
        raise RootNameError(f"{len(names)} names given for {count} logs; give one name per log")
    parts = [safe_part(n) for n in names]
    if len(set(parts)) != len(parts):
        raise RootNameError(f"names must differ (as entity paths they are {parts})")
    return [f"/{p}" for p in parts]


def comparison_notes(configs: Sequence[MissionConfig]) -> list[str]:
    """What differs between the missions' configurations (scenario, seed, parameters,
    planner), one line each; empty when they are the same mission with the same planner."""
    if len(configs) < 2:
        return []
    first = configs[0]
    notes = []
    for i, c in enumerate(configs[1:], start=1):
        if (c.scenario, c.seed) != (first.scenario, first.seed):
            notes.append(
                f"log {i + 1} is scenario {c.scenario} seed {c.seed}, log 1 is "
                f"{first.scenario} seed {first.seed}: not the same mission"
            )
        changed = sorted(
            k for k in set(c.params) | set(first.params) if c.params.get(k) != first.params.get(k)
        )
        if changed:
            notes.append(f"log {i + 1} differs from log 1 in parameters {changed}")
        if (c.planner, c.planner_version) != (first.planner, first.planner_version):
            notes.append(
                f"log {i + 1} planner {c.planner} {c.planner_version}, log 1 "
                f"{first.planner} {first.planner_version}"
            )
    return notes
