"""Stopping on a signal: SIGINT (Ctrl-C), SIGTERM and SIGHUP ask the running command to stop.

The CLI calls :func:`install` once, in the main thread. What a first signal does depends on
where the program is:

- inside :func:`polling` (the mission loop, a campaign waiting for its runs), the signal only
  sets the stop request; the code asks :func:`requested` at its checkpoints (every mission
  step, every solver iteration through the solvers' interrupt callbacks, every round of a
  branch-and-cut) and ends its work as cut short, finishing what it writes;
- anywhere else it raises :class:`Interrupted` (a ``KeyboardInterrupt``) at once, so a command
  without checkpoints stops where it is and removes its partial outputs
  (:mod:`sat_replay.outputs`).

Either way the three signals are reset to the system's default action at the first one: a
second signal ends the process at once, even inside a solver that never returns to Python (a
mission's recorder process, :mod:`sat_replay.mission.recorder_process`, then finishes the log
with what it was sent). A signal that was ignored when the program started (``nohup``,
``trap '' INT``) stays ignored. After a stop request the command exits with
:func:`exit_code`, 128 + the signal number: 130 for SIGINT, 143 for SIGTERM, 129 for SIGHUP
(which is handled as SIGTERM: a closed terminal or a lost SSH session ends a mission cleanly).

:func:`request` sets the stop request without a signal (tests, a program embedding the tool).
"""

from __future__ import annotations

import contextlib
import signal
from collections.abc import Iterator
from types import FrameType

SIGNALS: tuple[signal.Signals, ...] = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
"""The signals that ask for a stop."""


class Interrupted(KeyboardInterrupt):
    """Raised by a stop signal outside :func:`polling`."""


class _State:
    """No lock: the handler runs in the main thread, between two bytecodes of whatever holds
    it, and every update here is one assignment."""

    def __init__(self) -> None:
        self.signum: int | None = None
        self.polling = 0
        self.installed: dict[int, object] = {}


_state = _State()
_requested = False
"""Mirrors ``_state.signum is not None``: a bare global, read at every mission step."""


def requested() -> bool:
    """True once a stop was requested (a signal, or :func:`request`)."""
    return _requested


def signal_name() -> str:
    """The name of the signal that asked for the stop ("SIGINT", ...); "" before any."""
    signum = _state.signum
    if signum is None:
        return ""
    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"


def exit_code() -> int | None:
    """128 + the number of the signal that asked for the stop; None before any."""
    signum = _state.signum
    return None if signum is None else 128 + signum


def request(signum: int = signal.SIGINT) -> None:
    """Ask for a stop as signal ``signum`` would (the first request is the one kept)."""
    global _requested
    if _state.signum is None:
        _state.signum = int(signum)
    _requested = True


def reset() -> None:
    """Forget the stop request (tests; a program that runs several commands)."""
    global _requested
    _state.signum = None
    _requested = False


def install() -> None:
    """Handle :data:`SIGNALS` as the module docstring says (main thread only; signals ignored
    at start stay ignored). Idempotent."""
    for sig in SIGNALS:
        if sig in _state.installed:
            continue
        previous = signal.getsignal(sig)
        if previous is signal.SIG_IGN:
            continue
        signal.signal(sig, _handle)
        _state.installed[sig] = previous


def uninstall() -> None:
    """Put back the handlers :func:`install` replaced."""
    for sig, previous in list(_state.installed.items()):
        signal.signal(sig, previous)  # type: ignore[arg-type]
        del _state.installed[sig]


@contextlib.contextmanager
def polling() -> Iterator[None]:
    """Inside this block a stop signal only sets the request: the block checks
    :func:`requested` itself. A request made before the block is not forgotten."""
    _state.polling += 1
    try:
        yield
    finally:
        _state.polling -= 1


def _handle(signum: int, frame: FrameType | None) -> None:
    request(signum)
    for sig in _state.installed:  # a second signal ends the process at once
        signal.signal(sig, signal.SIG_DFL)
    if _state.polling == 0:
        raise Interrupted(signal_name())
