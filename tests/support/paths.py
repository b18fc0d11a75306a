"""Where the tests find the repository, its sample logs and the outside data beside the clone."""

from __future__ import annotations

from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
LOGS = REPO / "logs"
SHARED_DATA = REPO.parent / "shared" / "data"
