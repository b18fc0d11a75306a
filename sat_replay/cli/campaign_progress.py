"""The campaign's progress bar: a rich bar over the runs, with the count of failed runs."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from rich.progress import Progress

from sat_replay.campaign.runner import CampaignCallbacks


class ProgressBar(CampaignCallbacks):
    """Advances ``progress`` by one run per result and logs each run's score or error."""

    def __init__(self, progress: Progress) -> None:
        self.progress = progress
        self.task = progress.add_task("campaign", total=None, failed=0)
        self.failed = 0

    def on_start(self, total: int, skipped: int) -> None:
        note = f" ({skipped} already done)" if skipped else ""
        self.progress.update(self.task, total=total, description=f"campaign{note}")

    def on_result(self, row: Mapping[str, Any]) -> None:
        self.failed += row["error"] is not None
        self.progress.update(self.task, advance=1, failed=self.failed)
        if self.progress.disable:
            return
        what = f"[red]failed: {row['error']}" if row["error"] else f"H = {row['score_H']:.3f}"
        self.progress.console.log(
            f"{row['planner']} {row['setting']} run {row['run']}: {what}", highlight=False
        )
