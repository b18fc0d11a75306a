"""Determinism as documented (docs/log-format.md): the same seed gives the same content on every
topic but the wall-clock figures, and ``info --json`` prints its digest."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest

from sat_replay.log.digest import content_digest
from sat_replay.log.scan import scan
from sat_replay.log.writer import MissionWriter
from sat_replay.types import Plan
from tests.support.fuzz import run_cli
from tests.support.synthetic_mission import SMALL


def _simulate(out: Path, seed: int) -> str:
    args = ["simulate", "sat", "--planner", "random", "--seed", str(seed), "--duration", "30"]
    run = run_cli([*args, "--set", "area_x=1400", "--out", str(out), "--json"])
    assert run.code == 0, run.stderr
    info = run_cli(["info", str(out), "--json"])
    assert info.code == 0, info.stderr
    return json.loads(info.stdout)["digest"]


def test_the_same_simulate_twice_gives_one_digest_and_another_seed_another(
    tmp_path: Path,
) -> None:
    first = _simulate(tmp_path / "a.mcap", seed=3)
    assert len(first) == 64
    assert _simulate(tmp_path / "b.mcap", seed=3) == first
    assert _simulate(tmp_path / "c.mcap", seed=4) != first


def test_a_closed_loop_replay_twice_gives_one_digest(tmp_path: Path) -> None:
    log = tmp_path / "rec.mcap"
    _simulate(log, seed=5)
    digests = []
    for name in ("r1.mcap", "r2.mcap"):
        out = tmp_path / name
        args = ["replay", str(log), "--planner", "random", "--mode", "closed", "--out", str(out)]
        assert run_cli(args).code == 0
        digests.append(content_digest(out))
    assert digests[0] == digests[1]


def _write(path: Path, objects: list[object], **config_changes: object) -> Path:
    with MissionWriter(path, SMALL.config(**config_changes)) as writer:
        writer.write_all(objects)
    return path


def _with_walls(objects: list[object], wall_s: float) -> list[object]:
    """Every plan with its wall-clock figures set to ``wall_s``."""
    out: list[object] = []
    for obj in objects:
        if isinstance(obj, Plan):
            stages = tuple(replace(s, stats=replace(s.stats, wall_s=wall_s)) for s in obj.stages)
            terms = (*obj.terms, ("wall.mpctsp", wall_s))
            obj = replace(obj, stats=replace(obj.stats, wall_s=wall_s), stages=stages, terms=terms)
        out.append(obj)
    return out


def test_wall_clock_figures_and_software_versions_do_not_count(tmp_path: Path) -> None:
    objects = SMALL.objects()
    base = content_digest(_write(tmp_path / "a.mcap", _with_walls(objects, 0.25)))
    slower = _write(tmp_path / "b.mcap", _with_walls(objects, 7.5), software={"numpy": "9"})
    assert content_digest(slower) == base


@pytest.mark.parametrize("what", ["objective", "seed"])
def test_anything_else_counts(tmp_path: Path, what: str) -> None:
    objects = _with_walls(SMALL.objects(), 0.25)
    base = content_digest(_write(tmp_path / "a.mcap", objects))
    if what == "seed":
        other = _write(tmp_path / "b.mcap", objects, seed=99)
    else:
        i = next(i for i, o in enumerate(objects) if isinstance(o, Plan))
        plan = objects[i]
        assert isinstance(plan, Plan)
        changed = list(objects)
        changed[i] = replace(plan, stats=replace(plan.stats, objective=1.5))
        other = _write(tmp_path / "b.mcap", changed)
    assert content_digest(other) != base


def test_info_json_of_a_damaged_log_says_why_it_has_no_digest(tmp_path: Path) -> None:
    log = _write(tmp_path / "a.mcap", SMALL.objects())
    data = bytearray(log.read_bytes())
    chunk = scan(data).chunks[0]
    start = chunk.data_offset + chunk.data_length // 2
    data[start : start + 64] = bytes(64)  # inside the compressed data: it does not decompress
    log.write_bytes(bytes(data))
    run = run_cli(["info", str(log), "--json"])
    assert run.code == 0, run.stderr
    out = json.loads(run.stdout)
    assert out["digest"] is None and out["digest_error"]
