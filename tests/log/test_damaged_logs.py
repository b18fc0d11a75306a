"""Damaged mission logs, one kind of damage each, on a real recorded log (logs/golden-sat-random:
19 chunks, 6 319 messages): ``recover`` keeps every chunk that passes its own CRC, ``doctor``
names each damage in one line with its byte offset, ``info`` calls complete only what ``doctor``
calls healthy. The fuzz tests (test_fuzz_logs.py) try the same on random damage."""

from __future__ import annotations

import errno
import json
import os
from pathlib import Path

import pytest

from sat_replay.errors import SatReplayError
from sat_replay.log import MissionReader, doctor, inspect, recover
from sat_replay.log.mcapfile import McapFileWriter
from sat_replay.log.records import Problem
from tests.log.test_fuzz_logs import write_bomb
from tests.support import log_mutations as lm
from tests.support.fs import unwritable_dir
from tests.support.fuzz import run_cli
from tests.support.paths import LOGS

GOLDEN = LOGS / "golden-sat-random.mcap"
MESSAGE_INDEX, CHANNEL = 0x07, 0x04
DATA_CRC = "the data section fails its CRC (DataEnd record)"


@pytest.fixture(scope="module")
def golden() -> lm.IntactLog:
    log = lm.intact_log(GOLDEN)
    assert len(log.chunks) == 19 and len(log.universe) == 6319
    return log


def first(log: lm.IntactLog, opcode: int) -> int:
    return next(offset for offset, op in log.records if op == opcode)


def written(tmp_path: Path, data: bytes, name: str = "damaged.mcap") -> Path:
    path = tmp_path / name
    path.write_bytes(data)
    return path


def problems_of(path: Path) -> list[Problem]:
    return list(doctor(path).problems)


# --- recover -----------------------------------------------------------------------------


def test_recover_keeps_intact_chunks_after_a_damaged_index(
    golden: lm.IntactLog, tmp_path: Path
) -> None:
    """One changed length byte in the first MessageIndex record once lost 5 968 of 6 319
    messages: the walk stopped there. It now reads on from the next record."""
    at = first(golden, MESSAGE_INDEX)
    path = written(tmp_path, lm.change_byte(golden, at + 2, golden.data[at + 2] ^ 0x10).data)
    report = recover(path, tmp_path / "out.mcap")
    assert report.messages_kept == 6319
    assert set(lm.library_messages(tmp_path / "out.mcap")) == golden.universe


def test_recover_reads_on_after_garbage_between_records(
    golden: lm.IntactLog, tmp_path: Path
) -> None:
    (start, _), _ = golden.chunks[5]
    garbage = bytes(range(256)) * 4
    path = written(tmp_path, golden.data[:start] + garbage + golden.data[start:])
    assert recover(path, tmp_path / "out.mcap").messages_kept == 6319
    (skipped,) = [p for p in problems_of(path) if p.kind == "malformed"]
    assert skipped.offset == start and "1024 bytes skipped" in skipped.detail


@pytest.mark.parametrize(
    ("field", "byte", "mask"), [("opcode", 0, 0x40), ("record length", 2, 0x10)]
)
def test_recover_keeps_a_chunk_whose_header_is_damaged_but_whose_records_pass(
    golden: lm.IntactLog, tmp_path: Path, field: str, byte: int, mask: int
) -> None:
    """Neither the opcode nor the record length is under the chunk's CRC: the chunk's other
    length field and its CRC still say where it ends and that its records are whole."""
    (start, _), _ = golden.chunks[3]
    path = written(
        tmp_path, lm.change_byte(golden, start + byte, golden.data[start + byte] ^ mask).data
    )
    assert recover(path, tmp_path / "out.mcap").messages_kept == 6319
    (header,) = [p for p in problems_of(path) if p.offset == start]
    assert "chunk header damaged" in header.detail, field


def test_a_chunk_stored_twice_is_recovered_once(golden: lm.IntactLog, tmp_path: Path) -> None:
    (start, end), _ = golden.chunks[7]
    path = written(tmp_path, lm.duplicate_range(golden, start, end).data)
    recover(path, tmp_path / "out.mcap")
    got = lm.library_messages(tmp_path / "out.mcap")
    assert len(got) == len(set(got)) and set(got) == golden.universe


def test_recover_drops_only_the_chunk_that_fails_its_crc(
    golden: lm.IntactLog, tmp_path: Path
) -> None:
    (start, end), lost = golden.chunks[0]
    path = written(tmp_path, lm.flip_bit(golden, (start + end) // 2, 3).data)
    report = recover(path, tmp_path / "out.mcap")
    assert set(lm.library_messages(tmp_path / "out.mcap")) == golden.universe - lost
    assert report.dropped == (
        f"chunk at byte {start}: chunk CRC mismatch, {len(lost)} messages by its index",
    )


def test_recover_refuses_an_unwritable_folder_before_any_work(
    golden: lm.IntactLog, tmp_path: Path
) -> None:
    with unwritable_dir(tmp_path / "locked") as locked:
        with pytest.raises(SatReplayError, match="not writable"):
            recover(GOLDEN, locked / "out.mcap")
        assert list(locked.iterdir()) == []


def test_recover_on_a_full_disk_says_so_and_leaves_nothing(
    golden: lm.IntactLog, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "out.mcap"
    out.write_bytes(b"an older recovery")

    def full(self: McapFileWriter, data: bytes) -> None:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(McapFileWriter, "_emit", full)
    with pytest.raises(SatReplayError, match="No space left on device"):
        recover(GOLDEN, out, overwrite=True)
    assert out.read_bytes() == b"an older recovery"
    assert [p.name for p in tmp_path.iterdir()] == ["out.mcap"]


def test_recover_refuses_a_log_whose_mission_configuration_is_damaged(
    golden: lm.IntactLog, tmp_path: Path
) -> None:
    start, _ = golden.metadata
    path = written(tmp_path, lm.change_byte(golden, start + 80, ord("#")).data)
    with pytest.raises(SatReplayError, match="mission metadata"):
        recover(path, tmp_path / "out.mcap")
    assert not (tmp_path / "out.mcap").exists()


def test_a_decompression_bomb_is_reported_not_decompressed(tmp_path: Path) -> None:
    write_bomb(tmp_path / "bomb.mcap", claimed_bytes=1 << 30)
    (problem,) = [p for p in problems_of(tmp_path / "bomb.mcap") if "claims" in p.detail]
    assert problem.kind == "malformed" and str(1 << 30) in problem.detail


# --- doctor ------------------------------------------------------------------------------


def test_doctor_tells_a_damaged_index_from_a_missing_summary(
    golden: lm.IntactLog, tmp_path: Path
) -> None:
    at = first(golden, MESSAGE_INDEX)
    damaged = written(tmp_path, lm.change_byte(golden, at + 2, golden.data[at + 2] ^ 0x10).data)
    report = doctor(damaged)
    assert report.complete  # the summary is read
    assert [(p.kind, p.offset) for p in report.problems if p.kind != "bad-crc"] == [
        ("bad-index", at)
    ]
    (_, end), _ = golden.chunks[3]
    cut = written(tmp_path, golden.data[:end], "cut.mcap")
    assert [p.kind for p in problems_of(cut)] == ["missing-summary"]


def _damage(log: lm.IntactLog, name: str) -> tuple[bytes, list[tuple[str, int | None]]]:
    """A log with one damage, and the (kind, offset) of each line doctor must print."""
    data, size = log.data, len(log.data)
    footer = size - 8 - 29
    (chunk, chunk_end), _ = log.chunks[3]
    data_end = next(offset for offset, op in log.records if op == 0x0F)
    index = first(log, MESSAGE_INDEX)
    if name == "chunk crc":
        return lm.flip_bit(log, chunk_end - 100, 0).data, [
            ("bad-crc", chunk),
            ("bad-crc", data_end),
        ]
    if name == "chunk cut short":
        return data[: chunk + 500], [("truncated", chunk), ("missing-summary", None)]
    if name == "index entry":
        changed = lm.change_byte(log, index + 9 + 6 + 3, data[index + 9 + 6 + 3] ^ 1)
        return changed.data, [("bad-crc", data_end), ("bad-index", index)]
    if name == "summary":
        summary = next(offset for offset, op in log.records if op == 0x08)
        flipped = lm.flip_bit(log, summary + 20, 2).data
        return flipped, [("bad-crc", data_end + 13)]
    if name == "footer":
        return lm.change_byte(log, footer, 0x44).data, [("bad-footer", footer)]
    if name == "footer's summary offset":
        return lm.change_byte(log, footer + 10, 0x44).data, [("bad-footer", footer)]
    if name == "final magic":
        return lm.change_byte(log, size - 1, 0x44).data, [("bad-magic", size - 8)]
    if name == "leading magic":
        return lm.change_byte(log, 1, 0x44).data, [("bad-magic", 0), ("bad-crc", data_end)]
    if name == "channel record":
        channel = first(log, CHANNEL)
        changed = lm.change_byte(log, channel + 9 + 4 + 4 + 2, ord("X"))
        return changed.data, [("bad-crc", data_end), ("malformed", channel)]
    raise ValueError(name)


@pytest.mark.parametrize(
    "damage",
    [
        "chunk crc",
        "chunk cut short",
        "index entry",
        "summary",
        "footer",
        "footer's summary offset",
        "final magic",
        "leading magic",
        "channel record",
    ],
)
def test_doctor_names_each_damage_in_one_line(
    golden: lm.IntactLog, tmp_path: Path, damage: str
) -> None:
    """One line per damage, at its byte (the data section's CRC fails too for damage there)."""
    data, expected = _damage(golden, damage)
    got = [(p.kind, p.offset) for p in problems_of(written(tmp_path, data))]
    assert got == expected


def test_doctor_exit_codes_are_0_healthy_1_damaged_2_not_a_mission_log(
    golden: lm.IntactLog, tmp_path: Path
) -> None:
    text = written(tmp_path, b"not a log at all\n", "notes.mcap")
    magic = written(tmp_path, lm.change_byte(golden, 0, 0x00).data, "magic.mcap")
    runs = {path: run_cli(["doctor", str(path)]) for path in (GOLDEN, magic, text)}
    assert [run.code for run in runs.values()] == [0, 1, 2]
    assert "bad-magic at byte 0" in runs[magic].stdout
    assert runs[text].stdout == "" and runs[text].stderr.count("\n") == 1


# --- info --------------------------------------------------------------------------------


def test_info_says_complete_only_for_a_log_doctor_calls_healthy(
    golden: lm.IntactLog, tmp_path: Path
) -> None:
    """A chunk failing its CRC once read "complete" (the summary was readable)."""
    (start, end), _ = golden.chunks[2]
    bad = written(tmp_path, lm.flip_bit(golden, (start + end) // 2, 5).data)
    (_, end), _ = golden.chunks[3]
    cut = written(tmp_path, golden.data[:end], "cut.mcap")
    for path, complete in ((GOLDEN, True), (bad, False), (cut, False)):
        assert inspect(path).complete is complete is doctor(path).healthy
        run = run_cli(["info", str(path), "--json"])
        shown = json.loads(run.stdout)
        assert shown["complete"] is complete and shown["status"] == inspect(path).status
    assert inspect(bad).status.startswith("damaged")
    assert inspect(cut).status.startswith("incomplete")


def test_reader_reads_a_damaged_log_or_says_it_is_damaged(
    golden: lm.IntactLog, tmp_path: Path
) -> None:
    (start, end), _ = golden.chunks[2]
    bad = written(tmp_path, lm.flip_bit(golden, (start + end) // 2, 5).data)
    with MissionReader(bad) as reader, pytest.raises(SatReplayError, match="damaged"):
        list(reader.messages())
