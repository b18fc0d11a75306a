"""Compile small CasADi functions to C once and load them back (cached on disk).

The functions are generated with :class:`casadi.CodeGenerator`, compiled with the system C
compiler into a shared library named by a hash of the generated source, and loaded with
:func:`casadi.external`. The next process finds the library and skips the compiler. When no
compiler works, the functions are returned as they are (CasADi's virtual machine runs them,
more slowly) and a warning says so. ``SAT_REPLAY_OCP_COMPILE=0`` switches compilation off.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
import warnings
from collections.abc import Sequence
from pathlib import Path

import casadi as ca

CC_FLAGS = ("-O2", "-fPIC", "-shared")


def cache_dir() -> Path:
    """$SAT_REPLAY_CACHE, else $XDG_CACHE_HOME/sat_replay, else ~/.cache/sat_replay; /ocp."""
    root = os.environ.get("SAT_REPLAY_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"),
        "sat_replay",
    )
    return Path(root) / "ocp"


def _compiler() -> str | None:
    return os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc")


def compile_functions(name: str, functions: Sequence[ca.Function]) -> list[ca.Function]:
    """The same functions, compiled (or the originals if compiling is off or fails)."""
    if os.environ.get("SAT_REPLAY_OCP_COMPILE", "1") == "0":
        return list(functions)
    cc = _compiler()
    if cc is None:
        warnings.warn("no C compiler found: OCP functions run uncompiled", stacklevel=2)
        return list(functions)
    gen = ca.CodeGenerator(f"{name}.c")
    for f in functions:
        gen.add(f)
    source = gen.dump()
    digest = hashlib.sha256(
        "\n".join([source, ca.CasadiMeta.version(), cc, *CC_FLAGS]).encode()
    ).hexdigest()[:20]
    directory = cache_dir()
    library = directory / f"{name}_{digest}.so"
    try:
        if not library.exists():
            directory.mkdir(parents=True, exist_ok=True)
            _build(cc, source, library)
        return [ca.external(f.name(), str(library)) for f in functions]
    except (OSError, RuntimeError, subprocess.CalledProcessError) as err:
        warnings.warn(f"compiling OCP functions failed, running uncompiled: {err}", stacklevel=2)
        return list(functions)


def _build(cc: str, source: str, library: Path) -> None:
    """Compile ``source`` into ``library`` atomically (other processes may race us)."""
    with tempfile.TemporaryDirectory(dir=library.parent) as tmp:
        c_file = Path(tmp) / "functions.c"
        c_file.write_text(source)
        out = Path(tmp) / library.name
        subprocess.run(
            [cc, *CC_FLAGS, str(c_file), "-o", str(out), "-lm"],
            check=True,
            capture_output=True,
            timeout=300,
        )
        os.replace(out, library)
