from google.protobuf.internal import containers as _containers
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Iterable as _Iterable, Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class TrackEstimate(_message.Message):
    __slots__ = ("target_id", "mean", "covariance", "age_s")
    TARGET_ID_FIELD_NUMBER: _ClassVar[int]
    MEAN_FIELD_NUMBER: _ClassVar[int]
    COVARIANCE_FIELD_NUMBER: _ClassVar[int]
    AGE_S_FIELD_NUMBER: _ClassVar[int]
    target_id: int
    mean: _containers.RepeatedScalarFieldContainer[float]
    covariance: _containers.RepeatedScalarFieldContainer[float]
    age_s: float
    def __init__(self, target_id: _Optional[int] = ..., mean: _Optional[_Iterable[float]] = ..., covariance: _Optional[_Iterable[float]] = ..., age_s: _Optional[float] = ...) -> None: ...

class TrackSet(_message.Message):
    __slots__ = ("t_s", "tracks", "tentative")
    T_S_FIELD_NUMBER: _ClassVar[int]
    TRACKS_FIELD_NUMBER: _ClassVar[int]
    TENTATIVE_FIELD_NUMBER: _ClassVar[int]
    t_s: float
    tracks: _containers.RepeatedCompositeFieldContainer[TrackEstimate]
    tentative: _containers.RepeatedCompositeFieldContainer[TrackEstimate]
    def __init__(self, t_s: _Optional[float] = ..., tracks: _Optional[_Iterable[_Union[TrackEstimate, _Mapping]]] = ..., tentative: _Optional[_Iterable[_Union[TrackEstimate, _Mapping]]] = ...) -> None: ...

class NvpWindow(_message.Message):
    __slots__ = ("target_id", "nvp_s", "deadline_s", "probability")
    TARGET_ID_FIELD_NUMBER: _ClassVar[int]
    NVP_S_FIELD_NUMBER: _ClassVar[int]
    DEADLINE_S_FIELD_NUMBER: _ClassVar[int]
    PROBABILITY_FIELD_NUMBER: _ClassVar[int]
    target_id: int
    nvp_s: float
    deadline_s: float
    probability: float
    def __init__(self, target_id: _Optional[int] = ..., nvp_s: _Optional[float] = ..., deadline_s: _Optional[float] = ..., probability: _Optional[float] = ...) -> None: ...

class NvpSet(_message.Message):
    __slots__ = ("t_s", "windows")
    T_S_FIELD_NUMBER: _ClassVar[int]
    WINDOWS_FIELD_NUMBER: _ClassVar[int]
    t_s: float
    windows: _containers.RepeatedCompositeFieldContainer[NvpWindow]
    def __init__(self, t_s: _Optional[float] = ..., windows: _Optional[_Iterable[_Union[NvpWindow, _Mapping]]] = ...) -> None: ...

class ProbabilityGrid(_message.Message):
    __slots__ = ("t_s", "origin_x_m", "origin_y_m", "cell_size_m", "nx", "ny", "values")
    T_S_FIELD_NUMBER: _ClassVar[int]
    ORIGIN_X_M_FIELD_NUMBER: _ClassVar[int]
    ORIGIN_Y_M_FIELD_NUMBER: _ClassVar[int]
    CELL_SIZE_M_FIELD_NUMBER: _ClassVar[int]
    NX_FIELD_NUMBER: _ClassVar[int]
    NY_FIELD_NUMBER: _ClassVar[int]
    VALUES_FIELD_NUMBER: _ClassVar[int]
    t_s: float
    origin_x_m: float
    origin_y_m: float
    cell_size_m: float
    nx: int
    ny: int
    values: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, t_s: _Optional[float] = ..., origin_x_m: _Optional[float] = ..., origin_y_m: _Optional[float] = ..., cell_size_m: _Optional[float] = ..., nx: _Optional[int] = ..., ny: _Optional[int] = ..., values: _Optional[_Iterable[float]] = ...) -> None: ...
