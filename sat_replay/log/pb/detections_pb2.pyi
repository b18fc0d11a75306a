from google.protobuf.internal import containers as _containers
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Iterable as _Iterable, Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class Detection(_message.Message):
    __slots__ = ("target_id", "x_m", "y_m")
    TARGET_ID_FIELD_NUMBER: _ClassVar[int]
    X_M_FIELD_NUMBER: _ClassVar[int]
    Y_M_FIELD_NUMBER: _ClassVar[int]
    target_id: int
    x_m: float
    y_m: float
    def __init__(self, target_id: _Optional[int] = ..., x_m: _Optional[float] = ..., y_m: _Optional[float] = ...) -> None: ...

class DetectionSet(_message.Message):
    __slots__ = ("t_s", "uav_id", "detections")
    T_S_FIELD_NUMBER: _ClassVar[int]
    UAV_ID_FIELD_NUMBER: _ClassVar[int]
    DETECTIONS_FIELD_NUMBER: _ClassVar[int]
    t_s: float
    uav_id: int
    detections: _containers.RepeatedCompositeFieldContainer[Detection]
    def __init__(self, t_s: _Optional[float] = ..., uav_id: _Optional[int] = ..., detections: _Optional[_Iterable[_Union[Detection, _Mapping]]] = ...) -> None: ...
