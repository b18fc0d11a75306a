"""The output policy: partial file beside the target, rename when complete, inputs protected."""

from __future__ import annotations

import errno
import os
from pathlib import Path

import pytest

from sat_replay.outputs import (
    OutputError,
    atomic_output,
    check_output,
    check_output_dir,
    partial_path,
)
from tests.support.fs import unwritable_dir


def test_complete_output_replaces_the_old_one_and_leaves_no_partial(tmp_path: Path) -> None:
    out = tmp_path / "a.mcap"
    out.write_bytes(b"old")
    with atomic_output(out) as partial:
        assert partial == partial_path(out) and partial.name == "a.mcap.partial"
        partial.write_bytes(b"new")
        assert out.read_bytes() == b"old"  # untouched until complete
    assert out.read_bytes() == b"new"
    assert not partial_path(out).exists()


def test_failed_output_keeps_the_old_file_and_removes_the_partial(tmp_path: Path) -> None:
    out = tmp_path / "a.mcap"
    out.write_bytes(b"old")
    with pytest.raises(RuntimeError), atomic_output(out) as partial:
        partial.write_bytes(b"half")
        raise RuntimeError("planner bug")
    assert out.read_bytes() == b"old"
    assert not partial_path(out).exists()


def test_keep_on_error_keeps_what_was_written(tmp_path: Path) -> None:
    out = tmp_path / "live.mcap"
    with pytest.raises(KeyboardInterrupt), atomic_output(out, keep_on_error=True) as partial:
        partial.write_bytes(b"flight")
        raise KeyboardInterrupt
    assert partial_path(out).read_bytes() == b"flight" and not out.exists()


def test_disk_full_is_one_line(tmp_path: Path) -> None:
    out = tmp_path / "a.mcap"
    with pytest.raises(OutputError, match=r"cannot write output .*a\.mcap: No space left"):  # noqa: SIM117
        with atomic_output(out):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    assert not out.exists() and not partial_path(out).exists()


@pytest.mark.parametrize("link", ["same", "symlink", "hardlink"])
def test_an_input_is_never_an_output(tmp_path: Path, link: str) -> None:
    source = tmp_path / "in.mcap"
    source.write_bytes(b"precious")
    out = source
    if link == "symlink":
        out = tmp_path / "sym.mcap"
        out.symlink_to(source)
    elif link == "hardlink":
        out = tmp_path / "hard.mcap"
        os.link(source, out)
    with pytest.raises(OutputError, match="is the input"):
        check_output(out, [source])
    assert source.read_bytes() == b"precious"


def test_folders_that_cannot_take_the_output(tmp_path: Path) -> None:
    with pytest.raises(OutputError, match="does not exist"):
        check_output(tmp_path / "missing" / "a.mcap")
    with pytest.raises(OutputError, match="is a folder"):
        check_output(tmp_path)
    (tmp_path / "file").write_bytes(b"")
    with pytest.raises(OutputError, match="is a file, not a folder"):
        check_output_dir(tmp_path / "file")
    check_output_dir(tmp_path / "new" / "deeper")  # made later by the command: fine


def test_read_only_folder_is_refused(tmp_path: Path) -> None:
    with unwritable_dir(tmp_path / "ro") as ro:
        with pytest.raises(OutputError, match="not writable"):
            check_output(ro / "a.mcap")
        with pytest.raises(OutputError, match="not writable"):
            check_output_dir(ro / "sub")
