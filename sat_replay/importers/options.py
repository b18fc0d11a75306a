"""The import options that do not depend on the log, checked before it is read."""

from __future__ import annotations

import math
from pathlib import Path

from sat_replay.importers.errors import ImportOptionError
from sat_replay.importers.virtual_targets import check_targets_spec


def check_import_options(
    *,
    start_s: float = 0.0,
    end_s: float | None = None,
    targets: str | None = None,
    fov_radius_m: float | None = None,
    seed: int = 0,
) -> None:
    """Refuse a bad ``--start``/``--end`` window, ``--targets``, ``--fov`` or ``--seed``.

    Raises ImportOptionError or TargetSpecError naming the option.
    """
    if not (math.isfinite(start_s) and start_s >= 0.0):
        raise ImportOptionError("--start", f"must be a finite number of s >= 0, got {start_s}")
    if end_s is not None and not end_s >= start_s:  # NaN is neither
        raise ImportOptionError("--end", f"must be at or after --start ({start_s:g} s): {end_s}")
    if seed < 0:
        raise ImportOptionError("--seed", f"must be >= 0, got {seed}")
    if fov_radius_m is not None:
        if targets is None:
            raise ImportOptionError("--fov", "needs --targets (the FOV is the simulated sensor's)")
        if not (math.isfinite(fov_radius_m) and fov_radius_m > 0):
            raise ImportOptionError("--fov", f"must be a positive number of m, got {fov_radius_m}")
    if targets is not None:
        check_targets_spec(targets)


def target_inputs(targets: str | None) -> list[Path]:
    """The file ``--targets`` reads, if it names one (an output must not be it)."""
    return [Path(targets)] if targets is not None and Path(targets).is_file() else []
