from google.protobuf.internal import containers as _containers
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Iterable as _Iterable, Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class Point2(_message.Message):
    __slots__ = ("x_m", "y_m")
    X_M_FIELD_NUMBER: _ClassVar[int]
    Y_M_FIELD_NUMBER: _ClassVar[int]
    x_m: float
    y_m: float
    def __init__(self, x_m: _Optional[float] = ..., y_m: _Optional[float] = ...) -> None: ...

class Waypoint(_message.Message):
    __slots__ = ("x_m", "y_m", "loiter_s", "target_id")
    X_M_FIELD_NUMBER: _ClassVar[int]
    Y_M_FIELD_NUMBER: _ClassVar[int]
    LOITER_S_FIELD_NUMBER: _ClassVar[int]
    TARGET_ID_FIELD_NUMBER: _ClassVar[int]
    x_m: float
    y_m: float
    loiter_s: float
    target_id: int
    def __init__(self, x_m: _Optional[float] = ..., y_m: _Optional[float] = ..., loiter_s: _Optional[float] = ..., target_id: _Optional[int] = ...) -> None: ...

class SolverStats(_message.Message):
    __slots__ = ("status", "objective", "wall_s", "iterations", "gap", "message")
    STATUS_FIELD_NUMBER: _ClassVar[int]
    OBJECTIVE_FIELD_NUMBER: _ClassVar[int]
    WALL_S_FIELD_NUMBER: _ClassVar[int]
    ITERATIONS_FIELD_NUMBER: _ClassVar[int]
    GAP_FIELD_NUMBER: _ClassVar[int]
    MESSAGE_FIELD_NUMBER: _ClassVar[int]
    status: str
    objective: float
    wall_s: float
    iterations: int
    gap: float
    message: str
    def __init__(self, status: _Optional[str] = ..., objective: _Optional[float] = ..., wall_s: _Optional[float] = ..., iterations: _Optional[int] = ..., gap: _Optional[float] = ..., message: _Optional[str] = ...) -> None: ...

class UavPlan(_message.Message):
    __slots__ = ("uav_id", "waypoints", "path", "order")
    UAV_ID_FIELD_NUMBER: _ClassVar[int]
    WAYPOINTS_FIELD_NUMBER: _ClassVar[int]
    PATH_FIELD_NUMBER: _ClassVar[int]
    ORDER_FIELD_NUMBER: _ClassVar[int]
    uav_id: int
    waypoints: _containers.RepeatedCompositeFieldContainer[Waypoint]
    path: _containers.RepeatedCompositeFieldContainer[Point2]
    order: _containers.RepeatedScalarFieldContainer[int]
    def __init__(self, uav_id: _Optional[int] = ..., waypoints: _Optional[_Iterable[_Union[Waypoint, _Mapping]]] = ..., path: _Optional[_Iterable[_Union[Point2, _Mapping]]] = ..., order: _Optional[_Iterable[int]] = ...) -> None: ...

class PlanStage(_message.Message):
    __slots__ = ("name", "path", "nodes", "stats")
    NAME_FIELD_NUMBER: _ClassVar[int]
    PATH_FIELD_NUMBER: _ClassVar[int]
    NODES_FIELD_NUMBER: _ClassVar[int]
    STATS_FIELD_NUMBER: _ClassVar[int]
    name: str
    path: _containers.RepeatedCompositeFieldContainer[Point2]
    nodes: _containers.RepeatedScalarFieldContainer[int]
    stats: SolverStats
    def __init__(self, name: _Optional[str] = ..., path: _Optional[_Iterable[_Union[Point2, _Mapping]]] = ..., nodes: _Optional[_Iterable[int]] = ..., stats: _Optional[_Union[SolverStats, _Mapping]] = ...) -> None: ...

class PlanTerm(_message.Message):
    __slots__ = ("name", "value")
    NAME_FIELD_NUMBER: _ClassVar[int]
    VALUE_FIELD_NUMBER: _ClassVar[int]
    name: str
    value: float
    def __init__(self, name: _Optional[str] = ..., value: _Optional[float] = ...) -> None: ...

class Plan(_message.Message):
    __slots__ = ("t_s", "planner", "version", "uavs", "stats", "stages", "terms")
    T_S_FIELD_NUMBER: _ClassVar[int]
    PLANNER_FIELD_NUMBER: _ClassVar[int]
    VERSION_FIELD_NUMBER: _ClassVar[int]
    UAVS_FIELD_NUMBER: _ClassVar[int]
    STATS_FIELD_NUMBER: _ClassVar[int]
    STAGES_FIELD_NUMBER: _ClassVar[int]
    TERMS_FIELD_NUMBER: _ClassVar[int]
    t_s: float
    planner: str
    version: str
    uavs: _containers.RepeatedCompositeFieldContainer[UavPlan]
    stats: SolverStats
    stages: _containers.RepeatedCompositeFieldContainer[PlanStage]
    terms: _containers.RepeatedCompositeFieldContainer[PlanTerm]
    def __init__(self, t_s: _Optional[float] = ..., planner: _Optional[str] = ..., version: _Optional[str] = ..., uavs: _Optional[_Iterable[_Union[UavPlan, _Mapping]]] = ..., stats: _Optional[_Union[SolverStats, _Mapping]] = ..., stages: _Optional[_Iterable[_Union[PlanStage, _Mapping]]] = ..., terms: _Optional[_Iterable[_Union[PlanTerm, _Mapping]]] = ...) -> None: ...
