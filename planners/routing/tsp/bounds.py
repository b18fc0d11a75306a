"""Cheap lower bounds and the optimality test shared by the TSP formulations."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: With non-integer distances a tour counts as proved optimal when bound ≥ length·(1 − this).
REL_PROOF_TOL = 1e-7


@dataclass(frozen=True)
class ProofRule:
    """How a bound proves a tour optimal. With integer distances every tour length is an
    integer, so a bound above length − 1 proves it (the bound is then reported rounded up)."""

    integral: bool

    @classmethod
    def for_matrix(cls, d: np.ndarray) -> ProofRule:
        finite = np.isfinite(d).all()
        integral = bool(finite and np.all(d == np.round(d)) and np.abs(d).max() < 2.0**50)
        return cls(integral)

    def gap(self, length: float) -> float:
        """The search ignores improvements smaller than this (also the MIP absolute gap): with
        integer data only a tour shorter by 1 counts, and 1e-4 of slack covers LP round-off."""
        if self.integral:
            return 1.0 - 1e-4
        return REL_PROOF_TOL * max(1.0, abs(length))

    def tidy(self, bound: float, length: float) -> float:
        """The reported bound: rounded up for integer data (after 1e-6 of slack for round-off,
        so 425.0000001 stays 425), never above the tour length."""
        if self.integral and math.isfinite(bound):
            bound = math.ceil(bound - 1e-6)
        return min(bound, length)

    def proves(self, bound: float, length: float) -> bool:
        """The bound proves ``length`` optimal (1e-12 relative absorbs summation order)."""
        return bound >= length - self.gap(length) - 1e-12 * max(1.0, abs(length))


def one_tree_bound(d: np.ndarray) -> float:
    """Held–Karp 1-tree bound without multipliers: a minimum spanning tree on nodes 1..n−1
    (Prim, dense) plus the two cheapest edges at node 0. Valid for n ≥ 3."""
    n = d.shape[0]
    if n < 3:
        return float(2.0 * d[0, 1]) if n == 2 else 0.0
    sub = d[1:, 1:]
    m = n - 1
    in_tree = np.zeros(m, dtype=bool)
    in_tree[0] = True
    key = sub[0].astype(float).copy()
    total = 0.0
    for _ in range(m - 1):
        key[in_tree] = np.inf
        v = int(np.argmin(key))
        total += float(key[v])
        in_tree[v] = True
        key = np.minimum(key, sub[v])
    two = np.sort(d[0, 1:])[:2]
    return total + float(two.sum())
