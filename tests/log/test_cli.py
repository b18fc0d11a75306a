"""``sat-replay info | doctor | recover``: outputs and exit codes, in-process through
``sat_replay.cli.app.main`` and, for the error path, as a real subprocess."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from sat_replay.cli.app import main
from tests.support.paths import REPO
from tests.support.synthetic_mission import write_mission


@pytest.fixture(scope="module")
def logs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("cli")
    good = root / "good.mcap"
    write_mission(good, chunk_size_bytes=8192)
    data = good.read_bytes()
    cut = root / "cut.mcap"
    cut.write_bytes(data[: len(data) * 2 // 3])
    text = root / "notes.mcap"
    text.write_text("these are not the logs you are looking for\n")
    return {"good": good, "cut": cut, "text": text, "root": root}


def run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    try:
        main(argv)
        code = 0
    except SystemExit as exc:
        code = int(exc.code or 0)
    out, err = capsys.readouterr()
    return code, out, err


def test_info_json(logs: dict[str, Path], capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(["info", str(logs["good"]), "--json"], capsys)
    assert code == 0
    info = json.loads(out)
    assert info["complete"] is True
    assert info["scenario"] == "sat" and info["planner"] == {"name": "sat", "version": "1.2.0"}
    assert isinstance(info["messages"], int) and info["messages"] == sum(info["topics"].values())
    assert info["topics"]["/uav/0/state"] == 200 and info["duration_s"] == pytest.approx(19.9)


def test_info_table_says_incomplete(
    logs: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    code, out, _ = run(["info", str(logs["good"])], capsys)
    assert code == 0 and "complete" in out and "incomplete" not in out and "/uav/0/fix" in out
    code, out, _ = run(["info", str(logs["cut"])], capsys)
    assert code == 0 and "incomplete" in out
    code, out, _ = run(["info", str(logs["cut"]), "--json"], capsys)
    assert json.loads(out)["complete"] is False


def test_doctor_exit_codes(logs: dict[str, Path], capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(["doctor", str(logs["good"])], capsys)
    assert code == 0 and out.startswith("healthy")
    code, out, _ = run(["doctor", str(logs["cut"])], capsys)
    assert code == 1 and out.startswith("damaged") and "missing-summary" in out
    assert "truncated at byte" in out
    code, out, err = run(["doctor", str(logs["text"])], capsys)
    assert code == 2 and out == "" and "not an MCAP file" in err


def test_recover_prints_what_it_kept(
    logs: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    out_path = logs["root"] / "recovered.mcap"
    code, out, _ = run(["recover", str(logs["cut"]), str(out_path)], capsys)
    assert code == 0
    assert "kept" in out and "last good time" in out and "dropped:" in out
    code, out, _ = run(["doctor", str(out_path)], capsys)
    assert code == 0
    code, _, err = run(["recover", str(logs["cut"]), str(out_path)], capsys)
    assert code == 2 and "exists" in err
    code, _, _ = run(["recover", str(logs["cut"]), str(out_path), "--force"], capsys)
    assert code == 0
    code, _, err = run(["recover", str(logs["cut"]), str(logs["cut"]), "--force"], capsys)
    assert code == 2 and "input" in err


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["info", "{root}/missing.mcap"], "no such file"),
        (["info", "{root}"], "directory"),
        (["doctor", "{root}/notes.mcap"], "not an MCAP file"),
        (["recover", "{root}/notes.mcap", "{root}/x.mcap"], "not an MCAP file"),
        (["recover", "{root}/missing.mcap", "{root}/x.mcap"], "no such file"),
    ],
    ids=["missing", "directory", "not-mcap", "recover-not-mcap", "recover-missing"],
)
def test_errors_are_one_line_and_exit_2(
    logs: dict[str, Path], argv: list[str], needle: str, capsys: pytest.CaptureFixture[str]
) -> None:
    code, out, err = run([a.format(root=logs["root"]) for a in argv], capsys)
    lines = err.strip().splitlines()
    assert code == 2 and out == ""
    assert len(lines) == 1 and lines[0].startswith("sat-replay: error: ") and needle in lines[0]


@pytest.mark.slow
def test_a_real_process_prints_no_traceback(logs: dict[str, Path]) -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "sat_replay", "doctor", str(logs["root"] / "notes.mcap")],
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=120,
        env={"RERUN_ANALYTICS": "0", "PATH": "/usr/bin:/bin"},
    )
    assert proc.returncode == 2
    assert proc.stdout == ""
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "not an MCAP file" in lines[0] and "Traceback" not in proc.stderr
