"""Hostile but well-formed mission logs: valid MCAP, written with :class:`MissionWriter`, from a
real small log's configuration and messages with values no recorder of ours writes (NaN, +-inf,
0, negative numbers, 1e30, 1e300, huge counts, empty tuples, duplicate ids, times that are not
the log time or that go backwards).

A :class:`Recorded` is a log's configuration and its messages (topic, log time, object); its
methods return changed copies and :meth:`Recorded.write` writes one. A field is named by a path
into the object, e.g. ``x_m``, ``detections[0].x_m``, ``uavs[0].path[0][1]``, ``params.dt_s``
or ``origin.altitude_m`` for the configuration. :mod:`tests.support.strategies`-style
hypothesis strategies at the end draw the changes.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
from collections.abc import Iterator
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from hypothesis import reject
from hypothesis import strategies as st
from mcap.reader import make_reader
from mcap.writer import Writer

from sat_replay.log.config_json import MISSION_METADATA_KEY, MISSION_METADATA_NAME
from sat_replay.log.reader import MissionReader
from sat_replay.log.writer import MissionWriter
from sat_replay.types import MissionConfig

BAD_NUMBERS: tuple[float, ...] = (
    math.nan,
    math.inf,
    -math.inf,
    0.0,
    -1.0,
    -5.0,
    1e-9,
    1e30,
    1e300,
    -1e300,
)
"""Values no recorder of ours writes for a physical quantity."""
BAD_INTEGERS: tuple[int, ...] = (-1, 0, 2**31, 10**9, 2**63 - 1)
"""Counts, ids and seeds no recorder of ours writes (the writer refuses what its types cannot
hold)."""
SIZES = (0, 2, 1000, 200_000)
"""Lengths a tuple field is given: empty, a duplicate, many, far too many."""

_TOKEN = re.compile(r"([A-Za-z_][A-Za-z_0-9]*)|\[(\d+)\]")
Message = tuple[str, float, Any]


@dataclass(frozen=True, repr=False)
class Recorded:
    """A log's configuration and messages, in log order, and the changes made to them (its
    ``repr``, which is what a failing fuzz example prints)."""

    config: MissionConfig
    messages: tuple[Message, ...]
    changes: tuple[str, ...] = ()

    def __repr__(self) -> str:
        base = f"{self.config.scenario} log of {len(self.messages)} messages"
        return f"Recorded({base}, changes={list(self.changes)})"

    @classmethod
    def read(cls, path: Path, until_s: float = math.inf) -> Recorded:
        """The log's messages up to ``until_s`` (views left out: the writer makes them)."""
        with MissionReader(path) as reader:
            msgs = tuple(m for m in reader.messages() if m[1] <= until_s)
            return cls(reader.config, msgs)

    def write(self, path: Path) -> Path:
        """Write it with MissionWriter, each message as it is (raises the writer's
        LogWriteError for a value the format cannot hold)."""
        with MissionWriter(path, self.config, write_fix=False, write_foxglove_grid=False) as w:
            for topic, t_s, obj in self.messages:
                w.write(topic, t_s, obj)
        return path

    def indices(self, kind: type) -> list[int]:
        return [i for i, m in enumerate(self.messages) if type(m[2]) is kind]

    def with_config(self, field: str, value: Any) -> Recorded:
        """``field``: a configuration field (``duration_s``, ``seed``), ``origin.<name>`` or
        ``params.<key>``."""
        head, _, key = field.partition(".")
        if head == "params":
            config = replace(self.config, params={**self.config.params, key: value})
        elif head == "origin":
            config = replace(self.config, origin=replace(self.config.origin, **{key: value}))
        else:
            config = replace(self.config, **{field: value})
        return replace(self, config=config, changes=(*self.changes, f"{field}={value!r}"))

    def with_value(self, index: int, path: str, value: Any) -> Recorded:
        """Message ``index`` with the field at ``path`` set to ``value``."""
        topic, t_s, obj = self.messages[index]
        new = (topic, t_s, set_path(obj, _tokens(path), value))
        return self._with(index, new, f"{topic}@{t_s}.{path}={value!r}")

    def with_length(self, index: int, path: str, n: int) -> Recorded:
        """Message ``index`` with the tuple at ``path`` made ``n`` copies of its first item
        (empty for 0): duplicates, and far too many."""
        topic, t_s, obj = self.messages[index]
        items = get_path(obj, _tokens(path))
        new = tuple(items[:1]) * n if items else ()
        message = (topic, t_s, set_path(obj, _tokens(path), new))
        return self._with(index, message, f"{topic}@{t_s}.{path}: {n} items")

    def with_log_time(self, index: int, t_s: float) -> Recorded:
        """Message ``index`` logged at ``t_s`` (its own ``t_s`` unchanged): its time is not its
        log time, or the log's times go backwards."""
        topic, old_t_s, obj = self.messages[index]
        return self._with(index, (topic, t_s, obj), f"{topic}@{old_t_s} logged at {t_s!r}")

    def without(self, kind: type, before_s: float = math.inf) -> Recorded:
        """The messages of ``kind`` before ``before_s`` left out."""
        kept = tuple(m for m in self.messages if not (type(m[2]) is kind and m[1] < before_s))
        change = f"no {kind.__name__} before {before_s}"
        return replace(self, messages=kept, changes=(*self.changes, change))

    def _with(self, index: int, message: Message, change: str) -> Recorded:
        msgs = list(self.messages)
        msgs[index] = message
        return replace(self, messages=tuple(msgs), changes=(*self.changes, change))


def with_config_json(src: Path, dst: Path, changes: dict[str, Any]) -> Path:
    """Copy the log ``src`` to ``dst`` with the mission configuration's JSON changed (top-level
    keys, or ``origin.<name>``): for values MissionWriter refuses to write (an origin it cannot
    project), as another writer would store them."""
    with open(src, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        metadata = list(reader.iter_metadata())
        messages = list(reader.iter_messages())
    assert summary is not None
    with open(dst, "wb") as out:
        writer = Writer(out)
        writer.start()
        for record in metadata:
            data = dict(record.metadata)
            if record.name == MISSION_METADATA_NAME:
                doc = json.loads(data[MISSION_METADATA_KEY])
                for key, value in changes.items():
                    head, _, name = key.partition(".")
                    (doc[head] if name else doc)[name or key] = value
                data[MISSION_METADATA_KEY] = json.dumps(doc)
            writer.add_metadata(record.name, data)
        schemas = {
            s.id: writer.register_schema(s.name, s.encoding, s.data)
            for s in summary.schemas.values()
        }
        channels = {
            c.id: writer.register_channel(c.topic, c.message_encoding, schemas[c.schema_id])
            for c in summary.channels.values()
        }
        for _, channel, message in messages:
            writer.add_message(
                channels[channel.id], message.log_time, message.data, message.publish_time
            )
        writer.finish()
    return dst


# --- paths into objects ------------------------------------------------------------------


def _tokens(path: str) -> list[str | int]:
    return [name if name else int(index) for name, index in _TOKEN.findall(path)]


def get_path(obj: Any, tokens: list[str | int]) -> Any:
    for tok in tokens:
        obj = obj[tok] if isinstance(tok, int) else getattr(obj, tok)
    return obj


def set_path(obj: Any, tokens: list[str | int], value: Any) -> Any:
    if not tokens:
        return value
    tok, rest = tokens[0], tokens[1:]
    if isinstance(tok, int):
        items = list(obj)
        items[tok] = set_path(items[tok], rest, value)
        return tuple(items)
    return dataclasses.replace(obj, **{tok: set_path(getattr(obj, tok), rest, value)})


def number_paths(obj: Any, prefix: str = "") -> Iterator[tuple[str, type]]:
    """(path, int or float) of every number in ``obj``, through the first item of tuples."""
    if isinstance(obj, bool):
        return
    if isinstance(obj, int | float):
        yield prefix, type(obj)
    elif dataclasses.is_dataclass(obj):
        for f in dataclasses.fields(obj):
            yield from number_paths(
                getattr(obj, f.name), f"{prefix}.{f.name}" if prefix else f.name
            )
    elif isinstance(obj, tuple) and obj:
        yield from number_paths(obj[0], f"{prefix}[0]")


def tuple_paths(obj: Any, prefix: str = "") -> Iterator[str]:
    """Paths of the tuple fields of ``obj`` whose items are objects or pairs (the sets of a
    message: detections, targets, tracks, waypoints, path points, stages)."""
    if not dataclasses.is_dataclass(obj):
        return
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        path = f"{prefix}.{f.name}" if prefix else f.name
        if isinstance(value, tuple) and value and not isinstance(value[0], int | float):
            yield path
            yield from tuple_paths(value[0], f"{path}[0]")


# --- hypothesis strategies -----------------------------------------------------------------

CONFIG_FIELDS = ("duration_s", "seed", "origin.altitude_m", "origin.latitude_deg")


@st.composite
def config_changes(draw: st.DrawFn, rec: Recorded) -> Recorded:
    """One configuration field or parameter set to a hostile value."""
    numeric = [k for k, v in rec.config.params.items() if not isinstance(v, bool | str)]
    field = draw(st.sampled_from([*CONFIG_FIELDS, *(f"params.{k}" for k in numeric)]))
    value = draw(st.sampled_from(BAD_NUMBERS + BAD_INTEGERS))
    return rec.with_config(field, value)


@st.composite
def message_changes(draw: st.DrawFn, rec: Recorded) -> Recorded:
    """One message with a number, a set's length or its log time made hostile."""
    index = draw(st.integers(0, len(rec.messages) - 1))
    _, t_s, obj = rec.messages[index]
    how = draw(st.sampled_from(("number", "length", "log_time")))
    sets = list(tuple_paths(obj))
    if how == "length" and sets:
        return rec.with_length(index, draw(st.sampled_from(sets)), draw(st.sampled_from(SIZES)))
    if how == "log_time":
        return rec.with_log_time(index, draw(st.sampled_from((0.0, t_s / 2, t_s + 7.5, 1e9))))
    path, kind = draw(st.sampled_from(list(number_paths(obj))))
    values = BAD_INTEGERS if kind is int else BAD_NUMBERS
    try:
        return rec.with_value(index, path, draw(st.sampled_from(values)))
    except ValueError:  # the domain type refuses it (a grid of -1 columns): no message to write
        reject()


@st.composite
def hostile(draw: st.DrawFn, rec: Recorded) -> Recorded:
    """One to three hostile changes of the configuration and the messages."""
    n = draw(st.integers(1, 3))
    for _ in range(n):
        rec = draw(st.one_of(config_changes(rec), message_changes(rec)))
    return rec
