"""``sat-replay import``: exit codes and one-line errors, the JSON summary, the sample log."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import sat_replay.cli.import_commands  # noqa: F401  (registers the command)
from sat_replay.cli.app import main
from sat_replay.log.reader import MissionReader
from tests.support.paths import REPO

SAMPLE = REPO / "logs" / "arduplane_p23_ny_alesund.mcap"


def run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    captured = capsys.readouterr()
    return int(exit_info.value.code or 0), captured.out, captured.err


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["import", "dji", "x.bin", "--out", "o.mcap"], "unknown log kind 'dji'"),
        (["import", "ardupilot", "missing.bin", "--out", "o.mcap"], "missing.bin: no such file"),
        (["import", "px4", "{data}/flights/sample.ulg", "--out", "o.mcap"], "no GPS in the log"),
        (
            [
                "import",
                "px4",
                "{data}/flights/sample_px4_events.ulg",
                "--out",
                "o.mcap",
                "--origin",
                "100,0",
            ],
            "--origin",
        ),
        (
            [
                "import",
                "px4",
                "{data}/flights/sample_px4_events.ulg",
                "--out",
                "o.mcap",
                "--position",
                "ekf",
            ],
            "--position",
        ),
        (
            [
                "import",
                "px4",
                "{data}/flights/sample_px4_events.ulg",
                "--out",
                "o.mcap",
                "--fov",
                "100",
            ],
            "--fov: needs --targets",
        ),
    ],
    ids=["unknown-kind", "missing-file", "no-gps", "bad-origin", "bad-source", "fov-alone"],
)
def test_errors_are_one_line_and_exit_2(
    argv: list[str],
    message: str,
    shared_data: Path,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.chdir(tmp_path)
    code, _, err = run([a.replace("{data}", str(shared_data)) for a in argv], capsys)
    assert code == 2
    assert message in err and err.startswith("sat-replay: error: ")
    assert err.count("\n") == 1 and "Traceback" not in err
    assert not (tmp_path / "o.mcap").exists()


def test_json_summary(
    shared_data: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "copter.mcap"
    code, text, _ = run(
        [
            "import",
            "px4",
            str(shared_data / "flights/sample_px4_events.ulg"),
            "--out",
            str(out),
            "--targets",
            "ny-alesund",
            "--fov",
            "40",
            "--seed",
            "2",
            "--json",
        ],
        capsys,
    )
    assert code == 0
    summary = json.loads(text)
    assert summary["fixes_kept"] == 423 and summary["dropped_by_reason"] == {"no_3d_fix": 160}
    assert summary["targets"]["fov_radius_m"] == 40.0
    with MissionReader(out) as reader:
        assert reader.config.source == "import:px4"
        assert reader.summary.topics["/uav/0/state"] == 423


def test_sample_log_is_listed_and_readable() -> None:
    assert SAMPLE.name in (REPO / "logs" / "README.md").read_text()
    assert SAMPLE.stat().st_size < 400_000
    with MissionReader(SAMPLE) as reader:
        config, topics = reader.config, reader.summary.topics
    assert config.source == "import:ardupilot" and config.params["targets"] == "ny-alesund"
    assert topics["/uav/0/state"] == topics["/uav/0/fix"] > 1000
    assert topics["/detections"] > 500 and topics["/truth/targets"] > 500
