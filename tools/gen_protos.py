"""Regenerate the checked-in protobuf modules of the mission log format.

    .venv/bin/python -m tools.gen_protos           # rewrite sat_replay/log/pb/*_pb2.py(i)
    .venv/bin/python -m tools.gen_protos --check   # exit 1 if the checked-in files are stale

The .proto files live in ``sat_replay/log/schemas/`` and are compiled under the virtual
directory ``sat_replay/`` (``-Isat_replay=sat_replay/log/schemas``), so their descriptors are
named ``sat_replay/<file>.proto`` and cannot clash with another package's ``plan.proto`` in the
protobuf descriptor pool. protoc writes imports between our files as ``from sat_replay import
x_pb2``; they are rewritten to package-relative ``from . import x_pb2``.

The generated code checks the protobuf runtime at import time: the runtime must be at least the
version of the protoc that generated it (printed as JSON on stdout, see ``gencode_version``).
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import sys
import tempfile
from importlib import resources
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SCHEMAS = REPO / "sat_replay" / "log" / "schemas"
PB_DIR = REPO / "sat_replay" / "log" / "pb"
VIRTUAL_DIR = "sat_replay"
_PB_INIT = (
    '"""Generated protobuf modules for the mission log (tools/gen_protos.py). Do not edit."""\n'
)
_IMPORT_RE = re.compile(rf"^from {VIRTUAL_DIR} import (\w+_pb2)", re.MULTILINE)
_VERSION_RE = re.compile(r"# Protobuf Python Version: (\S+)")


def generate(out_dir: Path) -> dict[str, str]:
    """Compile every schema into ``out_dir``; return {file name: text}."""
    from grpc_tools import protoc  # dev-only dependency, imported here on purpose

    protos = sorted(p.name for p in SCHEMAS.glob("*.proto"))
    include = str(resources.files("grpc_tools") / "_proto")
    with tempfile.TemporaryDirectory() as tmp:
        args = [
            "protoc",
            f"-I{VIRTUAL_DIR}={SCHEMAS}",
            f"-I{include}",
            f"--python_out={tmp}",
            f"--pyi_out={tmp}",
            *(f"{VIRTUAL_DIR}/{name}" for name in protos),
        ]
        if protoc.main(args) != 0:
            raise SystemExit(f"protoc failed on {SCHEMAS}")
        files = {"__init__.py": _PB_INIT}
        for path in sorted((Path(tmp) / VIRTUAL_DIR).iterdir()):
            files[path.name] = _IMPORT_RE.sub(r"from . import \1", path.read_text())
    out_dir.mkdir(parents=True, exist_ok=True)
    for name, text in files.items():
        (out_dir / name).write_text(text)
    return files


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="compare, do not write")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        files = generate(Path(tmp))
        versions = sorted(set(_VERSION_RE.findall("".join(files.values()))))
        stale = [n for n, text in files.items() if _read(PB_DIR / n) != text]
        extra = sorted(
            p.name for p in PB_DIR.glob("*_pb2.py*") if p.name not in files and PB_DIR.is_dir()
        )
        if not args.check:
            for path in PB_DIR.glob("*_pb2.py*"):
                path.unlink()
            PB_DIR.mkdir(parents=True, exist_ok=True)
            for name in files:
                shutil.copyfile(Path(tmp) / name, PB_DIR / name)
    report = {
        "gencode_version": versions,
        "protobuf_runtime_min": versions[-1] if versions else None,
        "files": len(files),
        "stale": stale if args.check else [],
        "extra": extra if args.check else [],
        "written": not args.check,
    }
    print(json.dumps(report))
    return 1 if args.check and (stale or extra) else 0


def _read(path: Path) -> str | None:
    return path.read_text() if path.is_file() else None


if __name__ == "__main__":
    sys.exit(main())
