"""Measure what ``recover`` keeps of damaged logs, against the intact logs.

    .venv/bin/python -m tools.fuzz_recover [--mutants 1500] [--seed 0] [LOG ...]

Each mutant is one of the logs (default: every log in ``logs/``) damaged once, the kind drawn
evenly: a bit flipped, a byte changed (anywhere, or in the length field or opcode of a record
outside chunks), a cut, a range of 1-16 bytes or up to a third of the log removed or repeated
(tests/support/log_mutations.py makes them and says which messages must survive: those of
every chunk whose bytes are untouched). Each mutant goes through ``doctor`` and ``recover``;
the recovered log is read back by the mcap library, CRCs checked.

Prints one JSON object per mutant kind and a total: mutants, messages the intact logs hold,
messages recovered, messages of untouched chunks lost (must be 0) and the mutants that lost
any (must be 0), messages recovered that were never written (must be 0), mutants ``doctor``
called healthy although changed (must be 0), mutants ``recover`` refused (exit 2: the start
or the mission metadata is gone), and the slowest ``recover`` in seconds.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import random
import tempfile
import time
from collections import Counter, defaultdict
from pathlib import Path
from typing import Any

from sat_replay.errors import SatReplayError
from sat_replay.log import doctor, recover
from tests.support import log_mutations as lm
from tests.support.paths import LOGS

KINDS = ("bit", "byte", "length", "opcode", "cut", "remove", "repeat")


def draw_mutant(rng: random.Random, log: lm.IntactLog, kind: str) -> lm.Mutant:
    size = len(log.data)
    record = rng.randrange(len(log.records))
    value = rng.choice([0x00, 0xFF, 0x80, 0x7F, rng.randrange(256)])
    if kind == "bit":
        return lm.flip_bit(log, rng.randrange(size), rng.randrange(8))
    if kind == "byte":
        return lm.change_byte(log, rng.randrange(size), rng.randrange(256))
    if kind == "length":
        return lm.change_length(log, record, rng.randrange(8), value)
    if kind == "opcode":
        return lm.change_opcode(log, record, value)
    if kind == "cut":
        return lm.truncate(log, rng.randrange(size + 1))
    start = rng.randrange(size)
    span = rng.randint(1, 16) if rng.random() < 0.5 else rng.randint(1, size // 3)
    end = min(size, start + span)
    if kind == "remove":
        return lm.remove_range(log, start, end)
    return lm.duplicate_range(log, start, end)


def measure(mutant: lm.Mutant, root: Path) -> dict[str, Any]:
    path, out = root / "mutant.mcap", root / "recovered.mcap"
    path.write_bytes(mutant.data)
    healthy = False
    with contextlib.suppress(SatReplayError):
        healthy = doctor(path).healthy
    t0 = time.perf_counter()
    try:
        recover(path, out, overwrite=True)
    except SatReplayError:
        return {"refused": 1, "healthy": int(healthy and mutant.changed)}
    seconds = time.perf_counter() - t0
    got = set(lm.library_messages(out))
    lost = len(mutant.must_keep - got)
    return {
        "recovered": len(got),
        "must_keep": len(mutant.must_keep),
        "lost": lost,
        "mutants_losing": int(lost > 0),
        "never_written": len(got - mutant.may_keep),
        "healthy": int(healthy and mutant.changed),
        "refused": 0,
        "recover_s": seconds,
    }


def run(paths: list[Path], mutants: int, seed: int) -> dict[str, Counter[str]]:
    rng = random.Random(seed)
    logs = [lm.intact_log(p) for p in paths]
    totals: dict[str, Counter[str]] = defaultdict(Counter)
    slowest: dict[str, float] = defaultdict(float)
    with tempfile.TemporaryDirectory(prefix="sat-replay-fuzz-") as tmp:
        for i in range(mutants):
            log, kind = rng.choice(logs), KINDS[i % len(KINDS)]
            found = measure(draw_mutant(rng, log, kind), Path(tmp))
            found["intact"] = len(log.universe)
            seconds = found.pop("recover_s", 0.0)
            for key in (kind, "total"):
                totals[key].update({"mutants": 1, **found})
                slowest[key] = max(slowest[key], seconds)
    for key, counts in totals.items():
        counts["slowest_recover_ms"] = round(1000 * slowest[key])
    return totals


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("logs", nargs="*", type=Path)
    parser.add_argument("--mutants", type=int, default=1500)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    paths = args.logs or sorted(LOGS.glob("*.mcap"))
    totals = run(paths, args.mutants, args.seed)
    for kind in (*KINDS, "total"):
        print(json.dumps({"kind": kind, **totals[kind]}))


if __name__ == "__main__":
    main()
