"""Mutation fuzzing of every importer's real input (:mod:`tests.importers.mutations`): each
mutant imports (exit 0, a valid log, bad data dropped and counted) or is refused in one line
(exit 2), with no traceback, no hang, no partial log under the output's name, an existing output
untouched on failure, and nothing on stdout with ``--json`` but the JSON.

The normal suite runs a few examples of each (about 15 s in all); ``make fuzz`` runs
``SAT_REPLAY_FUZZ_EXAMPLES`` of each.
"""

from __future__ import annotations

import functools
import os
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.importers.mutations import (
    BINARY_SEEDS,
    binary_edits,
    csv_edits,
    csv_mutated,
    csv_seeds,
    mutated,
    seed_bytes,
)
from tests.importers.outcomes import assert_kept_promise, import_argv, run_import, with_sentinel
from tests.support.paths import SHARED_DATA

pytestmark = pytest.mark.fuzz

FUZZ_EXAMPLES = int(os.environ.get("SAT_REPLAY_FUZZ_EXAMPLES", "0"))
"""Examples of each fuzz test under ``make fuzz``; 0: the normal suite's few."""


def budget(examples_in_ci: int) -> settings:
    return settings(
        max_examples=FUZZ_EXAMPLES or examples_in_ci,
        deadline=None,
        suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
    )


def _need(name: str) -> Path:
    path = SHARED_DATA / name
    if not path.is_file():
        pytest.skip(f"shared test data not found: {path}")
    return path


@functools.cache
def _binary_seed(name: str) -> bytes:
    return seed_bytes(SHARED_DATA, name)


@functools.cache
def _csv_seed() -> tuple[str, str]:
    return csv_seeds(SHARED_DATA)


targets = st.sampled_from([None, "ny-alesund"])
BINARY_CASES = [
    # seed, kind, suffix, position sources, CI examples (an import of the seed takes ~1 s for
    # the DataFlash log, ~0.3 s for the others)
    ("flights/dronekit_la_log171.bin", "ardupilot", ".bin", ["gps"], 5),
    ("flights/uavlogviewer_vtol.tlog", "ardupilot", ".tlog", ["gps", "nav"], 10),
    ("flights/sample_px4_events.ulg", "px4", ".ulg", ["gps", "nav"], 15),
]
assert {case[0] for case in BINARY_CASES} == set(BINARY_SEEDS)


def _binary_test(name: str, kind: str, suffix: str, sources: list[str], examples: int):
    @budget(examples)
    @given(edits=binary_edits, position=st.sampled_from(sources), spec=targets)
    def check(capfd: pytest.CaptureFixture[str], edits: list, position: str, spec: str | None):
        with tempfile.TemporaryDirectory(prefix="sat_replay_fuzz_") as folder:
            source = Path(folder) / f"mutant{suffix}"
            source.write_bytes(mutated(_binary_seed(name), edits))
            out = with_sentinel(Path(folder) / "out.mcap")
            options = ["--position", position] + (["--targets", spec] if spec else [])
            outcome = run_import(import_argv(kind, source, out, *options), capfd)
            assert_kept_promise(outcome, out)

    return check


@pytest.mark.parametrize(
    "case", BINARY_CASES, ids=[Path(c[0]).suffix.lstrip(".") for c in BINARY_CASES]
)
def test_mutated_binary_logs_import_or_are_refused_in_one_line(
    case: tuple, capfd: pytest.CaptureFixture[str]
) -> None:
    _need(case[0])
    _binary_test(*case)(capfd)


@budget(15)
@given(
    edits=csv_edits,
    mutate=st.sampled_from(["GPS", "POS"]),
    position=st.sampled_from(["gps", "nav"]),
    spec=targets,
)
def test_mutated_csv_dumps_import_or_are_refused_in_one_line(
    capfd: pytest.CaptureFixture[str],
    edits: tuple[list, list],
    mutate: str,
    position: str,
    spec: str | None,
) -> None:
    _need("flights/arduplane_p23_csv/bin_parser_GPS.csv")
    texts = dict(zip(("GPS", "POS"), _csv_seed(), strict=True))
    with tempfile.TemporaryDirectory(prefix="sat_replay_fuzz_") as folder:
        for message, text in texts.items():
            data = csv_mutated(text, *edits) if message == mutate else text.encode()
            (Path(folder) / f"mutant_{message}.csv").write_bytes(data)
        out = with_sentinel(Path(folder) / "out.mcap")
        options = ["--position", position] + (["--targets", spec] if spec else [])
        source = Path(folder) / "mutant_GPS.csv"
        outcome = run_import(import_argv("ardupilot", source, out, *options), capfd)
        assert_kept_promise(outcome, out)
