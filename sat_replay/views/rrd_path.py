"""Where a Rerun recording may be written: an ``.rrd`` name under the output policy of
:mod:`sat_replay.outputs`. Light (no Rerun), so a command checks it before any work."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from sat_replay.outputs import OutputError, check_output


def check_rrd_path(rrd: Path, inputs: Sequence[Path] = (), what: str = "--rrd") -> None:
    """Refuse ``rrd`` unless it ends in ``.rrd`` and :func:`check_output` accepts it."""
    if rrd.suffix != ".rrd":
        raise OutputError(f"{what} {rrd}: the recording must be an .rrd file")
    check_output(rrd, inputs, what)
