from google.protobuf.internal import containers as _containers
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Iterable as _Iterable, Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class TargetTruth(_message.Message):
    __slots__ = ("target_id", "x_m", "y_m", "vx_mps", "vy_mps")
    TARGET_ID_FIELD_NUMBER: _ClassVar[int]
    X_M_FIELD_NUMBER: _ClassVar[int]
    Y_M_FIELD_NUMBER: _ClassVar[int]
    VX_MPS_FIELD_NUMBER: _ClassVar[int]
    VY_MPS_FIELD_NUMBER: _ClassVar[int]
    target_id: int
    x_m: float
    y_m: float
    vx_mps: float
    vy_mps: float
    def __init__(self, target_id: _Optional[int] = ..., x_m: _Optional[float] = ..., y_m: _Optional[float] = ..., vx_mps: _Optional[float] = ..., vy_mps: _Optional[float] = ...) -> None: ...

class TruthSet(_message.Message):
    __slots__ = ("t_s", "targets")
    T_S_FIELD_NUMBER: _ClassVar[int]
    TARGETS_FIELD_NUMBER: _ClassVar[int]
    t_s: float
    targets: _containers.RepeatedCompositeFieldContainer[TargetTruth]
    def __init__(self, t_s: _Optional[float] = ..., targets: _Optional[_Iterable[_Union[TargetTruth, _Mapping]]] = ...) -> None: ...
