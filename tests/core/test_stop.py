"""sat_replay.stop: a stop signal sets the request inside ``polling`` and raises elsewhere, the
second one ends the process at once, and signals ignored at start stay ignored."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
from collections.abc import Iterator

import pytest

from sat_replay import stop


@pytest.fixture
def handlers() -> Iterator[None]:
    """The stop handlers installed in this process for one test, pytest's put back after."""
    saved = {sig: signal.getsignal(sig) for sig in stop.SIGNALS}
    for sig in stop.SIGNALS:  # as a process started from a terminal has them, not as nohup or
        signal.signal(sig, signal.SIG_DFL)  # a background job's `&` leaves them (ignored)
    stop.reset()
    stop.install()
    try:
        yield
    finally:
        stop.uninstall()
        for sig, handler in saved.items():
            signal.signal(sig, handler)
        stop.reset()


def test_a_signal_inside_polling_only_sets_the_request(handlers: None) -> None:
    with stop.polling():
        os.kill(os.getpid(), signal.SIGTERM)
        assert stop.requested()
    assert (stop.signal_name(), stop.exit_code()) == ("SIGTERM", 143)


def test_a_signal_outside_polling_raises_a_keyboard_interrupt(handlers: None) -> None:
    with pytest.raises(KeyboardInterrupt):
        os.kill(os.getpid(), signal.SIGINT)
        for _ in range(1000):  # the handler runs between two bytecodes
            pass
    assert (stop.signal_name(), stop.exit_code()) == ("SIGINT", 130)


def test_sighup_is_a_stop_request_like_sigterm(handlers: None) -> None:
    with stop.polling():
        os.kill(os.getpid(), signal.SIGHUP)
    assert (stop.requested(), stop.exit_code()) == (True, 129)


def test_after_the_first_signal_the_next_one_takes_the_default_action(handlers: None) -> None:
    with stop.polling():
        os.kill(os.getpid(), signal.SIGINT)
    assert all(signal.getsignal(sig) is signal.SIG_DFL for sig in stop.SIGNALS)


def test_the_first_request_is_the_one_kept() -> None:
    stop.reset()
    stop.request(signal.SIGTERM)
    stop.request(signal.SIGINT)
    assert stop.signal_name() == "SIGTERM"
    stop.reset()
    assert not stop.requested() and stop.exit_code() is None and stop.signal_name() == ""


def _run(code: str, ignore_int: bool = False) -> subprocess.CompletedProcess[str]:
    def dispositions() -> None:  # the child's, whatever the test runner inherited
        for sig in stop.SIGNALS:
            ignored = ignore_int and sig == signal.SIGINT
            signal.signal(sig, signal.SIG_IGN if ignored else signal.SIG_DFL)

    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=60,
        preexec_fn=dispositions,
    )


def test_a_second_signal_ends_the_process_at_once_even_in_native_code() -> None:
    result = _run(
        """
        import os, signal, time
        from sat_replay import stop
        stop.install()
        with stop.polling():
            os.kill(os.getpid(), signal.SIGINT)
            print("first", stop.requested(), flush=True)
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(30)  # native code: no Python handler would run before it returns
        print("not reached")
        """
    )
    assert result.stdout == "first True\n"
    assert result.returncode == -signal.SIGINT


def test_a_signal_ignored_at_start_stays_ignored() -> None:
    result = _run(
        """
        import os, signal
        from sat_replay import stop
        stop.install()
        os.kill(os.getpid(), signal.SIGINT)
        print(stop.requested(), signal.getsignal(signal.SIGINT) is signal.SIG_IGN)
        """,
        ignore_int=True,
    )
    assert result.returncode == 0 and result.stdout.split() == ["False", "True"]
