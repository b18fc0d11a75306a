"""What the log-reading libraries print, kept off the command's own output.

pymavlink reports corrupt bytes one line per byte, from Python and from its C indexer; pyulog
prints what it finds wrong in a damaged file (``Found sync at ...``, ``File corruption
detected``). Either would break ``import --json``, whose standard output is the JSON alone. So
both the Python streams (``sys.stdout``, ``sys.stderr``) and the process's file descriptors 1
and 2 are redirected while a library reads: pymavlink's lines are dropped (the importer reports
what was skipped from the record coverage instead), pyulog's are kept as the import's warnings,
one line each, repeats counted, at most ``MAX_LINES``.
"""

from __future__ import annotations

import contextlib
import io
import os
import sys
import tempfile
from collections import Counter
from collections.abc import Iterator
from typing import IO

MAX_LINES = 10
"""Distinct lines kept of what a library printed; the rest are counted."""
MAX_KEPT_CHARS = 64 * 1024
"""Characters of printed text kept (the first ones): what a library prints about a damaged file
grows with the damage, the memory kept for it does not."""


class _BoundedText(io.TextIOBase):
    """A text stream that keeps the first ``MAX_KEPT_CHARS`` characters written to it."""

    def __init__(self) -> None:
        super().__init__()
        self._parts: list[str] = []
        self._kept = 0

    def writable(self) -> bool:
        return True

    def write(self, text: str) -> int:
        room = MAX_KEPT_CHARS - self._kept
        if room > 0:
            self._parts.append(text[:room])
            self._kept += min(room, len(text))
        return len(text)

    def text(self) -> str:
        return "".join(self._parts)


class PrintedOutput:
    """What was printed while a library read a file (filled in when the block ends)."""

    def __init__(self) -> None:
        self.text = ""

    def lines(self) -> tuple[str, ...]:
        """The distinct non-empty lines in the order first printed, ``(xN)`` after a line
        printed N > 1 times, at most ``MAX_LINES`` of them and a count of the rest."""
        counts = Counter(line.strip() for line in self.text.splitlines() if line.strip())
        out = [f"{line} (x{n})" if n > 1 else line for line, n in counts.items()]
        if len(out) > MAX_LINES:
            out = [*out[:MAX_LINES], f"and {len(out) - MAX_LINES} other line(s)"]
        return tuple(out)


@contextlib.contextmanager
def captured_output(keep: bool = True) -> Iterator[PrintedOutput]:
    """Redirect what is printed in the block (Python streams and file descriptors 1 and 2);
    with ``keep`` the yielded :class:`PrintedOutput` holds it when the block ends, else it is
    dropped."""
    printed = PrintedOutput()
    python_sink = _BoundedText()
    sys.stdout.flush()
    sys.stderr.flush()
    with contextlib.ExitStack() as stack:
        fd_sink = stack.enter_context(_fd_sink(keep))
        saved = _redirect_fds(fd_sink)
        try:
            with contextlib.redirect_stdout(python_sink), contextlib.redirect_stderr(python_sink):
                yield printed
        finally:
            _restore_fds(saved)
            if keep:
                printed.text = python_sink.text() + _read_start(fd_sink)


def quiet() -> contextlib.AbstractContextManager[PrintedOutput]:
    """Drop what is printed in the block (see :func:`captured_output`)."""
    return captured_output(keep=False)


@contextlib.contextmanager
def _fd_sink(keep: bool) -> Iterator[IO[bytes]]:
    """Where descriptors 1 and 2 go: a temporary file to read back, or the null device."""
    if keep:
        with tempfile.TemporaryFile() as sink:
            yield sink
    else:
        with open(os.devnull, "wb") as sink:
            yield sink


def _redirect_fds(sink: IO[bytes]) -> tuple[int, int] | None:
    """Point descriptors 1 and 2 at ``sink``; their saved copies (None when the process has no
    standard streams to redirect)."""
    try:
        saved = (os.dup(1), os.dup(2))
    except OSError:
        return None
    os.dup2(sink.fileno(), 1)
    os.dup2(sink.fileno(), 2)
    return saved


def _restore_fds(saved: tuple[int, int] | None) -> None:
    if saved is None:
        return
    os.dup2(saved[0], 1)
    os.dup2(saved[1], 2)
    os.close(saved[0])
    os.close(saved[1])


def _read_start(sink: IO[bytes]) -> str:
    sink.flush()
    sink.seek(0)
    return sink.read(MAX_KEPT_CHARS).decode("utf-8", errors="replace")
