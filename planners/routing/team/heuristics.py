"""Construction and local search for the team problem (:mod:`planners.routing.team.problem`):
the branch-and-cut's incumbents.

A solution is one path per leg, as problem nodes: start, cells, end (the open leg: start, cells).
Greedy insertion puts the unused cell with the largest prize per metre of detour at its
cheapest place in any leg that may take it, while every cap the detour touches (the leg's own
and those after it on its vehicle) still holds; 2-opt and relocation shorten the legs (which
frees room for more cells); an exchange drops a cell and inserts greedily again. A warm start
(cells of a previous solution, by key) or an LP point (cells with x^l_i >= 1/2) seeds the
insertion. Every answer keeps the caps, so every answer is feasible.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np

from planners.routing.team.problem import TeamProblem, solution_prize

_EPS = 1e-9
_EXCHANGES = 8
_DROP_TRIES = 4

Paths = list[list[int]]


class TeamHeuristics:
    def __init__(self, problem: TeamProblem) -> None:
        self.p = problem
        self.d = problem.d
        self.prize = problem.prize
        legs = problem.legs
        self.allowed_mask = []
        for leg in legs:
            mask = np.zeros(problem.n, dtype=bool)
            mask[leg.nodes[leg.cells]] = True
            self.allowed_mask.append(mask)
        # for each leg: the caps its length counts in, by their index in problem.caps()
        self.caps = problem.caps()
        self.cap_of_leg = [
            [c for c, (ids, _) in enumerate(self.caps) if i in ids] for i in range(len(legs))
        ]

    # --- bookkeeping --------------------------------------------------------------------------
    def empty(self) -> Paths:
        """Every leg straight: the objects alone."""
        return [
            [int(leg.nodes[0])] + ([] if leg.open_end else [int(leg.nodes[1])])
            for leg in self.p.legs
        ]

    def leg_length(self, path: Sequence[int]) -> float:
        a = np.asarray(path, dtype=np.int64)
        return float(self.d[a[:-1], a[1:]].sum()) if a.size > 1 else 0.0

    def slacks(self, paths: Paths) -> np.ndarray:
        lengths = [self.leg_length(p) for p in paths]
        return np.array([cap - sum(lengths[i] for i in ids) for ids, cap in self.caps])

    def value(self, paths: Paths) -> tuple[float, float]:
        """(prize, -length): larger is better, lexicographically."""
        return solution_prize(self.p, paths), -sum(self.leg_length(p) for p in paths)

    def used(self, paths: Paths) -> set[int]:
        out: set[int] = set()
        for leg, path in zip(self.p.legs, paths, strict=True):
            out.update(path[1:] if leg.open_end else path[1:-1])
        return out

    # --- insertion ----------------------------------------------------------------------------
    def _leg_insertions(self, path: list[int], pool: np.ndarray, li: int):
        """(detour (P,), position (P,)) of the cheapest insertion of each pool node in leg
        ``li`` (inf where the leg may not take it)."""
        t = np.asarray(path, dtype=np.int64)
        a, b = t[:-1], t[1:]
        if a.size:
            delta = self.d[np.ix_(pool, a)] + self.d[np.ix_(pool, b)] - self.d[a, b][None, :]
            pos = np.argmin(delta, axis=1)
            detour = delta[np.arange(pool.size), pos]
            pos = pos + 1
        else:
            detour = np.full(pool.size, np.inf)
            pos = np.zeros(pool.size, dtype=np.int64)
        if self.p.legs[li].open_end:  # or at the open end
            tail = self.d[t[-1], pool]
            at_end = tail < detour
            detour = np.where(at_end, tail, detour)
            pos = np.where(at_end, t.size, pos)
        detour = np.where(self.allowed_mask[li][pool], detour, np.inf)
        return detour, pos

    def insert(self, paths: Paths, nodes: Sequence[int] | None = None, rng=None) -> Paths:
        """Greedy insertion (module docstring) of ``nodes`` (default: every unused cell with a
        prize), in that order of preference when given; with ``rng`` the ratios are jittered by
        up to 30 %."""
        paths = [list(p) for p in paths]
        slack = self.slacks(paths)
        used = self.used(paths)
        cand = range(self.p.n) if nodes is None else nodes
        pool = np.array(
            [int(n) for n in dict.fromkeys(cand) if n not in used and self.prize[n] > 0.0],
            dtype=np.int64,
        )
        if pool.size == 0:
            return paths
        tables = [self._leg_insertions(paths[li], pool, li) for li in range(len(paths))]
        alive = np.ones(pool.size, dtype=bool)
        jitter = 1.0 + 0.3 * rng.random(pool.size) if rng is not None else np.ones(pool.size)
        while alive.any():
            best = None
            for li, (detour, pos) in enumerate(tables):
                room = min((slack[c] for c in self.cap_of_leg[li]), default=np.inf)
                fits = alive & (detour <= room + 1e-9)
                if not fits.any():
                    continue
                ratio = np.where(fits, self.prize[pool] / np.maximum(detour, _EPS) * jitter, -1.0)
                k = int(np.argmax(ratio))
                if best is None or ratio[k] > best[0]:
                    best = (float(ratio[k]), k, li, int(pos[k]), float(detour[k]))
            if best is None:
                break
            _, k, li, pos_k, detour_k = best
            paths[li].insert(pos_k, int(pool[k]))
            for c in self.cap_of_leg[li]:
                slack[c] -= detour_k
            alive[k] = False
            tables[li] = self._leg_insertions(paths[li], pool, li)
        return paths

    # --- local search -------------------------------------------------------------------------
    def two_opt(self, paths: Paths) -> Paths:
        """Reverse inner stretches of each leg (and its tail, on the open leg) while that
        shortens it."""
        out = []
        for leg, path in zip(self.p.legs, paths, strict=True):
            t = list(path)
            improved = True
            while improved and len(t) >= 3:
                improved = False
                last = len(t) if leg.open_end else len(t) - 1
                for i in range(1, last - 1):
                    for j in range(i + 1, last):
                        after = j + 1 < len(t)
                        old = self.d[t[i - 1], t[i]] + (self.d[t[j], t[j + 1]] if after else 0.0)
                        new = self.d[t[i - 1], t[j]] + (self.d[t[i], t[j + 1]] if after else 0.0)
                        if new < old - _EPS:
                            t[i : j + 1] = t[i : j + 1][::-1]
                            improved = True
            out.append(t)
        return out

    def improve(self, paths: Paths, deadline: float, exchanges: int = _EXCHANGES) -> Paths:
        """2-opt and refill, then up to ``exchanges`` drop-one exchanges (the cells that give
        the least prize per metre saved tried first) while they raise (prize, -length)."""
        best = self.insert(self.two_opt(self.insert(self.two_opt(paths))))
        value = self.value(best)
        for _ in range(exchanges):
            if time.perf_counter() > deadline:
                break
            better = None
            for li, node in self._drop_candidates(best)[:_DROP_TRIES]:
                trial = [list(p) for p in best]
                trial[li].remove(node)
                trial = self.insert(self.two_opt(trial))
                v = self.value(trial)
                if _better(v, value):
                    better, value = trial, v
                    break
                if time.perf_counter() > deadline:
                    break
            if better is None:
                break
            best = better
        return best

    def _drop_candidates(self, paths: Paths) -> list[tuple[int, int]]:
        """(leg, cell) pairs, least prize per metre saved first."""
        out = []
        for li, path in enumerate(paths):
            open_end = self.p.legs[li].open_end
            for k in range(1, len(path) if open_end else len(path) - 1):
                a, node = path[k - 1], path[k]
                b = path[k + 1] if k + 1 < len(path) else None
                saved = self.d[a, node] + (self.d[node, b] - self.d[a, b] if b is not None else 0.0)
                out.append((self.prize[node] / max(saved, _EPS), li, node))
        out.sort()
        return [(li, node) for _, li, node in out]

    def initial(self, warm: Sequence[Sequence[int]] | None, deadline: float) -> Paths:
        """The better of a fresh greedy solution and the warm start's cells re-inserted."""
        fresh = self.improve(self.empty(), deadline)
        if not warm:
            return fresh
        seeded = self.improve(self.insert(self.empty(), [i for p in warm for i in p]), deadline)
        return max((fresh, seeded), key=self.value)

    def from_lp(self, leg_x: list[tuple[np.ndarray, np.ndarray]], deadline: float) -> Paths:
        """Cells with x^l_i >= 1/2 into their leg first (largest x first), then greedy."""
        paths = self.empty()
        for li, (leg, (x, _)) in enumerate(zip(self.p.legs, leg_x, strict=True)):
            cells = leg.cells
            pick = cells[x[cells] >= 0.5 - 1e-9]
            order = pick[np.argsort(-x[pick])]
            paths = self._insert_into(paths, li, [int(leg.nodes[k]) for k in order])
        return self.improve(paths, deadline, exchanges=1)

    def _insert_into(self, paths: Paths, li: int, nodes: list[int]) -> Paths:
        slack = self.slacks(paths)
        used = self.used(paths)
        for node in nodes:
            if node in used:
                continue
            detour_a, pos_a = self._leg_insertions(paths[li], np.array([node]), li)
            detour, pos = float(detour_a[0]), int(pos_a[0])
            room = min((slack[c] for c in self.cap_of_leg[li]), default=np.inf)
            if detour <= room + 1e-9:
                paths[li].insert(pos, node)
                for c in self.cap_of_leg[li]:
                    slack[c] -= detour
                used.add(node)
        return paths


def _better(a: tuple[float, float], b: tuple[float, float]) -> bool:
    """(prize, -length) ``a`` better than ``b``: more prize, or as much and shorter."""
    return a[0] > b[0] + 1e-12 or (a[0] >= b[0] - 1e-12 and a[1] > b[1] + 1e-9)
