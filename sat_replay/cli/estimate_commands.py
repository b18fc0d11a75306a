"""``sat-replay estimate-q``: the process noise Q (5.1) and measurement noise R (5.3) fitted to
the target tracks of recorded mission logs by EM (:mod:`sat_replay.observers.q_fit`).

The measurements are the logs' detections with identities (or, for a log whose sensor gave none,
their true origins on /truth/detections), one per target and grid point of ``--step``, cut
into segments at gaps longer than ``--max-gap``. On a wrapping area each segment is unwrapped
across the edges (5.7.1). The fitted Q is printed as the continuous Q of the logs' filters
(Q_k = dt Q, (5.4b)), and as the ``--set q_source=params --set q_xx=...`` assignments that
make a mission's filters and planners use it (``--out`` writes them one a line). Heavy
modules are imported inside the command.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import typer

from sat_replay.cli.app import app


@app.command("estimate-q")
def estimate_q_command(
    logs: list[Path] = typer.Argument(..., help="Mission logs (.mcap) to fit."),
    step: float = typer.Option(1.0, "--step", help="Grid step of the fit, s."),
    max_gap: float = typer.Option(30.0, "--max-gap", help="A longer gap ends a segment, s."),
    iterations: int = typer.Option(200, "--iterations", help="EM iterations at most."),
    out: Path | None = typer.Option(None, "--out", help="Write the --set assignment here."),
    as_json: bool = typer.Option(False, "--json", help="Print the fit as JSON."),
) -> None:
    """Fit the NCV process noise Q and the measurement noise R to the tracks of LOGS by EM;
    print them with their standard errors and the --set assignments that use them."""
    from sat_replay.cli.json_output import json_text
    from sat_replay.errors import ParameterError

    if not (step > 0 and max_gap >= step and iterations >= 1):
        raise ParameterError(
            "estimate-q: --step must be > 0, --max-gap >= --step, --iterations >= 1"
        )
    result = estimate_q(logs, step, max_gap, iterations)
    if out is not None:
        out.write_text("".join(f"{a}\n" for a in result["set"]), encoding="utf-8")
    if as_json:
        typer.echo(json_text(result))
        return
    _print(result)


def estimate_q(
    logs: list[Path],
    step_s: float,
    max_gap_s: float,
    iterations: int,
    start: tuple[Any, Any] | None = None,
) -> dict[str, Any]:
    """The fit as a JSON-ready dict (see the command). ``start``: EM's initial (continuous Q,
    R) instead of the default diag(1e-3, 1e-3, 1e-2, 1e-2) and 5 I."""
    import numpy as np

    from sat_replay.errors import ParameterError
    from sat_replay.observers import q_fit
    from sat_replay.scenarios.fields import q_assignments

    segments: list[np.ndarray] = []
    dt_values = set()
    for path in logs:
        found, dt_s = log_segments(path, step_s, max_gap_s)
        segments += found
        dt_values.add(dt_s)
    if not segments:
        raise ParameterError(
            "estimate-q: no target was measured twice within --max-gap in "
            f"{', '.join(p.name for p in logs)} (the fit needs detections with identities)"
        )
    if len(dt_values) > 1:
        raise ParameterError(f"estimate-q: the logs' filter steps differ: {sorted(dt_values)}")
    dt_s = dt_values.pop()
    data = q_fit.Segments.from_lists(segments, step_s)
    q_start, r0 = (
        start if start is not None else (np.diag([1e-3, 1e-3, 1e-2, 1e-2]), 5.0 * np.eye(2))
    )
    q0 = q_fit.step_q(np.asarray(q_start, dtype=float), step_s, dt_s)
    fit = q_fit.fit_noise(data, q0, r0, iterations=iterations)
    q = q_fit.continuous_q(fit.q_step, step_s, dt_s)
    q_se = q_fit.continuous_q_se(fit.q_step_se, step_s, dt_s)
    assignments = q_assignments(q)
    return {
        "logs": [str(p) for p in logs],
        "segments": len(segments),
        "transitions": fit.transitions,
        "observations": fit.observations,
        "iterations": fit.iterations,
        "log_likelihood": fit.log_likelihood,
        "step_s": step_s,
        "dt_s": dt_s,
        "q": q.tolist(),
        "q_se": q_se.tolist(),
        "r": fit.r.tolist(),
        "r_se": fit.r_se.tolist(),
        "set": assignments,
    }


def log_segments(path: Path, step_s: float, max_gap_s: float) -> tuple[list[Any], float]:
    """The measurement segments of one log (module notes) and its filter step dt."""
    import numpy as np

    from sat_replay.log import topics
    from sat_replay.log.reader import MissionReader
    from sat_replay.replay.flight_world import flight_params
    from sat_replay.replay.world_of import is_imported, log_world
    from sat_replay.types import NO_TARGET

    with MissionReader(path) as reader:
        config = reader.config
        have = set(reader.summary.topics)
        topic = topics.TRUTH_DETECTIONS if topics.TRUTH_DETECTIONS in have else topics.DETECTIONS
        by_target: dict[int, dict[int, tuple[float, float, float]]] = {}
        for _, _, scan in reader.messages([topic]):
            k = round(scan.t_s / step_s)
            off = abs(scan.t_s - k * step_s)
            for d in scan.detections:
                if d.target_id == NO_TARGET:
                    continue
                slot = by_target.setdefault(d.target_id, {})
                if k not in slot or off < slot[k][2]:
                    slot[k] = (d.x_m, d.y_m, off)
    if is_imported(config):
        area, dt_s = None, flight_params(config)[0].dt_s
    else:
        world = log_world(path, config)
        area, dt_s = world.area, world.dt_s
    period = np.array([area.width_m, area.height_m]) if area is not None and area.wrap else None
    out = []
    max_gap = max(1, round(max_gap_s / step_s))
    for slots in by_target.values():
        ks = sorted(slots)
        start = 0
        for i in range(1, len(ks) + 1):
            if i == len(ks) or ks[i] - ks[i - 1] > max_gap:
                run = ks[start:i]
                if len(run) >= 2:
                    out.append(_segment(run, slots, period))
                start = i
    return out, dt_s


def _segment(ks: list[int], slots: dict[int, tuple[float, float, float]], period: Any) -> Any:
    """(k, 2) measurements on the grid from ks[0] to ks[-1], NaN where missing, unwrapped."""
    import numpy as np

    y = np.full((ks[-1] - ks[0] + 1, 2), np.nan)
    for k in ks:
        y[k - ks[0]] = slots[k][:2]
    if period is not None:
        rows = np.flatnonzero(~np.isnan(y[:, 0]))
        steps = np.diff(y[rows], axis=0)
        steps -= period * np.rint(steps / period)  # the shortest periodic step (5.7.1)
        y[rows[1:]] = y[rows[0]] + np.cumsum(steps, axis=0)
    return y


def _print(result: dict[str, Any]) -> None:
    from rich.console import Console

    console = Console()
    console.print(
        f"{result['segments']} segments, {result['transitions']} transitions, "
        f"{result['observations']} observations, {result['iterations']} EM iterations "
        f"(step {result['step_s']:g} s, filter dt {result['dt_s']:g} s)"
    )
    for name, key in (("Q (5.1), continuous", "q"), ("R (5.3), m^2", "r")):
        console.print(f"{name}, with standard errors:")
        for row, se in zip(result[key], result[key + "_se"], strict=True):
            console.print(
                "  " + "  ".join(f"{v:11.4g} ±{s:9.2g}" for v, s in zip(row, se, strict=True))
            )
    console.print(" ".join(f"--set {a}" for a in result["set"]))
