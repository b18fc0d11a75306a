"""Benchmark the Chapter 4 tracking OCP transcriptions (Tables 4.2-4.4 of the thesis).

For every number of icebergs and every random case of Table 4.1 (``planners.ocp.cases``), each
strategy solves the OCP once on the grid of the desired 2 s step ("equal number of integration
steps", Table 4.3). Every solution is scored alike, by re-simulating its turn rates finely and
integrating the first term of (4.7), J1 = mu1 int sum p_i^2 dt. The best J1 of the case is the
winner; as in 4.5, a strategy more than 5 m^2 worse is re-run with 10 % more intervals, up to
``--max-refine`` times, and its time at equal objective (Table 4.2) is that of the first run
within 5 m^2 of the winner (or better). A strategy that never gets there is "unmatched" on that
case; the medians of Table 4.2 are over its matched cases.

Prints one JSON object per line per (strategy, icebergs), then, with ``--profile``, the Table
4.4 breakdown for 7 icebergs. Times are wall-clock seconds of the solve call (warm start
included, one-off transcription and compilation excluded: ``build_s``), with CPU seconds beside
them, since the machine may be shared. The thesis ran MATLAB-era IPOPT with MA57.

    .venv/bin/python -m tools.bench_ocp --icebergs 1 2 3 --cases 5 --strategies fast collocation
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
from dataclasses import dataclass, field
from typing import Any

from planners.ocp.cases import seeded_case
from planners.ocp.problem import OcpInstance
from planners.ocp.result import OcpSolution
from planners.ocp.simulate import simulate
from planners.ocp.solve import STRATEGIES, THESIS_STRATEGIES, solve

EQUAL_J1_M2 = 5.0

# Table 4.2: computational time in seconds at equal objective, icebergs 1..10.
THESIS_TABLE_4_2: dict[str, list[float]] = {
    "collocation": [0.1, 0.58, 1.43, 3.23, 5.57, 10.36, 19.39, 27.24, 43.33, 55.49],
    "combined": [0.13, 1.21, 3.64, 9.47, 20.52, 35.43, 89.60, 140.37, 277.08, 366.55],
    "bfgs": [9.43, 1.24, 2.01, 7.76, 17.96, 21.9, 53.74, 45.96, 71.20, 103.03],
    "bfgs-loose": [4.37, 0.59, 0.94, 2.49, 3.21, 5.54, 7.92, 10.61, 12.83, 18.00],
}
# Table 4.3: computational time in seconds with equal number of integration steps.
THESIS_TABLE_4_3: dict[str, list[float]] = {
    "collocation": [0.1, 0.6, 1.36, 3.07, 5.08, 8.97, 14.16, 24.16, 33.57, 52.44],
    "combined": [0.13, 1.23, 3.32, 9.50, 19.24, 33.60, 62.61, 105.56, 165.39, 248.79],
    "bfgs": [12.39, 5.05, 1.63, 8.07, 13.46, 23.50, 32.55, 53.70, 59.65, 57.71],
    "bfgs-loose": [4.36, 4.65, 0.9, 2.38, 2.79, 5.82, 6.97, 9.38, 12.11, 14.11],
}
# Table 4.4: 7 icebergs, averages over 50 cases (N integration steps).
THESIS_TABLE_4_4: dict[str, dict[str, Any]] = {
    "collocation": {"iterations": 410, "iteration_ms": 44.43, "function_ms": 0.85,
                    "gradient_ms": 3.9, "hessian_ms": 5.05, "variables": "27N + 10"},
    "combined": {"iterations": 388, "iteration_ms": 202.05, "function_ms": 0.71,
                 "gradient_ms": 1.80, "hessian_ms": 128.16, "variables": "13N + 1"},
    "bfgs": {"iterations": 2290, "iteration_ms": 20.68, "function_ms": 0.71,
             "gradient_ms": 1.81, "hessian_ms": None, "variables": "13N + 1"},
    "bfgs-loose": {"iterations": 416, "iteration_ms": 18.47, "function_ms": 0.68,
                   "gradient_ms": 1.74, "hessian_ms": None, "variables": "13N + 1"},
}  # fmt: skip


@dataclass
class Run:
    """One solve, scored."""

    strategy: str
    n_intervals: int
    status: str
    wall_s: float
    cpu_s: float
    build_s: float
    iterations: int
    j1: float
    objective: float
    solution: OcpSolution


@dataclass
class CaseResult:
    first: dict[str, Run] = field(default_factory=dict)
    accepted: dict[str, Run | None] = field(default_factory=dict)
    winner_j1: float = math.nan


def run_one(inst: OcpInstance, strategy: str, max_wall_s: float) -> Run:
    opts = {"ipopt.max_wall_time": max_wall_s} if STRATEGIES[strategy].solver == "ipopt" else {}
    sol = solve(inst, strategy, options=opts)
    ev = simulate(inst, sol.u_rps)  # the common yardstick
    return Run(
        strategy=strategy,
        n_intervals=inst.n_intervals,
        status=sol.stats.status,
        wall_s=sol.stats.wall_s,
        cpu_s=sol.stats.cpu_s,
        build_s=sol.stats.build_s,
        iterations=sol.stats.iterations,
        j1=ev.terms["J1"],
        objective=ev.objective,
        solution=sol,
    )


def solved_ok(run: Run) -> bool:
    return run.status in ("optimal", "feasible") and math.isfinite(run.j1)


def bench_case(
    inst: OcpInstance, strategies: list[str], max_refine: int, max_wall_s: float
) -> CaseResult:
    res = CaseResult()
    for s in strategies:
        res.first[s] = run_one(inst, s, max_wall_s)
    good = [r.j1 for r in res.first.values() if solved_ok(r)]
    res.winner_j1 = min(good) if good else math.nan
    for s in strategies:
        run: Run | None = res.first[s]
        n = inst.n_intervals
        for _ in range(max_refine + 1):
            assert run is not None
            if solved_ok(run) and run.j1 <= res.winner_j1 + EQUAL_J1_M2:
                break
            n = math.ceil(n * 1.1)  # 4.5: 10 % more integration steps
            run = run_one(inst.with_intervals(n), s, max_wall_s)
        else:
            run = None
        res.accepted[s] = run
    return res


def _median(values: list[float]) -> float | None:
    return statistics.median(values) if values else None


def summarise(strategy: str, icebergs: int, cases: list[CaseResult]) -> dict[str, Any]:
    first = [c.first[strategy] for c in cases]
    acc = [c.accepted[strategy] for c in cases if c.accepted[strategy] is not None]
    idx = icebergs - 1
    row: dict[str, Any] = {
        "strategy": strategy,
        "icebergs": icebergs,
        "cases": len(cases),
        "matched": len(acc),
        "median_s": _median([r.wall_s for r in acc if r is not None]),
        "cpu_median_s": _median([r.cpu_s for r in acc if r is not None]),
        "objective_median": _median([r.objective for r in acc if r is not None]),
        "J1_median": _median([r.j1 for r in acc if r is not None]),
        "iterations_median": _median([float(r.iterations) for r in acc if r is not None]),
        "median_s_first": _median([r.wall_s for r in first]),
        "cpu_median_s_first": _median([r.cpu_s for r in first]),
        "J1_excess_median": _median(
            [r.j1 - c.winner_j1 for r, c in zip(first, cases, strict=True)]
        ),
        "failed": sum(not solved_ok(r) for r in first),
        "build_s_median": _median([r.build_s for r in first]),
        "thesis_s": THESIS_TABLE_4_2.get(strategy, [None] * 10)[idx] if idx < 10 else None,
        "thesis_first_s": THESIS_TABLE_4_3.get(strategy, [None] * 10)[idx] if idx < 10 else None,
    }
    return {k: (round(v, 4) if isinstance(v, float) else v) for k, v in row.items()}


def case_row(strategy: str, icebergs: int, seed: int, res: CaseResult) -> dict[str, Any]:
    """One case: the first run and the accepted (equal-objective) run of a strategy."""
    first, acc = res.first[strategy], res.accepted[strategy]
    row: dict[str, Any] = {
        "kind": "case",
        "strategy": strategy,
        "icebergs": icebergs,
        "seed": seed,
        "winner_J1": res.winner_j1,
        "status": first.status,
        "intervals": first.n_intervals,
        "wall_s": first.wall_s,
        "cpu_s": first.cpu_s,
        "iterations": first.iterations,
        "J1": first.j1,
        "objective": first.objective,
        "matched": acc is not None,
        "accepted_intervals": acc.n_intervals if acc else None,
        "accepted_wall_s": acc.wall_s if acc else None,
        "accepted_J1": acc.j1 if acc else None,
    }
    return {k: (round(v, 4) if isinstance(v, float) else v) for k, v in row.items()}


def profile_row(strategy: str, cases: list[CaseResult]) -> dict[str, Any]:
    """Table 4.4: per-iteration and per-call times of the NLP functions (CPU ms)."""
    rows = []
    for c in cases:
        st = c.first[strategy].solution.stats
        t = st.timings

        def per_call(fn: str, t: dict[str, float] = t) -> float | None:
            n = t.get(f"n_call_{fn}", 0.0)
            return 1e3 * t[f"t_proc_{fn}"] / n if n else None

        rows.append(
            {
                "iterations": st.iterations,
                "iteration_ms": 1e3 * st.cpu_s / max(1, st.iterations),
                "function_ms": per_call("nlp_f"),
                "gradient_ms": per_call("nlp_grad_f"),
                "hessian_ms": per_call("nlp_hess_l"),
                "variables": st.variables,
                "intervals": c.first[strategy].n_intervals,
            }
        )

    def mean(key: str) -> float | None:
        vals = [float(v) for r in rows if (v := r[key]) is not None]
        return round(statistics.fmean(vals), 4) if vals else None

    return {
        "table": "4.4",
        "strategy": strategy,
        "icebergs": 7,
        "cases": len(rows),
        **{k: mean(k) for k in rows[0]},
        "thesis": THESIS_TABLE_4_4.get(strategy),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--icebergs", type=int, nargs="+", default=list(range(1, 11)))
    ap.add_argument("--cases", type=int, default=5, help="random cases per iceberg count")
    ap.add_argument(
        "--strategies",
        nargs="+",
        default=[*THESIS_STRATEGIES, "ms-rk4", "ms-rk4-warm", "fast"],
        choices=sorted(STRATEGIES),
    )
    ap.add_argument("--max-refine", type=int, default=2, help="10 %% refinements (thesis: 10)")
    ap.add_argument("--max-wall-s", type=float, default=120.0, help="IPOPT wall-time cap")
    ap.add_argument("--seed0", type=int, default=0, help="first case seed")
    ap.add_argument("--profile", action="store_true", help="also print Table 4.4 (7 icebergs)")
    ap.add_argument("--per-case", action="store_true", help="also print one line per case run")
    args = ap.parse_args(argv)
    for n in args.icebergs:
        cases = []
        for k in range(args.cases):
            inst = seeded_case(n, args.seed0 + k).instance
            res = bench_case(inst, args.strategies, args.max_refine, args.max_wall_s)
            cases.append(res)
            if args.per_case:
                for s in args.strategies:
                    print(json.dumps(case_row(s, n, args.seed0 + k, res)), flush=True)
        for s in args.strategies:
            print(json.dumps(summarise(s, n, cases)), flush=True)
        if args.profile and n == 7:
            for s in args.strategies:
                print(json.dumps(profile_row(s, cases)), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
