"""Just-in-time compilation of small CasADi functions (and their derivatives) with the system C
compiler, when one works here; otherwise the functions stay in CasADi's virtual machine."""

from __future__ import annotations

import functools
import os
import tempfile
import warnings
from typing import Any

import casadi as ca

JIT_FLAGS = ("-O2",)


@functools.cache
def jit_options() -> dict[str, Any]:
    """Options that make a Function and every derivative CasADi derives from it compiled C, or
    {} when no compiler works (checked once by compiling a tiny function). Set
    ``SAT_REPLAY_OCP_JIT=0`` to switch compilation off."""
    if os.environ.get("SAT_REPLAY_OCP_JIT", "1") == "0":
        return {}
    directory = os.path.join(tempfile.gettempdir(), f"sat_replay_ocp_jit_{os.getuid()}")
    os.makedirs(directory, exist_ok=True)
    base: dict[str, Any] = {
        "jit": True,
        "compiler": "shell",
        "jit_cleanup": True,
        "jit_options": {"flags": list(JIT_FLAGS), "directory": directory + os.sep},
    }
    opts = {**base, "der_options": dict(base)}
    try:
        x = ca.SX.sym("x")
        probe = ca.Function("jit_probe", [x], [ca.sin(x) * x], opts)
        if abs(float(probe(1.0)) - 0.8414709848) > 1e-6:
            raise RuntimeError("the compiled probe returned a wrong value")
    except Exception as err:  # no compiler, or it failed: run uncompiled
        warnings.warn(f"CasADi JIT unavailable, running uncompiled: {err}", stacklevel=2)
        return {}
    return opts
