"""The import options that do not depend on the log, with their ranges, checked before the log
is read."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from sat_replay.importers.errors import ImportOptionError
from sat_replay.importers.virtual_targets import check_targets_spec
from sat_replay.params import DIMENSIONLESS, Params, param
from sat_replay.scenarios import fields

OPTION_OF = {
    "seed": "--seed",
    "fov_radius_m": "--fov",
    "start_s": "--start",
    "end_s": "--end",
}


@dataclass(frozen=True)
class ImportOptions(Params):
    """The numbers of ``sat-replay import`` that are the user's, not the log's."""

    owner = "import"

    seed: int = param(
        0,
        "seed of the virtual targets and the sensor noise",
        DIMENSIONLESS,
        min=0,
        max=fields.MAX_SEED,
    )
    fov_radius_m: float = fields.fov_radius_m(150.0)
    start_s: float = param(
        0.0, "start of the window imported, after the first valid fix", "s", min=0.0
    )
    end_s: float = param(
        math.inf, "end of the window imported, after the first valid fix", "s", allow_inf=True
    )

    def validate(self) -> None:
        if not self.end_s >= self.start_s:
            self.fail("end_s", f"must be at or after --start ({self.start_s:g} s)")

    def fail(self, key: str, why: str) -> None:
        raise ImportOptionError(OPTION_OF[key], why)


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
    if fov_radius_m is not None and targets is None:
        raise ImportOptionError("--fov", "needs --targets (the FOV is the simulated sensor's)")
    ImportOptions(
        seed=seed,
        fov_radius_m=ImportOptions.fov_radius_m if fov_radius_m is None else fov_radius_m,
        start_s=start_s,
        end_s=math.inf if end_s is None else end_s,
    )
    if targets is not None:
        check_targets_spec(targets)


def target_inputs(targets: str | None) -> list[Path]:
    """The file ``--targets`` reads, if it names one (an output must not be it)."""
    return [Path(targets)] if targets is not None and Path(targets).is_file() else []
