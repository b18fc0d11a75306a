"""The project's error tree: every error a user can cause is a :class:`SatReplayError` whose
message is one line naming the file, topic or parameter at fault. The CLI prints that line on
stderr and exits with ``exit_code``; it never shows a traceback for these."""

from __future__ import annotations


class SatReplayError(Exception):
    exit_code = 2


class ParameterError(SatReplayError):
    """An unknown parameter key or a bad value (``--set k=v``, planner parameters)."""


class ScenarioError(SatReplayError):
    """An unknown scenario."""


class PlannerError(SatReplayError):
    """An unknown planner or planner version."""


class OptionError(SatReplayError):
    """A bad command-line option: the message starts with the option's name."""

    def __init__(self, option: str, detail: str) -> None:
        self.option = option
        super().__init__(f"{option}: {detail}")
