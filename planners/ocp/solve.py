"""Named solve strategies (transcription + solver + options + warm start) and :func:`solve`."""

from __future__ import annotations

import functools
import time
from collections import OrderedDict
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import casadi as ca
import numpy as np

from planners.ocp.collocation import transcribe_collocation, transcribe_combined
from planners.ocp.guess import centre_guess, order_guess
from planners.ocp.nlp import TRANSCRIPTION_CACHE_SIZE, TranscribedNlp
from planners.ocp.problem import OcpInstance, OcpModel
from planners.ocp.result import OcpSolution, SolveStats, Trajectory
from planners.ocp.shooting import transcribe_multiple_shooting
from planners.ocp.structured import stage_functions, transcribe_structured
from sat_replay import stop

Transcribe = Callable[[OcpModel, int], TranscribedNlp]

IPOPT_BASE: dict[str, Any] = {
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "print_time": False,
    "ipopt.linear_solver": "mumps",
    # MUMPS's default scaling (77) mis-scales these KKT systems: IPOPT then sees a wrong
    # inertia, regularises the Hessian heavily and crawls (`collocation` on seeded_case(2, 1):
    # 2330 iterations instead of 33). It is a linear-solver artefact (the thesis used MA57), so
    # every IPOPT strategy runs with MUMPS scaling off; `collocation-mumps77` shows it.
    "ipopt.mumps_scaling": 0,
}


FATROP_QUIET: dict[str, Any] = {
    "structure_detection": "auto",
    "fatrop.print_level": 0,
    "print_time": False,
}


@dataclass(frozen=True)
class Strategy:
    """How to solve: a transcription, an NLP solver with its options, and the initial guess
    (``centre``: no target information, the cold start; ``order``: a visiting-order rollout)."""

    name: str
    transcribe: Transcribe
    description: str
    solver: str = "ipopt"
    options: Mapping[str, Any] = field(default_factory=dict)
    guess: str = "centre"
    substeps: int = 1
    """RK4 steps per control interval, for the shooting transcriptions."""

    def with_substeps(self, substeps: int) -> Strategy:
        """The same strategy with ``substeps`` RK4 steps per interval (shooting only)."""
        if self.transcribe not in (transcribe_multiple_shooting, transcribe_structured):
            return self
        return replace(self, substeps=int(substeps))


THESIS_STRATEGIES = ("collocation", "combined", "bfgs", "bfgs-loose")

FAST_IPOPT: dict[str, Any] = {
    "ipopt.tol": 1e-6,  # J1 is settled to far below 5 m^2 well before 1e-8
    "ipopt.min_refinement_steps": 0,  # skip the back-solve refinement IPOPT does not need
}

STRATEGIES: dict[str, Strategy] = {
    s.name: s
    for s in (
        Strategy(
            "collocation",
            transcribe_collocation,
            "4.3.1 pure collocation (Gauss-Legendre, degree 4 UAV / 2 icebergs), exact Hessian",
        ),
        Strategy(
            "combined",
            transcribe_combined,
            "4.3.2 UAV collocation + Euler single shooting in the objective, exact Hessian",
        ),
        Strategy(
            "bfgs",
            transcribe_combined,
            "4.3.3 combined with limited-memory BFGS",
            options={"ipopt.hessian_approximation": "limited-memory"},
        ),
        Strategy(
            "bfgs-loose",
            transcribe_combined,
            "4.3.3 BFGS- : combined, limited-memory BFGS, tol 1e-3",
            options={"ipopt.hessian_approximation": "limited-memory", "ipopt.tol": 1e-3},
        ),
        Strategy(
            "collocation-mumps77",
            transcribe_collocation,
            "collocation with MUMPS's default scaling (77), to show its inertia trouble",
            options={"ipopt.mumps_scaling": 77},
        ),
        Strategy(
            "ms-rk4",
            transcribe_multiple_shooting,
            "multiple shooting, one RK4 step per 2 s interval, SX, exact Hessian",
        ),
        Strategy(
            "ms-rk4-warm",
            transcribe_multiple_shooting,
            "ms-rk4 started from a visiting-order pursuit rollout",
            guess="order",
        ),
        Strategy(
            "ms-rk4-fatrop",
            transcribe_multiple_shooting,
            "ms-rk4-warm solved by fatrop (Riccati-based interior point) instead of IPOPT",
            solver="fatrop",
            guess="order",
        ),
        Strategy(
            "fast-cold",
            transcribe_structured,
            "fast without the warm start (centre-pursuit start)",
            options=FAST_IPOPT,
        ),
        Strategy(
            "fast",
            transcribe_structured,
            "ms-rk4 with compiled stage derivatives, scaling, visiting-order warm start, "
            "tuned IPOPT",
            options=FAST_IPOPT,
            guess="order",
        ),
    )
}


class _StopOnRequest(ca.Callback):
    """IPOPT's iteration callback: returns 1, which ends the solve (User_Requested_Stop),
    once a stop is requested (:mod:`sat_replay.stop`: Ctrl-C, SIGTERM). Python runs inside
    it, so a signal's handler runs at the next iteration even in a long solve."""

    def __init__(self, n_x: int, n_g: int, n_p: int) -> None:
        ca.Callback.__init__(self)
        self._sizes = {"x": n_x, "lam_x": n_x, "g": n_g, "lam_g": n_g, "p": n_p, "lam_p": n_p}
        self.construct(f"stop_on_request_{n_x}_{n_g}_{n_p}", {})

    def get_n_in(self) -> int:
        return int(ca.nlpsol_n_out())

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return str(ca.nlpsol_out(i))

    def get_name_out(self, i: int) -> str:
        return "stop"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        name = ca.nlpsol_out(i)
        return ca.Sparsity.scalar() if name == "f" else ca.Sparsity.dense(self._sizes[name])

    def eval(self, arg: Any) -> list[int]:
        return [1 if stop.requested() else 0]


@functools.cache
def _stop_callback(n_x: int, n_g: int, n_p: int) -> _StopOnRequest:
    """One callback per NLP size, kept alive here (CasADi holds no reference to it)."""
    return _StopOnRequest(n_x, n_g, n_p)


def ipopt_stop_option(nlp: Mapping[str, Any]) -> dict[str, Any]:
    """The nlpsol option that makes an IPOPT solve of ``nlp`` (a dict of x, f, g and maybe p)
    end within an iteration of a stop request; its status is then "interrupted"."""
    n_x, n_g, n_p = (int(nlp[k].numel()) if k in nlp else 0 for k in ("x", "g", "p"))
    return {"iteration_callback": _stop_callback(n_x, n_g, n_p)}


def _options_key(opts: Mapping[str, Any]) -> tuple[tuple[str, str], ...]:
    return tuple(sorted((k, repr(v)) for k, v in opts.items()))


SolverKey = tuple[int, str, tuple[tuple[str, str], ...]]
_SOLVERS: OrderedDict[SolverKey, tuple[TranscribedNlp, ca.Function]] = OrderedDict()
SOLVER_CACHE_SIZE = 2 * TRANSCRIPTION_CACHE_SIZE


def solver_for(
    tn: TranscribedNlp, solver: str, options: Mapping[str, Any]
) -> tuple[ca.Function, float]:
    """The nlpsol Function for a transcribed NLP (cached); also the seconds spent building it."""
    key = (id(tn), solver, _options_key(options))
    hit = _SOLVERS.get(key)
    if hit is not None and hit[0] is tn:  # the id of a dropped NLP may be reused
        _SOLVERS.move_to_end(key)
        return hit[1], 0.0
    t0 = time.perf_counter()
    opts = dict(options)
    if solver == "ipopt":
        opts = {**IPOPT_BASE, **opts, **ipopt_stop_option(tn.nlp)}
    if tn.oracle and solver == "ipopt":
        opts = {**opts, **tn.oracle, "calc_lam_p": False, "calc_lam_x": False}
    if solver == "fatrop":
        opts = {**FATROP_QUIET, "equality": [True] * tn.n_g, **opts}
    fn = ca.nlpsol("ocp_" + tn.transcription.replace("-", "_"), solver, tn.nlp, opts)
    _SOLVERS[key] = (tn, fn)
    while len(_SOLVERS) > SOLVER_CACHE_SIZE:
        _SOLVERS.popitem(last=False)
    return fn, time.perf_counter() - t0


_IPOPT_STATUS = {
    "Solve_Succeeded": "optimal",
    "Solved_To_Acceptable_Level": "feasible",
    "Maximum_Iterations_Exceeded": "time_limit",
    "Maximum_CpuTime_Exceeded": "time_limit",
    "Maximum_WallTime_Exceeded": "time_limit",
    "Infeasible_Problem_Detected": "infeasible",
    "User_Requested_Stop": "interrupted",  # a stop request (_StopOnRequest)
}


def ipopt_status(stats: Mapping[str, Any]) -> str:
    """The SolverStats status of a CasADi/IPOPT solve from its ``stats()``."""
    ret = str(stats.get("return_status", ""))
    if ret in _IPOPT_STATUS:
        return _IPOPT_STATUS[ret]
    return "optimal" if stats.get("success", False) else "failed"


def initial_guess(instance: OcpInstance, kind: str) -> Trajectory:
    if kind == "centre":
        return centre_guess(instance)
    if kind == "order":
        return order_guess(instance)
    raise ValueError(f"unknown initial guess {kind!r} (known: centre, order)")


IPOPT_WARM: dict[str, Any] = {
    "ipopt.warm_start_init_point": "yes",
    "ipopt.mu_init": 1e-4,
    "ipopt.warm_start_bound_push": 1e-6,
    "ipopt.warm_start_mult_bound_push": 1e-6,
    "ipopt.warm_start_slack_bound_push": 1e-6,
}
"""Primal-dual warm start (a previous solution of the same NLP)."""


def _same_nlp(sol: OcpSolution, strat: Strategy, instance: OcpInstance, tn: TranscribedNlp) -> bool:
    return (
        sol.strategy == strat.name
        and sol.substeps == strat.substeps
        and sol.model_key == instance.model.key
        and sol.n_intervals == instance.n_intervals
        and sol.primal is not None
        and sol.primal.shape == (tn.n_w,)
        and sol.multipliers is not None
    )


def solve(
    instance: OcpInstance,
    strategy: str | Strategy = "fast",
    guess: Trajectory | OcpSolution | None = None,
    *,
    options: Mapping[str, Any] | None = None,
) -> OcpSolution:
    """Solve ``instance`` with a named strategy (see :data:`STRATEGIES`).

    ``guess`` overrides the strategy's initial guess: a trajectory (e.g. the shifted previous
    solution of a receding horizon), or a solution; a solution of the same NLP (same strategy,
    model and grid) warm-starts IPOPT with its primal and dual values. ``options`` are merged
    over the strategy's solver options. Never raises for a solver failure: the status says so.
    """
    strat = STRATEGIES[strategy] if isinstance(strategy, str) else strategy
    t_start = time.perf_counter()
    c_start = time.process_time()
    tb = time.perf_counter()
    cb = time.process_time()
    if strat.substeps != 1:
        tn = strat.transcribe(instance.model, instance.n_intervals, strat.substeps)  # type: ignore[call-arg]
    else:
        tn = strat.transcribe(instance.model, instance.n_intervals)
    opts = {**strat.options, **(options or {})}
    exact = isinstance(guess, OcpSolution) and _same_nlp(guess, strat, instance, tn)
    if exact and strat.solver == "ipopt":
        opts = {**opts, **IPOPT_WARM}
    fn, _ = solver_for(tn, strat.solver, opts)
    stage_functions(instance.model, 1, True)  # compiled once per model: the rollouts use it
    build_s = time.perf_counter() - tb
    build_cpu_s = time.process_time() - cb
    tg = time.perf_counter()
    warm: dict[str, Any] = {}
    if isinstance(guess, OcpSolution) and exact:
        assert guess.primal is not None and guess.multipliers is not None
        w0 = guess.primal
        warm = {"lam_x0": guess.multipliers[0], "lam_g0": guess.multipliers[1]}
    else:
        if isinstance(guess, OcpSolution):
            guess = guess.trajectory
        traj0 = guess if guess is not None else initial_guess(instance, strat.guess)
        w0 = tn.initial(instance, traj0)
    lbw, ubw = tn.bounds(instance)
    guess_s = time.perf_counter() - tg
    ts = time.perf_counter()
    res = fn(x0=w0, lbx=lbw, ubx=ubw, lbg=0.0, ubg=0.0, p=tn.parameters(instance), **warm)
    solver_s = time.perf_counter() - ts
    try:
        st = fn.stats()
    except RuntimeError as err:  # CasADi 3.7's sqpmethod can fail to report its stats
        st = {"success": False, "return_status": f"stats unavailable: {err}"}
    w = np.asarray(res["x"]).ravel()
    traj, terms = tn.read(w, instance)
    wall_s = time.perf_counter() - t_start - build_s
    cpu_s = time.process_time() - c_start - build_cpu_s
    stats = SolveStats(
        status=ipopt_status(st),
        success=bool(st.get("success", False)),
        iterations=int(st.get("iter_count", 0)),
        wall_s=wall_s,
        solver_s=solver_s,
        build_s=build_s,
        guess_s=guess_s,
        solver=strat.solver,
        message=str(st.get("return_status", "")),
        cpu_s=max(0.0, cpu_s),
        variables=tn.n_w,
        timings={
            k: float(v) for k, v in st.items() if k.startswith(("t_proc_", "t_wall_", "n_call_"))
        },
    )
    return OcpSolution(
        strategy=strat.name,
        trajectory=traj,
        objective=float(res["f"]) * tn.f_scale,
        terms=terms,
        stats=stats,
        n_intervals=instance.n_intervals,
        substeps=strat.substeps,
        model_key=instance.model.key,
        primal=w,
        multipliers=(np.asarray(res["lam_x"]).ravel(), np.asarray(res["lam_g"]).ravel()),
    )
