"""Construction and local search for the prize-collecting cycle
(:mod:`planners.routing.pctsp.problem`).

They give the branch-and-cut its incumbents: the cycle through the mandatory nodes (nearest
neighbour + 2-opt, or the locked chain of a path problem), greedy insertion of cell nodes by
prize per metre of detour while the budget (5.24b) allows, 2-opt and node relocation to shorten
it (which frees budget for more insertions), 1-for-k exchanges (drop a cell, insert greedily
again), run replacement (drop 2-4 consecutive cells, refill without them: one cluster of cells
for another) and a short iterated local search (random runs removed, jittered re-insertion;
fixed seed and iteration count). A previous cycle (the warm start) or an LP solution (cells
with x_i >= 1/2 first) can seed the construction; a seed over the budget is repaired by
dropping the cells that give the least prize per metre saved.

Cycles are Python lists of node indices, the closing edge implied. A locked edge is never
removed by a move. Costs of missing edges are infinite; they are replaced by a large finite
number here so that vectorised deltas never produce nan.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

import numpy as np

from planners.routing.pctsp.problem import PrizeCycleProblem

_BIG = 1e15
_EPS = 1e-9
_EXCHANGE_TRIES = 6
_ILS_ITERATIONS = 30


def _succ(a: np.ndarray) -> np.ndarray:
    """The cyclic successor of each entry (np.roll(a, -1), faster on short arrays)."""
    return np.concatenate((a[1:], a[:1]))


def _pred(a: np.ndarray) -> np.ndarray:
    """The cyclic predecessor of each entry (np.roll(a, 1))."""
    return np.concatenate((a[-1:], a[:-1]))


class PrizeCycleHeuristics:
    """Heuristics for one :class:`PrizeCycleProblem`."""

    def __init__(self, problem: PrizeCycleProblem) -> None:
        self.problem = problem
        self.c = np.where(np.isfinite(problem.cost), problem.cost, _BIG)
        self.n = problem.n
        self.budget = problem.budget_m
        self.prize = problem.prize
        self.mandatory = problem.mandatory
        self._locked = {frozenset(e) for e in problem.locked}

    # --- small helpers -----------------------------------------------------------------------
    def length(self, cycle: Sequence[int]) -> float:
        c = np.asarray(cycle, dtype=np.int64)
        if c.size < 2:
            return 0.0
        return float(self.c[c, _succ(c)].sum())

    def value(self, cycle: Sequence[int]) -> tuple[float, float]:
        """(prize, -length): larger is better, lexicographically."""
        return (self.problem.cycle_prize(cycle), -self.length(cycle))

    def feasible(self, cycle: Sequence[int]) -> bool:
        return self.problem.is_feasible(cycle)

    def _open_positions(self, cycle: Sequence[int]) -> np.ndarray:
        """(L,) True where edge (cycle[k], cycle[k+1]) may be broken by an insertion."""
        L = len(cycle)
        ok = np.ones(L, dtype=bool)
        if not self._locked:
            return ok
        for k in range(L):
            if frozenset((cycle[k], cycle[(k + 1) % L])) in self._locked:
                ok[k] = False
        if L == 2:  # a two-node cycle uses its edge twice: one copy may be locked, not both
            ok[1] = True
        return ok

    # --- construction ------------------------------------------------------------------------
    def mandatory_cycle(self) -> list[int]:
        """A short cycle through the mandatory nodes only (may need a cell to be feasible)."""
        m = np.flatnonzero(self.mandatory).tolist()
        if self._locked:
            return self._locked_chain(m)
        if len(m) <= 3:
            return m
        tour = [m[0]]
        left = set(m[1:])
        while left:  # nearest neighbour
            last = tour[-1]
            nxt = min(left, key=lambda j: self.c[last, j])
            tour.append(nxt)
            left.remove(nxt)
        return self.two_opt(tour)

    def _locked_chain(self, m: list[int]) -> list[int]:
        """The mandatory nodes in the order the locked edges chain them (a path problem)."""
        adjacency: dict[int, list[int]] = {i: [] for i in m}
        for a, b in self.problem.locked:
            adjacency[a].append(b)
            adjacency[b].append(a)
        start = next((i for i in m if len(adjacency[i]) == 1), m[0])
        chain, prev = [start], -1
        while True:
            nxt = [j for j in adjacency[chain[-1]] if j != prev]
            if not nxt or nxt[0] in chain:
                break
            prev = chain[-1]
            chain.append(nxt[0])
        chain += [i for i in m if i not in chain]
        return chain

    def insert_greedy(
        self,
        cycle: list[int],
        allowed: np.ndarray | None = None,
        rng: np.random.Generator | None = None,
    ) -> list[int]:
        """Insert optional nodes (``allowed`` mask, default all) by the largest prize per metre
        of detour, cheapest position, while the budget allows; with ``rng`` the ratios are
        jittered by up to 30 % (the perturbation of :meth:`iterated_search`)."""
        cycle = list(cycle)
        length = self.length(cycle)
        pool = ~self.mandatory & (self.prize > 0.0)
        if allowed is not None:
            pool &= allowed
        pool[cycle] = False
        out = np.flatnonzero(pool)
        while out.size and len(cycle) >= 2:
            a = np.asarray(cycle, dtype=np.int64)
            b = _succ(a)
            delta = self.c[out][:, a] + self.c[out][:, b] - self.c[a, b][None, :]
            delta[:, ~self._open_positions(cycle)] = np.inf
            k = np.argmin(delta, axis=1)
            best = delta[np.arange(out.size), k]
            fits = best + length <= self.budget + 1e-9
            if not fits.any():
                break
            ratio = np.where(fits, self.prize[out] / np.maximum(best, _EPS), -np.inf)
            if rng is not None:
                ratio = ratio * (1.0 + 0.3 * rng.random(ratio.size))
            pick = int(np.argmax(ratio))
            node, pos = int(out[pick]), int(k[pick])
            cycle.insert(pos + 1, node)
            length += float(best[pick])
            out = np.delete(out, pick)
        return cycle

    def insert_all(self, cycle: list[int], nodes: Sequence[int]) -> list[int]:
        """Cheapest insertion of ``nodes`` in the given order, ignoring the budget."""
        cycle = list(cycle)
        for node in nodes:
            if node in cycle:
                continue
            if len(cycle) < 2:
                cycle.append(int(node))
                continue
            a = np.asarray(cycle, dtype=np.int64)
            b = _succ(a)
            delta = self.c[node, a] + self.c[node, b] - self.c[a, b]
            delta[~self._open_positions(cycle)] = np.inf
            cycle.insert(int(np.argmin(delta)) + 1, int(node))
        return cycle

    # --- local search ------------------------------------------------------------------------
    def two_opt(self, cycle: list[int]) -> list[int]:
        """Best-improvement 2-opt never removing a locked edge."""
        t = np.asarray(cycle, dtype=np.int64)
        L = t.size
        if L < 4:
            return list(cycle)
        free = self._open_positions(list(t))
        for _ in range(10 * L):
            nxt = _succ(t)
            old = self.c[t, nxt]
            gain = self.c[t[:, None], t[None, :]] + self.c[nxt[:, None], nxt[None, :]]
            gain = gain - old[:, None] - old[None, :]
            i, j = np.triu_indices(L, 2)
            keep = ~((i == 0) & (j == L - 1)) & free[i] & free[j]
            if not keep.any():
                break
            vals = gain[i[keep], j[keep]]
            best = int(np.argmin(vals))
            if vals[best] >= -_EPS * max(1.0, float(old.sum())):
                break
            a, b = int(i[keep][best]), int(j[keep][best])
            t[a + 1 : b + 1] = t[a + 1 : b + 1][::-1].copy()
            free = self._open_positions(list(t))
        return t.tolist()

    def relocate(self, cycle: list[int]) -> list[int]:
        """Move single nodes to their cheapest position while that shortens the cycle (best
        improvement, vectorised over every node and position)."""
        cycle = list(cycle)
        for _ in range(2 * len(cycle)):
            t = np.asarray(cycle, dtype=np.int64)
            L = t.size
            if L < 4:
                break
            prev, nxt = _pred(t), _succ(t)
            free = self._open_positions(cycle)  # position j is edge (t_j, t_j+1)
            removable = free & _pred(free)
            saving = self.c[prev, t] + self.c[t, nxt] - self.c[prev, nxt]
            delta = self.c[t[:, None], t[None, :]] + self.c[t[:, None], nxt[None, :]]
            delta = delta - self.c[t, nxt][None, :]
            change = delta - saving[:, None]
            k_idx = np.arange(L)
            change[k_idx, k_idx] = np.inf
            change[k_idx, (k_idx - 1) % L] = np.inf
            change[:, ~free] = np.inf
            change[~removable, :] = np.inf
            k, j = np.unravel_index(int(np.argmin(change)), change.shape)
            if change[k, j] >= -_EPS * max(1.0, self.length(cycle)):
                break
            node, after = int(t[k]), int(t[j])
            rest = [v for v in cycle if v != node]
            rest.insert(rest.index(after) + 1, node)
            cycle = rest
        return cycle

    def shorten(self, cycle: list[int]) -> list[int]:
        return self.relocate(self.two_opt(cycle))

    def drop_to_budget(self, cycle: list[int]) -> list[int] | None:
        """Remove optional nodes, least prize per metre saved first, until the budget holds
        (2-opt after each removal); None if only mandatory nodes are left and it still fails."""
        cycle = self.shorten(list(cycle))
        while self.length(cycle) > self.budget + 1e-9:
            L = len(cycle)
            free = self._open_positions(cycle)
            best: tuple[float, int] = (np.inf, -1)
            for k in range(L):
                node = cycle[k]
                if self.mandatory[node] or not (free[k - 1] and free[k]):
                    continue
                prev, nxt = cycle[k - 1], cycle[(k + 1) % L]
                saving = self.c[prev, node] + self.c[node, nxt] - self.c[prev, nxt]
                score = self.prize[node] / max(saving, _EPS)
                if score < best[0]:
                    best = (score, k)
            if best[1] < 0:
                return None
            del cycle[best[1]]
            cycle = self.two_opt(cycle)
        return cycle

    def exchange(self, cycle: list[int]) -> list[int]:
        """Drop one optional node and insert greedily again (1-for-k), first improvement."""
        best = list(cycle)
        best_val = self.value(best)
        improved = True
        while improved:
            improved = False
            for node in self._weakest(best, _EXCHANGE_TRIES):
                k = best.index(node)
                free = self._open_positions(best)
                if not (free[k - 1] and free[k]):
                    continue
                trial = best[:k] + best[k + 1 :]
                banned = np.ones(self.n, dtype=bool)
                banned[node] = False
                trial = self.insert_greedy(self.shorten(trial), allowed=banned)
                if self.feasible(trial) and self.value(trial) > best_val:
                    best, best_val, improved = trial, self.value(trial), True
                    break
        return best

    def replace_runs(
        self,
        cycle: list[int],
        max_run: int = 4,
        passes: int = 2,
        deadline: float = math.inf,
    ) -> list[int]:
        """Drop each run of 2..``max_run`` consecutive optional nodes in turn, refill greedily
        without them (then with them), keep any improvement and go on scanning; ``passes``
        sweeps at most, stopping at ``deadline`` (time.perf_counter()). This trades one cluster
        of cells for another, which single exchanges cannot."""
        best = list(cycle)
        best_val = self.value(best)
        for _ in range(passes):
            improved = False
            for size in range(2, max_run + 1):
                start = 0
                while start < len(best) and time.perf_counter() < deadline:
                    L = len(best)
                    run = [best[(start + k) % L] for k in range(size)]
                    start += 1
                    if size > L or any(self.mandatory[v] for v in run):
                        continue
                    rest = [v for v in best if v not in run]
                    if not self._chain_ok(rest):
                        continue
                    banned = np.ones(self.n, dtype=bool)
                    banned[run] = False
                    trial = self.insert_greedy(self.two_opt(rest), allowed=banned)
                    trial = self.insert_greedy(self.two_opt(trial))
                    if self.feasible(trial) and self.value(trial) > best_val:
                        best, best_val, improved = trial, self.value(trial), True
            if not improved:
                break
        return best

    def _chain_ok(self, cycle: list[int]) -> bool:
        """Every locked edge still joins consecutive nodes of ``cycle``."""
        if len(cycle) < 2:
            return not self._locked
        pairs = {frozenset((cycle[k], cycle[(k + 1) % len(cycle)])) for k in range(len(cycle))}
        return all(e in pairs for e in self._locked) and (
            len(cycle) > 2 or self.problem.double is not None
        )

    def _weakest(self, cycle: list[int], count: int) -> list[int]:
        """The optional nodes of ``cycle`` giving the least prize per metre of detour."""
        t = np.asarray(cycle, dtype=np.int64)
        prev, nxt = _pred(t), _succ(t)
        saving = self.c[prev, t] + self.c[t, nxt] - self.c[prev, nxt]
        score = self.prize[t] / np.maximum(saving, _EPS)
        order = [int(t[i]) for i in np.argsort(score, kind="stable") if not self.mandatory[t[i]]]
        return order[:count]

    def improve(self, cycle: list[int], deep: bool = True) -> list[int]:
        """Insert, shorten, insert again until nothing changes; with ``deep`` also exchanges."""
        best = list(cycle)
        for _ in range(20):
            trial = self.insert_greedy(self.shorten(best))
            trial = self.insert_greedy(self.shorten(trial))
            if deep:
                trial = self.exchange(trial)
            if not self.feasible(trial) or self.value(trial) <= self.value(best):
                break
            best = trial
        return best

    def iterated_search(
        self,
        cycle: list[int],
        iterations: int = _ILS_ITERATIONS,
        seed: int = 0,
        deadline: float = math.inf,
    ) -> list[int]:
        """Iterated local search: remove a random run of optional nodes (or the weakest few),
        re-insert greedily with jittered ratios, shorten, keep the result if it is better.
        A fixed number of iterations from a fixed seed, so the answer is reproducible (unless
        ``deadline`` cuts it short)."""
        rng = np.random.default_rng(seed)
        best = list(cycle)
        best_val = self.value(best)
        for _ in range(iterations):
            if time.perf_counter() >= deadline:
                break
            optional = [i for i, v in enumerate(best) if not self.mandatory[v]]
            if not optional:
                break
            trial = list(best)
            if rng.random() < 0.5:  # a run of consecutive optional nodes
                size = int(rng.integers(1, max(2, len(optional) // 3) + 1))
                start = int(rng.integers(0, len(trial)))
                removed = [
                    trial[(start + k) % len(trial)]
                    for k in range(len(trial))
                    if not self.mandatory[trial[(start + k) % len(trial)]]
                ][:size]
            else:  # the weakest few
                removed = self._weakest(trial, int(rng.integers(1, 4)))
            trial = [v for v in trial if v not in removed]  # optional nodes: never locked
            if len(trial) == 2 and self.problem.double is None:
                continue
            trial = self.insert_greedy(self.shorten(trial), rng=rng)
            trial = self.insert_greedy(self.shorten(trial))
            if self.feasible(trial) and self.value(trial) > best_val:
                best, best_val = trial, self.value(trial)
        return best

    # --- seeds -------------------------------------------------------------------------------
    def repair(self, seed: Sequence[int]) -> list[int] | None:
        """A feasible cycle from ``seed``: mandatory nodes inserted, over-budget nodes dropped,
        and a second node added to a lone pair that may not use its edge twice."""
        cycle = [int(i) for i in dict.fromkeys(seed)]
        if not cycle:
            cycle = self.mandatory_cycle()
        missing = [int(i) for i in np.flatnonzero(self.mandatory) if i not in cycle]
        cycle = self.insert_all(cycle, missing)
        if len(cycle) == 2 and self.problem.double is None:
            cycle = self.insert_greedy(cycle)
            if len(cycle) == 2:
                return None
        fixed = self.drop_to_budget(cycle)
        if fixed is None or not self.feasible(fixed):
            return None
        return fixed

    def initial(
        self, warm: Sequence[int] | None = None, deadline: float = math.inf
    ) -> list[int] | None:
        """The best of: the greedy construction from the mandatory cycle, and the repaired
        ``warm`` start (the previous replan's cycle), improved by run replacement and the
        iterated local search until ``deadline``."""
        candidates = []
        base = self.repair(self.mandatory_cycle())
        if base is not None:
            candidates.append(self.improve(base))
        if warm:
            fixed = self.repair(warm)
            if fixed is not None:
                candidates.append(self.improve(fixed))
        if not candidates:
            return None
        best = self.replace_runs(max(candidates, key=self.value), deadline=deadline)
        return self.iterated_search(best, deadline=deadline)

    def from_lp(self, node_values: np.ndarray, deep: bool = False) -> list[int] | None:
        """LP-guided: the nodes with x_i >= 1/2, largest first, by cheapest insertion into the
        mandatory cycle; repaired to the budget and improved."""
        chosen = np.flatnonzero(~self.mandatory & (node_values >= 0.5))
        chosen = chosen[np.argsort(-node_values[chosen], kind="stable")]
        seed = self.insert_all(self.mandatory_cycle(), chosen.tolist())
        fixed = self.repair(seed)
        if fixed is None:
            return None
        return self.improve(fixed, deep=deep)
