"""The MCAP mission log: schemas, writer, reader, recovery of logs cut short.

See docs/log-format.md for the format (topics, schemas, time base, metadata, chunking).
"""

from sat_replay.log.doctor import DoctorReport, doctor
from sat_replay.log.reader import LogSummary, MissionReader
from sat_replay.log.recovery import LogInfo, RecoveryReport, inspect, recover
from sat_replay.log.writer import MissionWriter

__all__ = [
    "DoctorReport",
    "LogInfo",
    "LogSummary",
    "MissionReader",
    "MissionWriter",
    "RecoveryReport",
    "doctor",
    "inspect",
    "recover",
]
