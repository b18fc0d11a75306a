"""Campaign results on disk: a Parquet dataset folder that grows one part file at a time.

Layout of ``OUT`` (e.g. ``results.parquet/``) and what sits beside it::

    results.parquet/                   nothing but finished parts, one row per run
        part-000001-3f2a9c1e.parquet
        part-000002-77b0d4aa.parquet
        ...
    results.parquet.manifest.json      what the campaign is (scenario, seed, axes, ...)
    results.parquet.lock               held (fcntl.flock) by the campaign writing OUT

The folder holds Parquet parts only, so every reader takes it as it is:
``polars.read_parquet("OUT")``, ``pyarrow.parquet.read_table("OUT")``, ``pandas.read_parquet``
(polars refuses a folder with any other file in it, hidden or not). The manifest and the parts
being written sit beside the folder.

One campaign writes a folder at a time: :func:`locked_store` holds ``OUT.lock`` from before it
reads which runs are done until its last part is written, and a second campaign on the same
folder (a second ``--resume``, say) is refused at once, so no run is flown twice.

Why a folder of parts: Parquet has its footer at the end, so a single file cannot be appended
to safely; a process killed while rewriting it would lose every finished run. Here each batch of
finished runs is written to a hidden partial file beside ``OUT``, flushed to disk and then
renamed into ``OUT`` (``os.replace``, atomic on POSIX), so a part is either complete or absent,
and an interrupted campaign keeps every part it renamed. :func:`load_results` also removes
rows superseded by a ``--retry-failed`` resume. A folder made with the manifest inside it
(``OUT/campaign.json``) is still read, and ``--resume`` moves its manifest beside it.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import time
import uuid
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import polars as pl

from sat_replay.campaign.execute import COMMON_PARAMS, METRIC_COLUMNS
from sat_replay.campaign.spec import CampaignSpec
from sat_replay.durable import fsync_dir, fsync_file
from sat_replay.errors import ParameterError, SatReplayError
from sat_replay.outputs import write_error
from sat_replay.scenarios import get_scenario

MANIFEST_SUFFIX = ".manifest.json"
LEGACY_MANIFEST = "campaign.json"
FORMAT = "sat_replay.campaign/1"
KEY = ("planner", "setting", "run")
"""A run's identity: planner, canonical setting text, run index."""

_INT_METRICS = ("replans", "fallbacks")


class CampaignStoreError(SatReplayError):
    """The output folder is not a campaign, or is another campaign than the one asked for."""


class CampaignLockedError(CampaignStoreError):
    """Another campaign is writing the output folder."""


LOCK_SUFFIX = ".lock"


def lock_path(out: Path) -> Path:
    """The campaign lock of ``out``: ``OUT.lock`` beside the folder, which holds parts only."""
    return out.with_name(out.name + LOCK_SUFFIX)


@contextmanager
def locked_store(out: Path) -> Iterator[bool]:
    """Hold the campaign lock of ``out`` (made if missing) for the block; yields whether this
    call made the folder. Raises :class:`CampaignLockedError` at once when another process
    holds it. A folder made here and left empty (a campaign that failed before its first
    write) is removed again."""
    made = not out.exists()
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CampaignStoreError(f"--out {out}: cannot make the folder ({exc.strerror})") from None
    fd = _lock(lock_path(out), out)
    try:
        yield made
    finally:
        if made and not any(out.iterdir()):
            with contextlib.suppress(OSError):
                lock_path(out).unlink()
                out.rmdir()
        os.close(fd)  # releases the lock


def _lock(path: Path, out: Path) -> int:
    while True:
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise CampaignStoreError(f"--out {out}: cannot lock it ({exc.strerror})") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 32, 0).decode(errors="replace").strip()
            os.close(fd)
            by = f" (process {holder})" if holder.isdigit() else ""
            raise CampaignLockedError(
                f"--out {out} is being written by another campaign{by}; wait for it to end "
                "or choose another --out"
            ) from None
        try:
            same = os.stat(path).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:  # not removed by a campaign that just gave the folder up
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
            return fd
        os.close(fd)


def _dtype(value: Any) -> pl.DataType:
    if isinstance(value, bool):
        return pl.Boolean()
    if isinstance(value, int):
        return pl.Int64()
    if isinstance(value, float):
        return pl.Float64()
    return pl.String()


def result_schema(scenario: str, axis_keys: Sequence[str]) -> dict[str, pl.DataType]:
    """Column name -> type of a campaign's rows; grid columns take the scenario default's type."""
    defaults = get_scenario(scenario).params_type().as_dict()
    schema: dict[str, pl.DataType] = {
        "planner": pl.String(),
        "planner_version": pl.String(),
        "setting": pl.String(),
        "run": pl.Int64(),
        "seed": pl.Int64(),
        "area_x": pl.Float64(),
        "objects": pl.Int64(),
    }
    for key in (*COMMON_PARAMS, *axis_keys):
        if key in defaults:
            schema[key] = _dtype(defaults[key])
    for key in METRIC_COLUMNS:
        schema[key] = pl.Int64() if key in _INT_METRICS else pl.Float64()
    schema.update(wall_s=pl.Float64(), worker=pl.String(), log=pl.String(), error=pl.String())
    return schema


def manifest_of(spec: CampaignSpec) -> dict[str, Any]:
    """What must agree between a campaign and its ``--resume`` (planners and axis values may
    grow: a resumed campaign can add planners, runs or grid values, never change the seeds)."""
    return {
        "format": FORMAT,
        "scenario": spec.scenario,
        "campaign_seed": spec.campaign_seed,
        "duration_s": spec.duration_s,
        "axis_keys": list(spec.axis_keys),
        "planner_params": {k: dict(v) for k, v in sorted(spec.planner_params.items())},
    }


def check_store(out: Path, spec: CampaignSpec, resume: bool) -> bool:
    """Check, without writing, that ``out`` can take this campaign: absent or empty, or (with
    ``resume``) holding the same campaign. -> whether it already holds it."""
    wanted = manifest_of(spec)
    if out.exists() and not out.is_dir():
        raise CampaignStoreError(f"--out {out} is a file; a campaign writes a folder of parts")
    path = _found_manifest(out)
    if path is None:
        if out.exists() and any(out.iterdir()):
            raise CampaignStoreError(f"--out {out} exists and is not a campaign folder")
        return False
    if not resume:
        raise CampaignStoreError(
            f"--out {out} already holds a campaign; pass --resume to continue it"
            " or choose another --out"
        )
    try:
        found = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise CampaignStoreError(f"{path}: unreadable campaign manifest ({exc})") from None
    for field, value in wanted.items():
        if found.get(field) != value:
            raise ParameterError(
                f"--resume: {out} was made with {field}={found.get(field)!r},"
                f" this campaign has {value!r}"
            )
    return True


def open_store(out: Path, spec: CampaignSpec, resume: bool) -> None:
    """:func:`check_store`, then create ``out`` and its manifest if it does not hold them."""
    if not check_store(out, spec, resume):
        out.mkdir(parents=True, exist_ok=True)
        _write_atomic(manifest_path(out), json.dumps(manifest_of(spec), indent=2).encode())
    elif (out / LEGACY_MANIFEST).exists():
        os.replace(out / LEGACY_MANIFEST, manifest_path(out))  # the folder: parts only
        fsync_dir(out)


def manifest_path(out: Path) -> Path:
    """Where the campaign in ``out`` is described: ``OUT.manifest.json`` beside the folder."""
    return out.with_name(out.name + MANIFEST_SUFFIX)


def _found_manifest(out: Path) -> Path | None:
    for path in (manifest_path(out), out / LEGACY_MANIFEST):
        if path.is_file():
            return path
    return None


def part_partial(out: Path, name: str) -> Path:
    """Where the part ``name`` of ``out`` is written until complete: hidden, beside ``out``."""
    return out.with_name(f".{out.name}.{name}.partial")


def part_files(out: Path) -> list[Path]:
    """The finished part files, in the order they were written."""
    return sorted(out.glob("part-*.parquet"))


def load_results(out: Path) -> pl.DataFrame:
    """Every row of the campaign in ``out``, one per (planner, setting, run): where a key has
    several rows (a failed run retried with ``--retry-failed``) a successful row wins over a
    failed one, and among equals the latest part wins."""
    parts = part_files(out)
    if not parts:
        if _found_manifest(out) is None:
            raise CampaignStoreError(
                f"{out} is not a campaign folder (no {manifest_path(out).name} beside it)"
            )
        return pl.DataFrame()
    frames = [
        pl.read_parquet(p).with_columns(pl.lit(i).alias("_part")) for i, p in enumerate(parts)
    ]
    frame = pl.concat(frames, how="diagonal_relaxed")
    frame = frame.with_row_index("_order").sort(
        [pl.col("error").is_null(), pl.col("_part"), pl.col("_order")]
    )
    frame = frame.unique(subset=list(KEY), keep="last", maintain_order=True)
    return frame.sort("_part", "_order").drop("_part", "_order")


def select_campaign(frame: pl.DataFrame, spec: CampaignSpec) -> pl.DataFrame:
    """The rows of ``frame`` that belong to ``spec`` (its planners, settings and runs): a folder
    extended by earlier resumes may hold more, e.g. more runs of some planners."""
    if frame.is_empty():
        return frame
    keys = pl.DataFrame([t.key for t in spec.tasks()], schema=list(KEY), orient="row").with_columns(
        pl.col("run").cast(frame.schema["run"])
    )
    return frame.join(keys, on=list(KEY), how="semi")


def finished_keys(out: Path, retry_failed: bool) -> set[tuple[str, str, int]]:
    """Keys already in ``out``; with ``retry_failed``, only those of successful runs."""
    frame = load_results(out)
    if frame.is_empty():
        return set()
    if retry_failed:
        frame = frame.filter(pl.col("error").is_null())
    return {(str(p), str(s), int(r)) for p, s, r in frame.select(KEY).iter_rows()}


class PartWriter:
    """Buffers finished rows and writes them as one part file per batch.

    A batch is written when it holds ``batch_rows`` rows or its oldest row is ``flush_s``
    seconds old (checked on each :meth:`add`), and on :meth:`close`.
    """

    def __init__(
        self,
        out: Path,
        schema: Mapping[str, pl.DataType],
        batch_rows: int = 10,
        flush_s: float = 60.0,
    ) -> None:
        if batch_rows < 1:
            raise ParameterError(f"--batch must be at least 1, got {batch_rows}")
        self.out = out
        self.schema = dict(schema)
        self.batch_rows = batch_rows
        self.flush_s = flush_s
        self.rows_written = 0
        self._rows: list[dict[str, Any]] = []
        self._oldest = 0.0
        existing = part_files(out)
        self._next = 1 + max((int(p.name.split("-")[1]) for p in existing), default=0)

    def add(self, row: Mapping[str, Any]) -> None:
        if not self._rows:
            self._oldest = time.monotonic()
        self._rows.append(dict(row))
        if len(self._rows) >= self.batch_rows or time.monotonic() - self._oldest >= self.flush_s:
            self.flush()

    def flush(self) -> Path | None:
        """Write the buffered rows as a new part; None when there was nothing to write."""
        if not self._rows:
            return None
        frame = pl.from_dicts(self._rows, schema=self.schema, strict=False)
        name = f"part-{self._next:06d}-{uuid.uuid4().hex[:8]}.parquet"
        tmp = part_partial(self.out, name)
        try:
            frame.write_parquet(tmp, compression="zstd")
            fsync_file(tmp)
            os.replace(tmp, self.out / name)
        except OSError as exc:
            tmp.unlink(missing_ok=True)
            raise write_error(self.out / name, exc, "campaign part") from None
        fsync_dir(self.out)
        self._next += 1
        self.rows_written += len(self._rows)
        self._rows = []
        return self.out / name

    def close(self) -> None:
        self.flush()


def _write_atomic(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_bytes(data)
    fsync_file(tmp)
    os.replace(tmp, path)
    fsync_dir(path.parent)
