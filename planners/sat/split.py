"""The best split of objects among several UAVs, each UAV's share ordered on its own.

Given, for any UAV u and any subset S of the objects, the best sequence of S for u and its cost
(a pair compared lexicographically, ties of the first to a relative ``TIE_REL``), the split of
all objects among the UAVs (each object to exactly one UAV, a UAV may get none) minimising the
summed costs is found by dynamic programming over subsets: the UAVs one after the other, every
subset of the objects against every sub-subset given to the next UAV (3^n pairs per UAV).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

T = TypeVar("T")

TIE_REL = 1e-9


def better(a: tuple[float, float], b: tuple[float, float]) -> bool:
    """``a`` lexicographically smaller than ``b``, the first terms' ties to TIE_REL."""
    tol = TIE_REL * max(1.0, abs(b[0]))
    return a[0] < b[0] - tol or (a[0] <= b[0] + tol and a[1] < b[1])


def best_split(
    n_uavs: int,
    n_objects: int,
    order: Callable[[int, list[int]], T],
    cost: Callable[[T], tuple[float, float]],
) -> list[T]:
    """One sequence per UAV: ``order(u, members)`` the best sequence of the objects ``members``
    for UAV u (called once per UAV and subset, the empty one included), ``cost`` its cost."""
    full = (1 << n_objects) - 1
    members = [[i for i in range(n_objects) if mask >> i & 1] for mask in range(full + 1)]
    best = [[order(u, members[mask]) for mask in range(full + 1)] for u in range(n_uavs)]
    costs = [[cost(s) for s in row] for row in best]
    total = list(costs[0])
    choice = [[mask] for mask in range(full + 1)]
    for u in range(1, n_uavs):
        new_total, new_choice = list(total), [[*c, 0] for c in choice]
        for mask in range(full + 1):
            sub = mask
            while sub:
                rest = mask ^ sub
                cand = (total[rest][0] + costs[u][sub][0], total[rest][1] + costs[u][sub][1])
                if better(cand, new_total[mask]):
                    new_total[mask], new_choice[mask] = cand, [*choice[rest], sub]
                sub = (sub - 1) & mask
        total, choice = new_total, new_choice
    return [best[u][sub] for u, sub in enumerate(choice[full])]
