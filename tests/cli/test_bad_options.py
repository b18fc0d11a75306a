"""Every command refuses a bad option before any work: exit code 2, one line on stderr naming
the option, and no file written (an older output kept as it was).

One row of :data:`CASES` per (command, bad value). ``{log}`` is a simulated mission log,
``{old}`` an existing output that must stay untouched, ``{ro}`` a folder nobody can write into,
``{file}`` a plain file; every case runs in its own folder, in process (the commands'
machinery imports once)."""

from __future__ import annotations

import hashlib
import shutil
from pathlib import Path

import pytest

from sat_replay.cli.app import main
from tests.support.fs import unwritable_dir

MCAP = "--mavlink udpin:127.0.0.1:9 --out r.mcap --heartbeat-timeout 0.1"
SIM = "simulate sat --planner random --duration 5 --out {old}"
REPLAY = "replay {log} --planner random --out {old}"
CAMPAIGN = "campaign --planners random --runs 1 --duration 5 --out c.parquet"

CASES: list[tuple[str, str, str]] = [
    # (case id, command line, the option the message must name)
    ("simulate-duration-nan", "simulate sat --duration nan --out {old}", "--duration"),
    ("simulate-duration-inf", "simulate sat --duration inf --out {old}", "--duration"),
    ("simulate-duration-negative", "simulate sat --duration -1 --out {old}", "--duration"),
    ("simulate-duration-zero", "simulate sat --duration 0 --out {old}", "--duration"),
    ("simulate-duration-past-a-day", "simulate sat --duration 1e9 --out {old}", "--duration"),
    ("simulate-seed-negative", "simulate sat --seed -1 --out {old}", "--seed"),
    ("simulate-set-fov-negative", SIM + " --set fov_radius_m=-5", "fov_radius_m"),
    ("simulate-set-area-out-of-range", SIM + " --set area_x=99999", "area_x"),
    ("simulate-set-duration-negative", SIM + " --set duration_s=-1", "duration_s"),
    ("simulate-set-unknown-key", SIM + " --set uavs=2", "uavs"),
    ("simulate-set-not-key-value", SIM + " --set fov", "--set"),
    ("simulate-planner-param-nan", SIM + " --planner-param give_up_s=nan", "give_up_s"),
    ("simulate-unknown-planner", "simulate sat --planner nosuch --out {old}", "nosuch"),
    ("simulate-unknown-scenario", "simulate nosuch --out {old}", "nosuch"),
    ("simulate-out-missing-folder", "simulate sat --out nodir/x.mcap", "--out"),
    ("simulate-out-unwritable", "simulate sat --out {ro}/x.mcap", "--out"),
    ("simulate-out-a-folder", "simulate sat --out {ro}", "--out"),
    ("simulate-rrd-not-rrd", SIM + " --rrd x.png", "--rrd"),
    ("simulate-rrd-unwritable", SIM + " --rrd {ro}/x.rrd", "--rrd"),
    ("demo-duration-nan", "demo --duration nan --out-dir d", "--duration"),
    ("demo-out-dir-a-file", "demo --duration 5 --out-dir {file}", "--out-dir"),
    ("demo-out-dir-unwritable", "demo --duration 5 --out-dir {ro}/d", "--out-dir"),
    ("demo-unknown-candidate", "demo --duration 5 --out-dir d --candidate nosuch", "--candidate"),
    ("replay-horizon-nan", REPLAY + " --horizon nan", "--horizon"),
    ("replay-horizon-negative", REPLAY + " --horizon -1", "--horizon"),
    ("replay-horizon-inf", REPLAY + " --horizon inf", "--horizon"),
    ("replay-mode-unknown", REPLAY + " --mode sideways", "--mode"),
    ("replay-replan-unknown", REPLAY + " --replan sometimes", "--replan"),
    ("replay-set-unknown-key", REPLAY + " --set nosuch=1", "nosuch"),
    ("replay-set-not-key-value", REPLAY + " --set nosuch", "--set"),
    ("replay-unknown-planner", "replay {log} --planner nosuch --out {old}", "nosuch"),
    ("replay-out-is-the-input", "replay {log} --planner random --out {log}", "--out"),
    ("replay-out-unwritable", "replay {log} --planner random --out {ro}/x.mcap", "--out"),
    ("replay-rrd-not-rrd", REPLAY + " --rrd x.mcap", "--rrd"),
    ("replay-rrd-unwritable", REPLAY + " --rrd {ro}/x.rrd", "--rrd"),
    ("replay-rrd-missing-folder", REPLAY + " --rrd nodir/x.rrd", "--rrd"),
    ("replay-missing-log", "replay nosuch.mcap --planner random --out {old}", "nosuch.mcap"),
    ("compare-missing-log", "compare {log} nosuch.mcap", "nosuch.mcap"),
    (
        "check-tolerance-nan",
        "check --baseline base --candidate random --tolerance nan",
        "--tolerance",
    ),
    (
        "check-tolerance-negative",
        "check --baseline base --candidate random --tolerance -1",
        "--tolerance",
    ),
    (
        "check-tolerance-above-one",
        "check --baseline base --candidate random --tolerance 5",
        "--tolerance",
    ),
    ("check-no-logs", "check --baseline {ro} --candidate random", "--baseline"),
    ("check-baseline-a-file", "check --baseline {file} --candidate random", "--baseline"),
    ("check-unknown-candidate", "check --baseline base --candidate nosuch", "--candidate"),
    ("campaign-scheduler-not-a-url", CAMPAIGN + " --scheduler notaurl", "--scheduler"),
    ("campaign-scheduler-bad-port", CAMPAIGN + " --scheduler tcp://host:abc", "--scheduler"),
    ("campaign-scheduler-no-port", CAMPAIGN + " --scheduler tcp://host", "--scheduler"),
    ("campaign-runs-zero", CAMPAIGN.replace("--runs 1", "--runs 0"), "--runs"),
    ("campaign-batch-zero", CAMPAIGN + " --batch 0", "--batch"),
    ("campaign-workers-zero", CAMPAIGN + " --workers 0", "--workers"),
    ("campaign-seed-negative", CAMPAIGN + " --seed -1", "--seed"),
    ("campaign-duration-nan", CAMPAIGN.replace("--duration 5", "--duration nan"), "--duration"),
    ("campaign-spread-unknown", CAMPAIGN + " --spread var", "--spread"),
    ("campaign-plot-x-unknown", CAMPAIGN + " --plot-x nosuch", "--plot-x"),
    ("campaign-plot-suffix", CAMPAIGN + " --plot fig.gif", "--plot"),
    ("campaign-plot-unwritable", CAMPAIGN + " --plot {ro}/fig.png", "--plot"),
    ("campaign-out-unwritable", CAMPAIGN.replace("c.parquet", "{ro}/c.parquet"), "--out"),
    ("campaign-out-a-file", CAMPAIGN.replace("c.parquet", "{file}"), "--out"),
    ("campaign-logs-unwritable", CAMPAIGN + " --logs {ro}/logs", "--logs"),
    ("campaign-set-unknown-axis", CAMPAIGN + " --set nosuch=1,2", "nosuch"),
    ("campaign-unknown-planner", CAMPAIGN.replace("random", "nosuch"), "nosuch"),
    ("view-rrd-not-rrd", "view {log} --rrd x.mcap", "--rrd"),
    ("view-rrd-unwritable", "view {log} --rrd {ro}/x.rrd", "--rrd"),
    ("view-rrd-a-folder", "view {log} --rrd {ro}", "--rrd"),
    ("view-names-count", "view {log} {log} --rrd x.rrd --name a", "name"),
    ("recover-out-is-the-input", "recover {log} {log}", "{log}"),
    ("recover-out-unwritable", "recover {log} {ro}/x.mcap", "x.mcap"),
    ("import-seed-negative", "import ardupilot {log} --out x.mcap --seed -1", "--seed"),
    ("import-start-nan", "import ardupilot {log} --out x.mcap --start nan", "--start"),
    ("record-seed-negative", f"record {MCAP} --seed -1", "--seed"),
    ("record-fov-nan", f"record {MCAP} --fov nan", "--fov"),
    ("record-baud-zero", f"record {MCAP} --baud 0", "--baud"),
    ("record-min-alt-nan", f"record {MCAP} --min-alt nan", "--min-alt"),
    ("record-fence-radius-negative", f"record {MCAP} --fence-radius -1", "--fence-radius"),
    ("record-request-streams-nan", f"record {MCAP} --request-streams nan", "--request-streams"),
    ("record-time-scale-zero", f"record {MCAP} --time-scale 0", "--time-scale"),
    ("record-duration-nan", f"record {MCAP} --duration nan", "--duration"),
    ("record-alt-inf", f"record {MCAP} --alt inf", "--alt"),
    ("record-set-speed-negative", f"record {MCAP} --set speed_mps=-1", "speed_mps"),
    ("record-position-unknown", f"record {MCAP} --position ekf", "--position"),
    ("record-out-unwritable", f"record {MCAP.replace('r.mcap', '{ro}/r.mcap')}", "--out"),
]


@pytest.fixture(scope="module")
def sample_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("bad-options") / "mission.mcap"
    main_args = ["simulate", "sat", "--planner", "random", "--duration", "10", "--out", str(out)]
    with pytest.raises(SystemExit) as done:
        main([*main_args, "--json"])
    assert done.value.code in (0, None)
    return out


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _tree(folder: Path) -> set[str]:
    return {p.relative_to(folder).as_posix() for p in folder.rglob("*")}


@pytest.mark.parametrize(("line", "option"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_a_bad_option_is_one_line_naming_it_and_writes_nothing(
    line: str,
    option: str,
    sample_log: Path,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    log = shutil.copy(sample_log, tmp_path / "mission.mcap")
    old = shutil.copy(sample_log, tmp_path / "old.mcap")
    (tmp_path / "base").mkdir()
    shutil.copy(sample_log, tmp_path / "base" / "baseline.mcap")
    (tmp_path / "plain.txt").write_text("not a folder\n")
    monkeypatch.chdir(tmp_path)
    with unwritable_dir(tmp_path / "ro") as ro:
        names = {"log": log, "old": old, "ro": ro, "file": tmp_path / "plain.txt"}
        before, old_digest = _tree(tmp_path), _digest(old)
        capsys.readouterr()
        with pytest.raises(SystemExit) as done:
            main([part.format(**names) for part in line.split()])
        after = _tree(tmp_path)
    err = capsys.readouterr().err
    assert done.value.code == 2, err
    assert len(err.strip().splitlines()) == 1, err
    assert "Traceback" not in err
    assert option.format(**names) in err, err
    assert after == before, f"written: {sorted(after - before)}"
    assert _digest(old) == old_digest
