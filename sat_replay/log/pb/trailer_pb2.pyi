from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from typing import ClassVar as _ClassVar, Optional as _Optional

DESCRIPTOR: _descriptor.FileDescriptor

class Trailer(_message.Message):
    __slots__ = ("t_s", "level")
    T_S_FIELD_NUMBER: _ClassVar[int]
    LEVEL_FIELD_NUMBER: _ClassVar[int]
    t_s: float
    level: str
    def __init__(self, t_s: _Optional[float] = ..., level: _Optional[str] = ...) -> None: ...
