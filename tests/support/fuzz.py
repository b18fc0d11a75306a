"""The budget of the fuzz tests, and running a command in this process within a time bound.

In the normal suite each fuzz test draws a few examples, from a fixed seed (``derandomize``), so
CI stays fast and repeatable; ``make fuzz`` sets ``SAT_REPLAY_FUZZ_EXAMPLES`` to draw many,
at random."""

from __future__ import annotations

import contextlib
import io
import os
import signal
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

from hypothesis import HealthCheck, settings

FUZZ_EXAMPLES_ENV = "SAT_REPLAY_FUZZ_EXAMPLES"


def fuzz_settings(ci_examples: int, share: float = 1.0) -> Any:
    """Hypothesis settings: ``ci_examples`` from a fixed seed, or ``share`` of
    ``SAT_REPLAY_FUZZ_EXAMPLES`` (a costly test: a part of them) at random when it is set."""
    long_run = os.environ.get(FUZZ_EXAMPLES_ENV)
    return settings(
        max_examples=max(ci_examples, round(share * int(long_run))) if long_run else ci_examples,
        derandomize=not long_run,
        deadline=None,
        database=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    )


class TookTooLong(BaseException):
    """A command ran past its time bound (a BaseException: nothing on the way catches it)."""


@contextlib.contextmanager
def time_bound(seconds: float) -> Iterator[None]:
    def expire(signum: int, frame: Any) -> None:
        raise TookTooLong(f"still running after {seconds} s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


@dataclass(frozen=True)
class Run:
    code: int
    stdout: str
    stderr: str


def run_cli(args: list[str], seconds: float = 60.0) -> Run:
    """``sat-replay ARGS`` in this process, as ``main`` runs it: its exit code and output. Any
    exception other than the SystemExit of a one-line error is a traceback and propagates,
    failing the test; so does a run past ``seconds``."""
    from sat_replay.cli.app import main

    out, err = io.StringIO(), io.StringIO()
    code = 0
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), time_bound(seconds):
        try:
            main(args)
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    return Run(code, out.getvalue(), err.getvalue())
