"""Where a mission log comes from: the SHA-256 of its input files and the software versions.

Both go into the log's :class:`~sat_replay.types.MissionConfig` (``provenance`` and
``software``), so a log says what made it.
"""

from __future__ import annotations

import contextlib
import hashlib
import platform
from collections.abc import Iterable
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

from sat_replay import __version__

MISSION_DISTRIBUTIONS = (
    "numpy",
    "scipy",
    "casadi",
    "pulp",
    "highspy",
    "filterpy",
    "mcap",
    "polars",
    "pyproj",
    "rerun-sdk",
)
"""The distributions a simulated or replayed mission depends on (pyproj: the /fix view)."""
IMPORT_DISTRIBUTIONS = ("pymavlink", "pyulog", "pyproj", "numpy")
"""The distributions an imported flight log depends on."""
_BLOCK_BYTES = 1 << 20


def file_sha256(path: Path) -> str:
    """The hex SHA-256 of a file's bytes, read a block at a time."""
    digest = hashlib.sha256()
    with path.open("rb") as fh:
        for block in iter(lambda: fh.read(_BLOCK_BYTES), b""):
            digest.update(block)
    return digest.hexdigest()


def software_versions(distributions: Iterable[str] = MISSION_DISTRIBUTIONS) -> dict[str, str]:
    """{name: version} of sat_replay, Python and the installed ``distributions`` (one that is
    not installed is left out)."""
    out = {"sat_replay": __version__, "python": platform.python_version()}
    for dist in distributions:
        with contextlib.suppress(PackageNotFoundError):
            out[dist] = version(dist)
    return out
