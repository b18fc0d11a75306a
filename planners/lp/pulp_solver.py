"""Choosing the MILP solver behind PuLP, quietly.

HiGHS prints its banner on the process's standard output the first time a ``Highs`` object is
made, whatever ``msg`` says; that would corrupt ``--json`` output, so the first one is made here
with file descriptor 1 pointed at /dev/null.
"""

from __future__ import annotations

import os
import sys
from functools import cache

import pulp


@cache
def _silence_highs_banner() -> None:
    import highspy

    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as devnull:
            os.dup2(devnull.fileno(), 1)
            highspy.Highs()
    finally:
        os.dup2(saved, 1)
        os.close(saved)


def milp_solver(name: str, time_limit_s: float | None) -> pulp.LpSolver:
    """``"highs"`` (highspy, the default) or ``"cbc"`` (the CBC binary PuLP ships)."""
    if name == "highs":
        _silence_highs_banner()
        return pulp.HiGHS(msg=False, timeLimit=time_limit_s)
    if name == "cbc":
        return pulp.PULP_CBC_CMD(msg=False, timeLimit=time_limit_s)
    raise ValueError(f"MILP solver must be 'highs' or 'cbc', got {name!r}")
