"""Output files: one policy for every command.

- An output is written to ``NAME.partial`` beside its final name and renamed into place
  (``os.replace``, after an fsync) only when it is complete. A run that fails removes its
  partial file and leaves an existing file of the final name as it was; a run stopped by
  Ctrl-C or SIGTERM finishes what it writes (a mission log says it was cut short, and when) and
  renames it into place like a complete one. Only a process killed outright (SIGKILL, power
  loss) leaves ``NAME.partial`` behind: a mission log there reads as cut short, and
  ``sat-replay recover`` makes a complete log of it.
- An existing file of the final name is replaced when the new one is complete: commands do not
  ask before overwriting, and never touch the old file before then.
- An output is never one of the command's inputs, under any name (the same path, a symbolic
  link, a hard link): that is refused before any work, as is an output whose folder does not
  exist or cannot be written, or whose name is a folder.

Each refusal is an :class:`OutputError` (one line, exit code 2).
"""

from __future__ import annotations

import contextlib
import errno
import os
from collections.abc import Iterator, Sequence
from pathlib import Path

from sat_replay.durable import fsync_dir, fsync_file
from sat_replay.errors import SatReplayError

PARTIAL_SUFFIX = ".partial"


class OutputError(SatReplayError):
    """An output that cannot be written where asked, or that would overwrite an input."""


def partial_path(path: Path) -> Path:
    """Where ``path`` is written until it is complete: ``NAME.partial`` beside it."""
    return path.with_name(path.name + PARTIAL_SUFFIX)


def check_output(path: Path, inputs: Sequence[Path] = (), what: str = "output") -> None:
    """Refuse ``path`` as an output before any work is done (see the module docstring)."""
    if path.is_dir():
        raise OutputError(f"{what} {path} is a folder; give a file name")
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise OutputError(f"{what} {path}: folder {folder} does not exist")
    if not _writable(folder):
        raise OutputError(f"{what} {path}: folder {folder} is not writable")
    for source in inputs:
        if _same_file(path, source):
            raise OutputError(f"{what} {path} is the input {source}; write to another file")


def check_output_dir(path: Path, what: str = "output folder") -> None:
    """Refuse a folder that a command is to write into: an existing file, or an unwritable place
    (the folder is made when missing, so its nearest existing parent must be writable)."""
    if path.exists() and not path.is_dir():
        raise OutputError(f"{what} {path} is a file, not a folder")
    existing = path
    while not existing.exists():
        existing = existing.parent
    if not _writable(existing):
        raise OutputError(f"{what} {path}: {existing} is not writable")


def _writable(folder: Path) -> bool:
    """Whether a file can be made in ``folder``: tried, since permission bits do not tell for
    root, read-only mounts or immutable folders."""
    probe = folder / f".sat-replay-probe-{os.getpid()}"
    try:
        fd = os.open(probe, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o600)
    except FileExistsError:
        return True
    except OSError:
        return False
    os.close(fd)
    with contextlib.suppress(OSError):
        os.unlink(probe)
    return True


def _same_file(a: Path, b: Path) -> bool:
    try:
        return os.path.samefile(a, b)  # same device and inode: symlinks and hard links too
    except OSError:  # one is not there yet (two outputs of one command): the same name
        return a.resolve() == b.resolve()


def publish(partial: Path, path: Path) -> None:
    """Rename the complete ``partial`` to ``path``, durably (data, then the directory entry)."""
    fsync_file(partial)
    os.replace(partial, path)
    fsync_dir(path.parent if str(path.parent) else Path("."))


@contextlib.contextmanager
def atomic_output(
    path: Path, inputs: Sequence[Path] = (), what: str = "output", keep_on_error: bool = False
) -> Iterator[Path]:
    """Yield the partial path to write ``path`` to; rename it into place when the block ends
    normally, remove it when the block raises (unless ``keep_on_error``: a live recording keeps
    what it holds). A write error (disk full, ...) becomes one :class:`OutputError` line."""
    check_output(path, inputs, what)
    partial = partial_path(path)
    try:
        yield partial
        publish(partial, path)
    except BaseException as exc:
        if not keep_on_error:
            with contextlib.suppress(OSError):
                partial.unlink()
        if isinstance(exc, OSError) and not isinstance(exc, SatReplayError):
            raise write_error(path, exc, what) from None
        raise


def write_error(path: Path, exc: OSError, what: str = "output") -> OutputError:
    """One line for an OS error met while writing ``path`` (disk full, permissions, ...)."""
    reason = exc.strerror or errno.errorcode.get(exc.errno or 0, "") or str(exc)
    return OutputError(f"cannot write {what} {path}: {reason}")
