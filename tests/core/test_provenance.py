"""Input digests and software versions, as a mission log records them."""

from __future__ import annotations

import hashlib
import platform
from importlib.metadata import version
from pathlib import Path

import sat_replay
from sat_replay.provenance import MISSION_DISTRIBUTIONS, file_sha256, software_versions


def test_file_digest_is_the_sha256_of_all_its_bytes(tmp_path: Path) -> None:
    empty, big = tmp_path / "empty", tmp_path / "big"
    empty.write_bytes(b"")
    data = bytes(range(256)) * (10 * 1024 + 3)  # 2.5 MiB: several read blocks and a part
    big.write_bytes(data)
    assert file_sha256(empty) == hashlib.sha256(b"").hexdigest()
    assert file_sha256(big) == hashlib.sha256(data).hexdigest()


def test_versions_name_the_toolkit_python_and_what_is_installed() -> None:
    versions = software_versions()
    assert versions["sat_replay"] == sat_replay.__version__
    assert versions["python"] == platform.python_version()
    assert versions["numpy"] == version("numpy") and versions["pyproj"] == version("pyproj")
    assert set(versions) <= {"sat_replay", "python", *MISSION_DISTRIBUTIONS}
    assert "no-such-distribution" not in software_versions(["no-such-distribution"])
