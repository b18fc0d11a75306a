"""Importer building blocks: the fix checks, GPS time, the --origin option, the time window."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pyproj import Geod

from sat_replay.importers.base import (
    DROP_REASONS,
    JUMP_CONFIRM_FIXES,
    ImportedFlight,
    ModeChange,
    clean_fixes,
    crop,
    gps_to_unix_s,
    position_records,
    utc_text,
)
from sat_replay.importers.errors import ImportOptionError
from sat_replay.importers.origin import parse_origin
from sat_replay.types import GeoOrigin

GEOD = Geod(ellps="WGS84")


def _walk(n: int, lat0: float = 78.92, lon0: float = 11.90, step_m: float = 4.0) -> np.ndarray:
    """n fixes 0.2 s apart flying north-east at step_m per fix (a 20 m/s UAV)."""
    lons, lats, _ = GEOD.fwd(
        np.full(n, lon0), np.full(n, lat0), np.full(n, 45.0), step_m * np.arange(n)
    )
    return np.column_stack([np.arange(n) * 0.2, lats, lons])


def _records(rows: np.ndarray, fix_ok: list[bool] | None = None):
    return position_records(
        "gps", "GPS", rows[:, 0], rows[:, 1], rows[:, 2], np.full(len(rows), 100.0), fix_ok=fix_ok
    )


def test_every_fault_is_dropped_once_under_its_reason() -> None:
    rows = _walk(40)
    fix_ok = [True] * 40
    rows[3, 1] = math.nan  # not_finite
    fix_ok[5] = False  # no_3d_fix
    rows[7, 1:] = 0.0  # zero_position
    rows[9, 1] = 95.0  # out_of_range
    rows[12, 0] = rows[11, 0]  # duplicate_time
    rows[15, 0] = rows[13, 0] - 0.05  # time_backwards
    lons, lats, _ = GEOD.fwd(rows[20, 2], rows[20, 1], 90.0, 800.0)
    rows[20, 1:] = (lats, lons)  # jump: a one-fix spike 800 m east
    rows[25, 0] = float(2**63 - 1) * 1e-6  # bad_time: a TimeUS of 2^63 - 1
    kept, dropped = clean_fixes(_records(rows, fix_ok), max_speed_mps=120.0)
    assert set(dropped) == set(DROP_REASONS)
    expected = {r: 1 for r in DROP_REASONS}
    assert dropped == expected
    assert len(kept) == 40 - 8
    bad = {3, 5, 7, 9, 12, 15, 20, 25}
    assert np.array_equal(kept.boot_s, np.delete(rows[:, 0], sorted(bad)))
    assert np.all(np.diff(kept.boot_s) > 0)


def test_a_step_confirmed_by_enough_fixes_is_kept_not_the_whole_flight_dropped() -> None:
    """A glitch at the first fix (2 km off) must not make every later fix a 'jump'."""
    rows = _walk(30)
    lons, lats, _ = GEOD.fwd(rows[0, 2], rows[0, 1], 180.0, 2000.0)
    rows[0, 1:] = (lats, lons)
    kept, dropped = clean_fixes(_records(rows))
    # fixes 1.. are a self-consistent track: after JUMP_CONFIRM_FIXES of them the step is
    # accepted, and the lone fix before it is the glitch.
    assert dropped["jump"] == 1
    assert len(kept) == 29 and kept.boot_s[0] == rows[1, 0]
    # and a short glitch (fewer than the confirmation count) is dropped
    rows = _walk(30)
    for i in range(10, 10 + JUMP_CONFIRM_FIXES - 1):
        lons, lats, _ = GEOD.fwd(rows[i, 2], rows[i, 1], 0.0, 900.0)
        rows[i, 1:] = (lats, lons)
    kept, dropped = clean_fixes(_records(rows))
    assert dropped["jump"] == JUMP_CONFIRM_FIXES - 1
    assert len(kept) == 30 - (JUMP_CONFIRM_FIXES - 1)


def test_kept_fixes_respect_the_speed_limit_by_a_geodesic() -> None:
    rng = np.random.default_rng(4)
    rows = _walk(200)
    spikes = rng.choice(np.arange(5, 195), 12, replace=False)
    for i in spikes:
        lons, lats, _ = GEOD.fwd(
            rows[i, 2], rows[i, 1], rng.uniform(0, 360), rng.uniform(300, 3000)
        )
        rows[i, 1:] = (lats, lons)
    kept, dropped = clean_fixes(_records(rows), max_speed_mps=120.0)
    _, _, d = GEOD.inv(
        kept.longitude_deg[:-1],
        kept.latitude_deg[:-1],
        kept.longitude_deg[1:],
        kept.latitude_deg[1:],
    )
    assert np.all(d / np.diff(kept.boot_s) <= 120.0)
    assert dropped["jump"] == len(spikes)
    assert len(kept) + sum(dropped.values()) == 200


def test_gps_time_uses_the_leap_seconds_of_its_date() -> None:
    # 2023-08-09: GPS - UTC = 18 s; the ArduPlane dump's first GPS row (week 2274, 305377400 ms)
    # is 1691585359.4 in the dump's own UTC column.
    assert gps_to_unix_s(np.array([2274]), np.array([305377400]))[0] == pytest.approx(
        1691585359.4, abs=1e-6
    )
    # 2015-11-21: 17 s (the leap second of 2017-01-01 had not happened)
    t = gps_to_unix_s(np.array([1871]), np.array([603882400]))[0]
    assert utc_text(t) == "2015-11-21T23:44:25.400Z"
    assert math.isnan(gps_to_unix_s(np.array([0]), np.array([1000]))[0])


def test_parse_origin() -> None:
    assert parse_origin("78.92, 11.9") == GeoOrigin(78.92, 11.9, 0.0)
    assert parse_origin("1,2,30") == GeoOrigin(1.0, 2.0, 30.0)
    for bad in ("1", "a,b", "95,0", "0,200", "nan,1", "1,2,3,4"):
        with pytest.raises(ImportOptionError, match="--origin"):
            parse_origin(bad)


def test_crop_retimes_and_keeps_the_mode_in_force() -> None:
    rows = _walk(100)
    kept, dropped = clean_fixes(_records(rows))
    flight = ImportedFlight(
        "ardupilot",
        "dataflash-bin",
        __import__("pathlib").Path("x.bin"),
        kept,
        100,
        dropped,
        modes=(ModeChange(-1.0, "MANUAL"), ModeChange(3.0, "AUTO"), ModeChange(12.0, "RTL")),
    )
    part = crop(flight, 5.0, 10.0)
    assert part.boot_t0_s == pytest.approx(5.0)
    assert len(part.fixes) == 26  # 5.0, 5.2, ..., 10.0
    assert [m.name for m in part.modes] == ["AUTO"]
    with pytest.raises(ValueError, match="holds 0 fixes"):
        crop(flight, 50.0, 60.0)
