"""The ``sat-replay`` command line (typer + rich)."""
