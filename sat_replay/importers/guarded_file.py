"""A binary file for a reading library that stops it when it goes round in circles.

pyulog recovers from a damaged ULog by seeking back and reading again one byte further on; when
the damage is a message header whose size runs past the end of the file, its seek back goes
further than the read went forward, and it reads the same bytes for ever. A reader that makes
progress reaches bytes further into the file again and again: even walking damaged bytes one by
one, re-reading the up to 64 KiB a bad header claims each time, it passes its furthest point
within about 2 x 65 538 reads, and reading the whole file again (from a damaged offset) takes
fewer reads than the file has bytes. So a run of more reads than ``STALL_READS`` plus the file's
size that get no further than the furthest byte read before is a loop, and
:class:`StalledReadError` ends it: the work stays bounded by the file's size.
"""

from __future__ import annotations

import io
import os
from typing import BinaryIO

STALL_READS = 200_000
"""Reads in a row that reach no byte further than read before, on top of the file's size in
bytes, after which a reader is taken to loop (1.5 times what a walk over damaged bytes needs)."""


class StalledReadError(Exception):
    """The reader read too many times without getting further into the file (see the module
    docstring). Not an OSError or ValueError: a library's own recovery must not catch it."""

    def __init__(self, furthest: int) -> None:
        self.furthest = furthest
        super().__init__(
            f"the reader went round in circles over damaged bytes before byte {furthest}"
        )


class GuardedFile(io.RawIOBase):
    """A binary ``file`` opened for reading, whose ``read`` raises :class:`StalledReadError`
    (see the module docstring); ``seek`` and ``tell`` are the file's own. Closing it leaves
    ``file`` open: its opener closes it."""

    def __init__(self, file: BinaryIO) -> None:
        super().__init__()
        self._file = file
        self._limit = STALL_READS + os.fstat(file.fileno()).st_size
        self._furthest = 0
        self._stalled = 0

    def readable(self) -> bool:
        return True

    def seekable(self) -> bool:
        return True

    def read(self, size: int = -1) -> bytes:
        data = self._file.read(size)
        end = self._file.tell()
        if end > self._furthest:
            self._furthest = end
            self._stalled = 0
        else:
            self._stalled += 1
            if self._stalled > self._limit:
                raise StalledReadError(self._furthest)
        return data or b""

    def seek(self, offset: int, whence: int = io.SEEK_SET) -> int:
        return self._file.seek(offset, whence)

    def tell(self) -> int:
        return self._file.tell()
