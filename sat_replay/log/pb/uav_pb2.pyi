from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from typing import ClassVar as _ClassVar, Optional as _Optional

DESCRIPTOR: _descriptor.FileDescriptor

class UavState(_message.Message):
    __slots__ = ("t_s", "uav_id", "x_m", "y_m", "heading_rad", "speed_mps", "turn_rate_rps")
    T_S_FIELD_NUMBER: _ClassVar[int]
    UAV_ID_FIELD_NUMBER: _ClassVar[int]
    X_M_FIELD_NUMBER: _ClassVar[int]
    Y_M_FIELD_NUMBER: _ClassVar[int]
    HEADING_RAD_FIELD_NUMBER: _ClassVar[int]
    SPEED_MPS_FIELD_NUMBER: _ClassVar[int]
    TURN_RATE_RPS_FIELD_NUMBER: _ClassVar[int]
    t_s: float
    uav_id: int
    x_m: float
    y_m: float
    heading_rad: float
    speed_mps: float
    turn_rate_rps: float
    def __init__(self, t_s: _Optional[float] = ..., uav_id: _Optional[int] = ..., x_m: _Optional[float] = ..., y_m: _Optional[float] = ..., heading_rad: _Optional[float] = ..., speed_mps: _Optional[float] = ..., turn_rate_rps: _Optional[float] = ...) -> None: ...
