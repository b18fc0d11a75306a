"""Budgets and bounds for the fuzz tests (marked ``fuzz``).

In the normal suite each fuzz test runs the few examples it asks for (the whole fuzz set costs
seconds); ``make fuzz`` sets ``SAT_REPLAY_FUZZ_EXAMPLES`` and each runs that many (a costly one,
a share of them). Every command a fuzz test runs on a mutated input is bounded in time
(:func:`within`); memory is measured in a fresh process (:func:`peak_rss_bytes`).
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

from hypothesis import HealthCheck, settings

FUZZ_EXAMPLES = int(os.environ.get("SAT_REPLAY_FUZZ_EXAMPLES", "0") or 0)
"""Examples per fuzz test under ``make fuzz``; 0 in the normal suite."""


def fuzz_settings(examples: int, share: float = 1.0) -> settings:
    """Hypothesis settings: ``examples`` examples in the suite, ``share`` of
    :data:`FUZZ_EXAMPLES` (if more) under ``make fuzz``."""
    return settings(
        max_examples=max(examples, round(share * FUZZ_EXAMPLES)),
        deadline=None,
        suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
    )


class TookTooLong(Exception):
    """A command ran past its bound: it hangs, or loops for ever on its input."""


@contextlib.contextmanager
def within(seconds: float, what: str) -> Iterator[None]:
    """Raise :class:`TookTooLong` in the block once ``seconds`` of wall time have passed."""

    def expire(signum: int, frame: object) -> None:
        raise TookTooLong(f"{what} took more than {seconds} s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


_MEASURE = """
import json, resource, sys
from sat_replay.cli.app import main
try:
    main(sys.argv[1:])
except SystemExit as exc:
    code = exc.code or 0
else:
    code = 0
peak_kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({"code": code, "peak_rss_bytes": peak_kib * 1024}), file=sys.stderr)
"""


def peak_rss_bytes(argv: list[str], cwd: Path, timeout_s: float = 120.0) -> tuple[int, int]:
    """(exit code, peak resident memory in bytes) of ``sat-replay ARGV`` in a fresh process."""
    proc = subprocess.run(
        [sys.executable, "-c", _MEASURE, *argv],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=timeout_s,
        env={**os.environ, "RERUN_ANALYTICS": "0"},
        check=False,
    )
    last = proc.stderr.strip().splitlines()[-1]
    found = json.loads(last)
    return int(found["code"]), int(found["peak_rss_bytes"])
