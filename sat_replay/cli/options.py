"""The numbers and choices of the commands' own options, with their ranges, checked before any
work. Each command's options are one :class:`~sat_replay.params.Params`, so a range is written
once (the scenario fields where the option is a scenario's parameter) and a bad value is one
line naming the option (:class:`OptionError`, exit code 2).

Light on purpose: the commands import this before their machinery.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar
from urllib.parse import urlsplit

from sat_replay.campaign.spec import SPREADS
from sat_replay.errors import OptionError
from sat_replay.params import DIMENSIONLESS, Params, param
from sat_replay.scenarios import fields

MAX_RUNS = 100_000
"""Runs per setting of a campaign: Fig. 5.10 uses 100; a grid is planners x settings x this."""
MAX_WORKERS = 1024
SCHEDULER_SCHEMES = ("tcp", "tls")
"""The Dask comms a ``--scheduler`` address may use (``inproc`` is not across processes)."""


class CommandOptions(Params):
    """Options of one command: ``fail`` names the option, not the field."""

    owner = "options"
    option_of: ClassVar[dict[str, str]] = {}

    def fail(self, key: str, why: str) -> None:
        raise OptionError(self.option_of.get(key, key), why)


@dataclass(frozen=True)
class MissionOptions(CommandOptions):
    """``simulate`` and ``demo``: the world seed and the mission length (None: the
    scenario's)."""

    option_of: ClassVar[dict[str, str]] = {"seed": "--seed", "duration_s": "--duration"}

    seed: int = fields.seed()
    duration_s: float = fields.duration_s(600.0)


def check_mission_options(seed: int, duration_s: float | None) -> None:
    MissionOptions(seed=seed, duration_s=600.0 if duration_s is None else duration_s)


@dataclass(frozen=True)
class CheckOptions(CommandOptions):
    """``check``: the allowed drop in the score H (5.35), itself in [0, 1]."""

    option_of: ClassVar[dict[str, str]] = {"tolerance": "--tolerance"}

    tolerance: float = param(
        0.02, "allowed drop in the score H (5.35), in units of H", DIMENSIONLESS, min=0, max=1
    )


@dataclass(frozen=True)
class CampaignOptions(CommandOptions):
    """``campaign``: its counts, seed, mission length and plot bars."""

    option_of: ClassVar[dict[str, str]] = {
        "runs": "--runs",
        "batch": "--batch",
        "workers": "--workers",
        "seed": "--seed",
        "duration_s": "--duration",
        "spread": "--spread",
    }

    runs: int = param(1, "runs per setting (world seeds)", DIMENSIONLESS, min=1, max=MAX_RUNS)
    batch: int = param(10, "rows per Parquet part file", DIMENSIONLESS, min=1, max=MAX_RUNS)
    workers: int = param(1, "local worker processes", DIMENSIONLESS, min=1, max=MAX_WORKERS)
    seed: int = param(0, "campaign seed", DIMENSIONLESS, min=0, max=fields.MAX_SEED)
    duration_s: float = fields.duration_s(600.0)
    spread: str = param("std", "plot bars", choices=SPREADS)


def check_campaign_options(
    runs: int, batch: int, workers: int | None, seed: int, duration_s: float | None, spread: str
) -> None:
    CampaignOptions(
        runs=runs,
        batch=batch,
        workers=1 if workers is None else workers,
        seed=seed,
        duration_s=600.0 if duration_s is None else duration_s,
        spread=spread,
    )


def check_scheduler(address: str) -> None:
    """A Dask scheduler address: ``tcp://HOST:PORT`` (or ``tls://``), the port a number."""
    why = f"must be {'|'.join(SCHEDULER_SCHEMES)}://HOST:PORT, got {address!r}"
    parts = urlsplit(address)
    if parts.scheme not in SCHEDULER_SCHEMES or not parts.hostname or parts.path:
        raise OptionError("--scheduler", why)
    try:
        port = parts.port
    except ValueError:
        raise OptionError("--scheduler", why) from None
    if port is None or port == 0:
        raise OptionError("--scheduler", why)
