"""Mission logs damaged anywhere, by hypothesis: bit flips, changed bytes (any, and aimed at
length fields and opcodes), cuts, ranges removed or repeated, splices of two logs of one mission.

The oracle is the intact log (tests/support/log_mutations.py): ``recover`` keeps every message of
every chunk whose bytes are untouched and nothing the intact logs do not hold; ``doctor`` never
calls a changed file healthy (every byte of a log is under a CRC, a magic or a framing check, so
no change is in a place that does not matter), ``info`` calls it healthy (complete or cut
short) exactly when ``doctor``
finds it healthy; no command gives a traceback or runs past its bound. ``make fuzz`` runs these
with a larger budget (tests/support/fuzz.py).
"""

from __future__ import annotations

import contextlib
import json
import os
import subprocess
import sys
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

import pytest
import zstandard
from hypothesis import given
from hypothesis import strategies as st
from mcap.data_stream import RecordBuilder
from mcap.records import Chunk

from sat_replay.errors import SatReplayError
from sat_replay.log import MissionReader, doctor, inspect, recover
from sat_replay.log.chunks import MAX_CHUNK_BYTES
from sat_replay.log.config_json import MISSION_METADATA_KEY, MISSION_METADATA_NAME, config_to_json
from sat_replay.log.mcapfile import McapFileWriter
from sat_replay.replay.engine import replay
from sat_replay.views.recording import write_recording
from tests.support import log_mutations as lm
from tests.support.fuzz import FUZZ_EXAMPLES_ENV, fuzz_settings, time_bound
from tests.support.paths import LOGS, REPO
from tests.support.synthetic_mission import SMALL, write_mission

pytestmark = pytest.mark.fuzz
BOUND_S = 60.0
"""Wall-time bound of one command on one mutated log (they take well under a second)."""


@pytest.fixture(scope="module")
def logs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, lm.IntactLog]:
    """Two chunkings of one short mission (zstd; splices join them), the same uncompressed,
    and the start of a real recorded mission (the golden log's first 10 s, recovered); under
    ``make fuzz``, the whole golden log too."""
    root = tmp_path_factory.mktemp("intact")
    short = replace(SMALL, duration_s=10.0)
    out = {}
    for name, options in {
        "zstd": {"chunk_size_bytes": 6000},
        "zstd-b": {"chunk_size_bytes": 3500},
        "raw": {"chunk_size_bytes": 4000, "compression": "none"},
    }.items():
        write_mission(root / f"{name}.mcap", short, **options)
        out[name] = lm.intact_log(root / f"{name}.mcap")
    out["real"] = lm.intact_log(real_log_start(root))
    if os.environ.get(FUZZ_EXAMPLES_ENV):  # make fuzz: the whole recorded log (19 chunks) too
        out["golden"] = lm.intact_log(LOGS / "golden-sat-random.mcap")
    return out


def real_log_start(root: Path) -> Path:
    golden = (LOGS / "golden-sat-random.mcap").read_bytes()
    (root / "golden-cut.mcap").write_bytes(golden[: len(golden) // 16])
    recover(root / "golden-cut.mcap", root / "real.mcap", chunk_size_bytes=5000)
    return root / "real.mcap"


@st.composite
def mutants(draw: st.DrawFn, logs: dict[str, lm.IntactLog], names: list[str]) -> lm.Mutant:
    log = logs[draw(st.sampled_from(names))]
    size = len(log.data)
    position = st.integers(0, size - 1)
    span = st.one_of(st.integers(1, 16), st.integers(1, size // 3))
    kind = draw(
        st.sampled_from(["bit", "byte", "length", "opcode", "cut", "remove", "repeat", "splice"])
    )
    if kind == "bit":
        return lm.flip_bit(log, draw(position), draw(st.integers(0, 7)))
    if kind == "byte":
        return lm.change_byte(log, draw(position), draw(st.integers(0, 255)))
    record = st.integers(0, len(log.records) - 1)
    value = st.one_of(st.integers(0, 255), st.sampled_from([0x00, 0xFF, 0x80, 0x7F]))
    if kind == "length":
        return lm.change_length(log, draw(record), draw(st.integers(0, 7)), draw(value))
    if kind == "opcode":
        return lm.change_opcode(log, draw(record), draw(value))
    if kind == "cut":
        return lm.truncate(log, draw(st.integers(0, size)))
    start = draw(position)
    end = min(size, start + draw(span))
    if kind == "remove":
        return lm.remove_range(log, start, end)
    if kind == "repeat":
        return lm.duplicate_range(log, start, end)
    first, second = logs["zstd"], logs["zstd-b"]
    cut = draw(st.integers(0, len(first.data)))
    return lm.splice(first, second, cut, draw(st.integers(0, len(second.data))))


@pytest.fixture(scope="module")
def no_fsync() -> Iterator[None]:
    """Hundreds of recoveries: skip the disk flush, not the logic."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(os, "fsync", lambda fd: None)
        yield


@fuzz_settings(25)
@given(data=st.data())
def test_damage_anywhere_loses_only_what_is_damaged(
    logs: dict[str, lm.IntactLog],
    tmp_path_factory: pytest.TempPathFactory,
    no_fsync: None,
    data: st.DataObject,
) -> None:
    names = ["zstd", "raw", "real", *(["golden"] if "golden" in logs else [])]
    mutant = data.draw(mutants(logs, names), label="mutant")
    tmp_path = tmp_path_factory.mktemp("mutant")
    path, out = tmp_path / "mutant.mcap", tmp_path / "recovered.mcap"
    path.write_bytes(mutant.data)
    healthy = None
    with time_bound(BOUND_S), contextlib.suppress(SatReplayError):
        healthy = doctor(path).healthy
    if mutant.changed:
        assert healthy is not True, f"{mutant.how}: doctor calls a changed log healthy"
    else:
        assert healthy is True, f"{mutant.how} changes nothing, but doctor says {healthy}"
    with time_bound(BOUND_S), contextlib.suppress(SatReplayError):
        assert inspect(path).healthy is (healthy is True), mutant.how
    with time_bound(BOUND_S), contextlib.suppress(SatReplayError), MissionReader(path) as r:
        for _ in r.messages(include_views=True):
            pass
    with time_bound(BOUND_S):
        try:
            report = recover(path, out, overwrite=True)
        except SatReplayError as exc:
            saveable = mutant.metadata_intact and mutant.start_intact
            assert not saveable, f"{mutant.how}: recover refused ({exc})"
            return
    got = lm.library_messages(out)
    assert len(set(got)) == len(got), f"{mutant.how}: a message recovered twice"
    lost = mutant.must_keep - set(got)
    assert not lost, f"{mutant.how}: lost {len(lost)} messages of untouched chunks"
    assert set(got) <= mutant.may_keep, f"{mutant.how}: recovered messages never written"
    assert report.messages_kept == len(got)
    assert doctor(out).healthy and inspect(out).healthy


@fuzz_settings(2, share=0.05)
@given(data=st.data())
def test_view_and_open_loop_replay_of_a_damaged_log_refuse_or_run(
    logs: dict[str, lm.IntactLog],
    tmp_path_factory: pytest.TempPathFactory,
    no_fsync: None,
    data: st.DataObject,
) -> None:
    """``view`` and ``replay --mode open`` on a damaged real log, and on what ``recover``
    makes of it: each runs, or refuses with a SatReplayError (one line, exit 2)."""
    mutant = data.draw(mutants(logs, ["real"]), label="mutant")
    tmp_path = tmp_path_factory.mktemp("mutant")
    path = tmp_path / "mutant.mcap"
    path.write_bytes(mutant.data)
    recovered = tmp_path / "recovered.mcap"
    inputs = [path]
    with contextlib.suppress(SatReplayError):
        recover(path, recovered, overwrite=True)
        inputs.append(recovered)
    for log in inputs:
        with time_bound(BOUND_S), contextlib.suppress(SatReplayError):
            write_recording([log], tmp_path / "view.rrd")
        out = tmp_path / "replayed.mcap"
        out.unlink(missing_ok=True)
        with time_bound(BOUND_S):
            try:
                replay(log, "random", out, mode="open")
            except SatReplayError:
                continue
        with MissionReader(out) as reader:
            assert reader.summary.complete


_PEAK_MEMORY = """
import contextlib, json, os, sys
from pathlib import Path
from sat_replay.errors import SatReplayError
from sat_replay.log import doctor, inspect, recover
from sat_replay.views.mission_data import load_mission

def peak_kib(path):
    # each input in a child forked after the imports: its peak RSS comes back with wait4
    pid = os.fork()
    if pid == 0:
        if path is not None:
            for command in (doctor, inspect, load_mission):
                with contextlib.suppress(SatReplayError):
                    command(path)
            with contextlib.suppress(SatReplayError):
                recover(path, path.with_suffix(".out.mcap"), overwrite=True)
        os._exit(0)
    return os.wait4(pid, 0)[2].ru_maxrss

baseline = peak_kib(None)
print(json.dumps({name: peak_kib(Path(name)) - baseline for name in sys.argv[1:]}))
"""


def test_memory_stays_within_a_bound_proportional_to_the_file(
    logs: dict[str, lm.IntactLog], tmp_path: Path
) -> None:
    """The worst inputs found: chunks of zeros that claim 512 MiB (over the 64 MiB a chunk may
    claim: refused unread) and 60 MiB (read: it holds that much) from 17 and 3 KB; the largest
    real log with a length field of 2^63, and with a third of it repeated. Peak RSS above the
    imports, measured in a fresh process: 8, 68, 12 and 13 MiB. Allowed: one chunk of 64 MiB,
    16 MiB, and 64 times the file's size."""
    inputs = [tmp_path / "bomb.mcap", tmp_path / "zeros.mcap"]
    write_bomb(inputs[0], claimed_bytes=512 << 20)
    write_bomb(inputs[1], claimed_bytes=60 << 20)
    golden = lm.intact_log(LOGS / "golden-sat-random.mcap")
    for mutant in (
        lm.change_length(golden, 3, 7, 0x80),
        lm.duplicate_range(golden, len(golden.data) // 3, 2 * len(golden.data) // 3),
    ):
        inputs.append(tmp_path / f"m{len(inputs)}.mcap")
        inputs[-1].write_bytes(mutant.data)
    proc = subprocess.run(
        [sys.executable, "-c", _PEAK_MEMORY, *map(str, inputs)],
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=300,
        check=True,
    )
    extra_kib = json.loads(proc.stdout.strip().splitlines()[-1])
    for name, kib in extra_kib.items():
        allowed = MAX_CHUNK_BYTES + (16 << 20) + 64 * Path(name).stat().st_size
        assert kib * 1024 < allowed, f"{name}: {kib / 1024:.0f} MiB"
    assert extra_kib[str(inputs[0])] < 16 << 10  # the refused claim allocates nothing


def write_bomb(path: Path, claimed_bytes: int) -> None:
    """A mission log with one chunk of zeros that decompresses to ``claimed_bytes``."""
    compressor = zstandard.ZstdCompressor(write_content_size=True).compressobj(size=claimed_bytes)
    zeros = bytes(1 << 20)
    parts = [compressor.compress(zeros) for _ in range(claimed_bytes >> 20)]
    data = b"".join(parts) + compressor.flush()
    config = replace(SMALL, duration_s=1.0).config()
    writer = McapFileWriter(path, chunk_size_bytes=1 << 16, chunk_span_ns=10**10)
    writer.add_metadata(MISSION_METADATA_NAME, {MISSION_METADATA_KEY: config_to_json(config)})
    builder = RecordBuilder()
    Chunk(
        compression="zstd",
        data=data,
        message_end_time=0,
        message_start_time=0,
        uncompressed_crc=0,
        uncompressed_size=claimed_bytes,
    ).write(builder)
    writer._emit(builder.end())  # a chunk no writer of this project would write
    writer.close()
