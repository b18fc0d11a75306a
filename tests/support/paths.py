"""Where the tests find the repository, its sample logs and the outside data beside the clone."""

from __future__ import annotations

from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
LOGS = REPO / "logs"
_BESIDE = [REPO.parent / "shared" / "data", REPO.parent.parent / "shared" / "data"]
SHARED_DATA = next((p for p in _BESIDE if p.is_dir()), _BESIDE[0])
"""../shared/data beside the clone, or beside the folder of the clone (a git worktree)."""
