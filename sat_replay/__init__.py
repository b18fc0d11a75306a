"""sat_replay: plan, record and replay UAV search-and-track missions."""

from __future__ import annotations


def __getattr__(name: str) -> str:
    # The version is read from the installed distribution's metadata on first use: importing
    # importlib.metadata costs more than the rest of a `sat-replay --help`.
    if name != "__version__":
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    from importlib.metadata import PackageNotFoundError, version

    try:
        found = version("sat-replay")  # pyproject.toml's, as installed
    except PackageNotFoundError:  # a source tree on sys.path that was never installed
        found = "0+unknown"
    globals()["__version__"] = found
    return found
