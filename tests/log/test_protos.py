"""The checked-in protobuf modules match the .proto files, and the schemas the log stores are
the ones a viewer needs (Foxglove schema names, the project's package)."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import pytest
from google.protobuf.descriptor_pb2 import FileDescriptorSet
from mcap.reader import make_reader

from sat_replay.log.encode import MESSAGE_CLASSES
from sat_replay.log.topics import TopicKind
from sat_replay.types import MavlinkRaw
from tests.support.paths import REPO
from tests.support.synthetic_mission import SMALL, write_mission


@pytest.mark.skipif(importlib.util.find_spec("grpc_tools") is None, reason="grpcio-tools missing")
def test_generated_modules_are_up_to_date() -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "tools.gen_protos", "--check"],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    report = json.loads(proc.stdout)
    assert proc.returncode == 0, f"stale: {report['stale']} extra: {report['extra']}"
    assert report["protobuf_runtime_min"]


def test_each_topic_kind_names_its_message_class() -> None:
    for kind in TopicKind:
        assert MESSAGE_CLASSES[kind].DESCRIPTOR.full_name == kind.schema_name
    own = [k for k in TopicKind if k.schema_name.startswith("sat_replay.")]
    for kind in own:
        assert MESSAGE_CLASSES[kind].DESCRIPTOR.file.name.startswith("sat_replay/")


def test_stored_schemas_are_self_contained_descriptor_sets(tmp_path: Path) -> None:
    """Each schema record holds the message's file and all its imports (what Foxglove and Rerun
    need to decode without our code)."""
    path = tmp_path / "m.mcap"
    write_mission(path, objects=[*SMALL.objects(), MavlinkRaw(19.95, 1, 1, 0, b"\xfd\x09", False)])
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    names = set()
    for schema in summary.schemas.values():
        assert schema.encoding == "protobuf"
        fds = FileDescriptorSet.FromString(schema.data)
        files = {fd.name for fd in fds.file}
        for fd in fds.file:
            assert set(fd.dependency) <= files
        names.add(schema.name)
    assert names == {k.schema_name for k in TopicKind}
