"""Campaign pieces without a cluster: the grid and its seeds, one run on a worker, the Parquet
folder and its resume rules, the statistics and the figure."""

from __future__ import annotations

import hashlib
import itertools
import math
from pathlib import Path

import numpy as np
import polars as pl
import pytest

from sat_replay.campaign.execute import empty_row, run_one
from sat_replay.campaign.plot import paired_gain, plot_campaign, summarize
from sat_replay.campaign.spec import (
    CampaignSpec,
    derive_seed,
    parse_axes,
    parse_planner_params,
    setting_label,
)
from sat_replay.campaign.store import (
    CampaignStoreError,
    PartWriter,
    finished_keys,
    load_results,
    open_store,
    part_partial,
    result_schema,
)
from sat_replay.errors import ParameterError, PlannerError
from sat_replay.mission.run import prepare, run_prepared


def spec_of(planners: str = "lawnmower,random", runs: int = 2, **axes: str) -> CampaignSpec:
    sets = [f"{k}={v}" for k, v in (axes or {"area_x": "1000,1400"}).items()]
    return CampaignSpec("sat", tuple(planners.split(",")), parse_axes("sat", sets), runs, 7, 30.0)


# -- the grid and the seeds -------------------------------------------------------------------


def test_grid_is_the_cartesian_product_in_given_order() -> None:
    spec = spec_of(area_x="1000,1200,1400", objects="2,5")
    expected = list(itertools.product([1000.0, 1200.0, 1400.0], [2, 5]))
    got = [(dict(s)["area_x"], dict(s)["objects"]) for s in spec.settings()]
    assert got == expected
    assert len(spec.tasks()) == 2 * 6 * 2  # planners × settings × runs


def test_values_take_the_scenario_types() -> None:
    axes = dict(parse_axes("sat", ["area_x=1000, 1200.0", "objects=3"]))
    assert axes == {"area_x": (1000.0, 1200.0), "objects": (3,)}
    assert isinstance(axes["objects"][0], int) and isinstance(axes["area_x"][0], float)


@pytest.mark.parametrize(
    ("items", "fragment"),
    [
        (["nope=1"], "no parameter 'nope'"),
        (["objects=2.5"], "'objects' must be an integer"),
        (["area_x=1000,99999"], r"'area_x' must be in \[1000, 2200\] m, got '99999'"),
        (["area_x=1000", "area_x=1200"], "twice"),
        (["area_x=1000,,1200"], "empty value"),
        (["area_x=1000,1000.0"], "listed twice"),
        (["area_x"], "key=v1,v2"),
    ],
    ids=[
        "unknown-key",
        "bad-type",
        "out-of-range",
        "axis-twice",
        "empty-item",
        "duplicate-value",
        "no-equals",
    ],
)
def test_bad_axes_name_the_parameter(items: list[str], fragment: str) -> None:
    with pytest.raises(ParameterError, match=fragment):
        parse_axes("sat", items)


def test_seed_matches_an_independent_derivation() -> None:
    setting = (("area_x", 1000.0), ("objects", 5))
    text = b"sat_replay.campaign|7|area_x=1000.0,objects=5|3"
    digest = hashlib.blake2b(text, digest_size=8).digest()
    assert derive_seed(7, setting, 3) == int.from_bytes(digest, "big") >> 1
    assert 0 <= derive_seed(7, setting, 3) < 2**63


def test_seeds_never_depend_on_the_planner() -> None:
    spec = spec_of("lawnmower,random,loop", runs=3, area_x="1000,1400", objects="2,5")
    by_pair: dict[tuple[str, int], set[int]] = {}
    for task in spec.tasks():
        by_pair.setdefault((setting_label(task.setting), task.run), set()).add(task.seed)
    assert all(len(seeds) == 1 for seeds in by_pair.values())
    pair_seeds = [next(iter(s)) for s in by_pair.values()]
    assert len(set(pair_seeds)) == len(pair_seeds) == 12  # distinct across (setting, run)
    # the same seeds with one planner, in another order, or with fewer runs
    other = spec_of("random", runs=2, area_x="1000,1400", objects="2,5")
    for task in other.tasks():
        assert task.seed in by_pair[(setting_label(task.setting), task.run)]


def test_same_seed_gives_every_planner_the_same_world() -> None:
    task = spec_of().tasks()[0]
    worlds = [
        prepare("sat", p, task.seed, dict(task.setting), {}, 30.0).world
        for p in ("lawnmower", "random", "loop")
    ]
    for world in worlds[1:]:
        np.testing.assert_array_equal(world.target_states, worlds[0].target_states)


def test_planner_params_are_scoped_to_their_planner() -> None:
    got = parse_planner_params(["random.renew_s=30", "random.x=1"], ["random", "loop"])
    assert got == {"random": {"renew_s": "30", "x": "1"}}
    with pytest.raises(ParameterError, match=r"PLANNER\.key=value"):
        parse_planner_params(["renew_s=30"], ["random"])
    with pytest.raises(ParameterError, match="not in --planners"):
        parse_planner_params(["sat.a=1"], ["random"])


def test_spec_checks_itself() -> None:
    with pytest.raises(ParameterError, match="--runs"):
        spec_of(runs=0)
    with pytest.raises(ParameterError, match="twice"):
        spec_of("random,random")


# -- one run on a worker ----------------------------------------------------------------------


def test_run_one_matches_a_direct_mission() -> None:
    task = next(t for t in spec_of().tasks() if t.planner == "random")
    row = run_one(task)
    direct = run_prepared(prepare("sat", "random", task.seed, dict(task.setting), {}, 30.0), None)
    summary = direct.summary()
    assert row["error"] is None
    for key in ("score_H", "mean_position_uncertainty_m2", "duration_s", "replans", "fallbacks"):
        assert row[key] == pytest.approx(summary[key], nan_ok=True), key
    assert (row["area_x"], row["objects"], row["seed"]) == (1000.0, 5, task.seed)
    assert row["planner_version"] == "1.0.0"


def test_a_failing_run_is_a_row_with_its_error() -> None:
    task = spec_of().tasks()[0]
    bad = type(task)(**{**task.__dict__, "planner": "no_such_planner"})
    row = run_one(bad)
    assert "no_such_planner" in row["error"] and "\n" not in row["error"]
    assert math.isnan(row["score_H"]) and row["replans"] is None
    assert (row["planner"], row["run"], row["seed"]) == ("no_such_planner", task.run, task.seed)


def test_run_one_writes_the_mission_log(tmp_path: Path) -> None:
    task = spec_of().tasks(str(tmp_path / "logs"))[0]
    row = run_one(task)
    assert row["log"] == task.log_path and Path(row["log"]).stat().st_size > 1000
    assert "lawnmower/area_x-1000.0/run-0000.mcap" in row["log"]


# -- the Parquet folder -----------------------------------------------------------------------


def rows_for(spec: CampaignSpec, **values: object) -> list[dict[str, object]]:
    out = []
    for i, task in enumerate(spec.tasks()):
        row = empty_row(task)
        row.update(area_x=dict(task.setting)["area_x"], objects=5, score_H=0.1 * i, replans=i)
        row.update(values)
        out.append(row)
    return out


def test_parts_round_trip_and_a_torn_write_is_ignored(tmp_path: Path) -> None:
    spec, out = spec_of(), tmp_path / "r.parquet"
    open_store(out, spec, resume=False)
    writer = PartWriter(out, result_schema("sat", spec.axis_keys), batch_rows=3)
    rows = rows_for(spec)
    for row in rows:
        writer.add(row)
    writer.close()
    assert len(list(out.glob("part-*.parquet"))) == math.ceil(len(rows) / 3)
    part_partial(out, "part-000009-deadbeef.parquet").write_bytes(b"PAR1 half a file")
    frame = load_results(out)
    assert frame.height == len(rows)
    assert frame["score_H"].to_list() == pytest.approx([r["score_H"] for r in rows])
    assert frame.schema["objects"] == pl.Int64 and frame.schema["area_x"] == pl.Float64
    assert pl.read_parquet(out / "part-*.parquet").height == len(rows)  # plain readers too


def test_a_retried_success_replaces_the_failed_row(tmp_path: Path) -> None:
    spec, out = spec_of(), tmp_path / "r.parquet"
    open_store(out, spec, resume=False)
    schema = result_schema("sat", spec.axis_keys)
    rows = rows_for(spec)
    first = PartWriter(out, schema)
    for i, row in enumerate(rows):
        first.add({**row, "error": "RuntimeError: boom"} if i == 2 else row)
    first.close()
    assert len(finished_keys(out, retry_failed=False)) == len(rows)
    assert len(finished_keys(out, retry_failed=True)) == len(rows) - 1
    second = PartWriter(out, schema)
    second.add({**rows[2], "score_H": 0.77})
    second.close()
    frame = load_results(out)
    assert frame.height == len(rows) and frame["error"].null_count() == len(rows)
    key = (rows[2]["planner"], rows[2]["setting"], rows[2]["run"])
    hit = frame.filter(
        pl.struct("planner", "setting", "run")
        == pl.lit(dict(zip(("planner", "setting", "run"), key, strict=True)))
    )
    assert hit["score_H"].item() == pytest.approx(0.77)


def test_store_refuses_to_mix_campaigns(tmp_path: Path) -> None:
    out = tmp_path / "r.parquet"
    open_store(out, spec_of(), resume=False)
    with pytest.raises(CampaignStoreError, match="--resume"):
        open_store(out, spec_of(), resume=False)
    open_store(out, spec_of("lawnmower,random,loop", runs=5, area_x="1000,1400,1800"), True)
    other_seed = CampaignSpec("sat", ("random",), parse_axes("sat", ["area_x=1000"]), 1, 8, 30.0)
    with pytest.raises(ParameterError, match="campaign_seed"):
        open_store(out, other_seed, resume=True)
    with pytest.raises(ParameterError, match="axis_keys"):
        open_store(out, spec_of(objects="2,3"), resume=True)
    (tmp_path / "file.parquet").write_bytes(b"x")
    with pytest.raises(CampaignStoreError, match="is a file"):
        open_store(tmp_path / "file.parquet", spec_of(), resume=True)


# -- statistics and the figure ----------------------------------------------------------------


def synthetic_frame(seed: int = 3) -> pl.DataFrame:
    rng = np.random.default_rng(seed)
    rows = []
    for planner, level in (("sat", 0.6), ("lawnmower", 0.5)):
        for area in (1000.0, 1600.0, 2200.0):
            for run in range(6):
                rows.append(
                    {
                        "planner": planner,
                        "setting": f"area_x={area!r}",
                        "run": run,
                        "area_x": area,
                        "score_H": level - area * 1e-4 + rng.normal(0, 0.03) * (run + 1),
                        "error": "ValueError: x"
                        if (planner, area, run) == ("sat", 2200.0, 5)
                        else None,
                    }
                )
    return pl.DataFrame(rows)


def test_summary_matches_numpy() -> None:
    frame = synthetic_frame()
    stats = summarize(frame, "area_x")
    for row in stats.iter_rows(named=True):
        sel = frame.filter(
            (pl.col("planner") == row["planner"]) & (pl.col("area_x") == row["area_x"])
        )
        values = sel.filter(pl.col("error").is_null())["score_H"].to_numpy()
        assert row["n"] == len(values) and row["failed"] == sel.height - len(values)
        assert row["mean"] == pytest.approx(values.mean())
        assert row["std"] == pytest.approx(values.std(ddof=1))
        assert row["q25"] == pytest.approx(np.percentile(values, 25))
        assert row["q75"] == pytest.approx(np.percentile(values, 75))


def test_paired_gain_matches_a_hand_computation() -> None:
    frame = synthetic_frame()
    gain = paired_gain(frame, "sat", "lawnmower", "area_x")
    for row in gain.iter_rows(named=True):
        a, b = (
            frame.filter(
                (pl.col("planner") == p)
                & (pl.col("area_x") == row["area_x"])
                & pl.col("error").is_null()
            )
            .sort("run")
            .select("run", "score_H")
            for p in ("sat", "lawnmower")
        )
        both = a.join(b, on="run", suffix="_b")
        ra, rb = both["score_H"].to_numpy(), both["score_H_b"].to_numpy()
        assert row["pairs"] == len(ra)
        assert row["gain_of_means"] == pytest.approx(ra.mean() / rb.mean() - 1)
        assert row["mean_paired_gain"] == pytest.approx(np.mean(ra / rb - 1))


@pytest.mark.slow
@pytest.mark.parametrize("spread", ["std", "iqr"])
def test_plot_writes_a_png(tmp_path: Path, spread: str) -> None:
    path = plot_campaign(synthetic_frame(), tmp_path / "img" / "fig.png", "area_x", (), spread)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(ParameterError, match="--spread"):
        plot_campaign(synthetic_frame(), tmp_path / "x.png", "area_x", (), "minmax")


def test_unknown_planner_fails_before_any_run(tmp_path: Path) -> None:
    from sat_replay.campaign.runner import run_campaign

    spec = spec_of("lawnmower,no_such_planner")
    with pytest.raises(PlannerError, match="no_such_planner"):
        run_campaign(spec, tmp_path / "r.parquet")
    assert not (tmp_path / "r.parquet").exists()


def test_select_campaign_keeps_only_the_asked_runs(tmp_path: Path) -> None:
    from sat_replay.campaign.store import select_campaign

    big = spec_of("lawnmower,random", runs=3, area_x="1000,1400")
    out = tmp_path / "r.parquet"
    open_store(out, big, resume=False)
    writer = PartWriter(out, result_schema("sat", big.axis_keys))
    for row in rows_for(big):
        writer.add(row)
    writer.close()
    small = spec_of("random", runs=2, area_x="1400")
    got = select_campaign(load_results(out), small)
    assert sorted(got.select("planner", "setting", "run").rows()) == [
        ("random", "area_x=1400.0", 0),
        ("random", "area_x=1400.0", 1),
    ]


def test_the_local_cluster_and_its_http_server_listen_on_loopback_only() -> None:
    from urllib.parse import urlsplit

    from sat_replay.campaign.runner import dask_client

    with dask_client(None, 1) as client:
        info = client.scheduler_info()
        addresses = [info["address"], *info["workers"]]
        http = client.run_on_scheduler(
            lambda dask_scheduler: [
                sock.getsockname()[0] for sock in dask_scheduler.http_server._sockets.values()
            ]
        )
    assert {urlsplit(a).hostname for a in addresses} == {"127.0.0.1"}
    assert http and set(http) == {"127.0.0.1"}
