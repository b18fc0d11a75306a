from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from typing import ClassVar as _ClassVar, Optional as _Optional

DESCRIPTOR: _descriptor.FileDescriptor

class MavlinkRaw(_message.Message):
    __slots__ = ("t_s", "system_id", "component_id", "message_id", "data", "bad", "sent")
    T_S_FIELD_NUMBER: _ClassVar[int]
    SYSTEM_ID_FIELD_NUMBER: _ClassVar[int]
    COMPONENT_ID_FIELD_NUMBER: _ClassVar[int]
    MESSAGE_ID_FIELD_NUMBER: _ClassVar[int]
    DATA_FIELD_NUMBER: _ClassVar[int]
    BAD_FIELD_NUMBER: _ClassVar[int]
    SENT_FIELD_NUMBER: _ClassVar[int]
    t_s: float
    system_id: int
    component_id: int
    message_id: int
    data: bytes
    bad: bool
    sent: bool
    def __init__(self, t_s: _Optional[float] = ..., system_id: _Optional[int] = ..., component_id: _Optional[int] = ..., message_id: _Optional[int] = ..., data: _Optional[bytes] = ..., bad: _Optional[bool] = ..., sent: _Optional[bool] = ...) -> None: ...
