"""Monte Carlo campaigns: many simulated missions over a grid of settings, run on Dask and
streamed to a Parquet dataset folder (``spec`` the grid and seeds, ``execute`` one run on a
worker, ``runner`` the Dask client, ``store`` the folder and ``--resume``, ``plot`` Figs.
5.10 / 5.11)."""

from sat_replay.campaign.plot import paired_gain, plot_campaign, summarize
from sat_replay.campaign.runner import CampaignCallbacks, CampaignReport, run_campaign
from sat_replay.campaign.spec import CampaignSpec, RunTask, derive_seed, parse_axes
from sat_replay.campaign.store import load_results

__all__ = [
    "CampaignCallbacks",
    "CampaignReport",
    "CampaignSpec",
    "RunTask",
    "derive_seed",
    "load_results",
    "paired_gain",
    "parse_axes",
    "plot_campaign",
    "run_campaign",
    "summarize",
]
