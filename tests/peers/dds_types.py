"""ROS 2 message and service types as Cyclone DDS IDL dataclasses, with the DDS type names
rmw gives them (`pkg::msg::dds_::Type_`). Written from the .msg/.srv definitions."""

from dataclasses import dataclass, field

from cyclonedds.idl import IdlStruct
from cyclonedds.idl.annotations import final
from cyclonedds.idl.types import array, float32, float64, int32, int64, sequence, uint8, uint32, uint64


def ros(pkg, name, kind="msg"):
    return f"{pkg}::{kind}::dds_::{name}_"


@final
@dataclass
class Time(IdlStruct, typename=ros("builtin_interfaces", "Time")):
    sec: int32 = 0
    nanosec: uint32 = 0


@final
@dataclass
class Header(IdlStruct, typename=ros("std_msgs", "Header")):
    stamp: Time = field(default_factory=Time)
    frame_id: str = ""


@final
@dataclass
class RegionOfInterest(IdlStruct, typename=ros("sensor_msgs", "RegionOfInterest")):
    x_offset: uint32 = 0
    y_offset: uint32 = 0
    height: uint32 = 0
    width: uint32 = 0
    do_rectify: bool = False


@final
@dataclass
class CameraInfo(IdlStruct, typename=ros("sensor_msgs", "CameraInfo")):
    header: Header = field(default_factory=Header)
    height: uint32 = 0
    width: uint32 = 0
    distortion_model: str = ""
    d: sequence[float64] = field(default_factory=list)
    k: array[float64, 9] = field(default_factory=lambda: [0.0] * 9)
    r: array[float64, 9] = field(default_factory=lambda: [0.0] * 9)
    p: array[float64, 12] = field(default_factory=lambda: [0.0] * 12)
    binning_x: uint32 = 0
    binning_y: uint32 = 0
    roi: RegionOfInterest = field(default_factory=RegionOfInterest)


@final
@dataclass
class Point(IdlStruct, typename=ros("geometry_msgs", "Point")):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@final
@dataclass
class Quaternion(IdlStruct, typename=ros("geometry_msgs", "Quaternion")):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0
    w: float64 = 1.0


@final
@dataclass
class Pose(IdlStruct, typename=ros("geometry_msgs", "Pose")):
    position: Point = field(default_factory=Point)
    orientation: Quaternion = field(default_factory=Quaternion)


@final
@dataclass
class PoseWithCovariance(IdlStruct, typename=ros("geometry_msgs", "PoseWithCovariance")):
    pose: Pose = field(default_factory=Pose)
    covariance: array[float64, 36] = field(default_factory=lambda: [0.0] * 36)


@final
@dataclass
class ObjectHypothesis(IdlStruct, typename=ros("vision_msgs", "ObjectHypothesis")):
    class_id: str = ""
    score: float64 = 0.0


@final
@dataclass
class ObjectHypothesisWithPose(IdlStruct, typename=ros("vision_msgs", "ObjectHypothesisWithPose")):
    hypothesis: ObjectHypothesis = field(default_factory=ObjectHypothesis)
    pose: PoseWithCovariance = field(default_factory=PoseWithCovariance)


@final
@dataclass
class Point2D(IdlStruct, typename=ros("vision_msgs", "Point2D")):
    x: float64 = 0.0
    y: float64 = 0.0


@final
@dataclass
class Pose2D(IdlStruct, typename=ros("vision_msgs", "Pose2D")):
    position: Point2D = field(default_factory=Point2D)
    theta: float64 = 0.0


@final
@dataclass
class BoundingBox2D(IdlStruct, typename=ros("vision_msgs", "BoundingBox2D")):
    center: Pose2D = field(default_factory=Pose2D)
    size_x: float64 = 0.0
    size_y: float64 = 0.0


@final
@dataclass
class Detection2D(IdlStruct, typename=ros("vision_msgs", "Detection2D")):
    header: Header = field(default_factory=Header)
    results: sequence[ObjectHypothesisWithPose] = field(default_factory=list)
    bbox: BoundingBox2D = field(default_factory=BoundingBox2D)
    id: str = ""


@final
@dataclass
class Detection2DArray(IdlStruct, typename=ros("vision_msgs", "Detection2DArray")):
    header: Header = field(default_factory=Header)
    detections: sequence[Detection2D] = field(default_factory=list)


@final
@dataclass
class Image(IdlStruct, typename=ros("sensor_msgs", "Image")):
    header: Header = field(default_factory=Header)
    height: uint32 = 0
    width: uint32 = 0
    encoding: str = ""
    is_bigendian: uint8 = 0
    step: uint32 = 0
    data: sequence[uint8] = field(default_factory=list)


@final
@dataclass
class RoiEncoding(IdlStruct, typename=ros("kpe_msgs", "RoiEncoding")):
    id: str = ""
    x_min: float64 = 0.0
    y_min: float64 = 0.0
    x_max: float64 = 0.0
    y_max: float64 = 0.0
    clipped: bool = False
    angles: sequence[float32] = field(default_factory=list)
    sparse: sequence[float32] = field(default_factory=list)
    dense_channels: uint32 = 0
    dense_height: uint32 = 0
    dense_width: uint32 = 0
    dense: sequence[float32] = field(default_factory=list)
    crop: Image = field(default_factory=Image)


@final
@dataclass
class RoiEncodingArray(IdlStruct, typename=ros("kpe_msgs", "RoiEncodingArray")):
    header: Header = field(default_factory=Header)
    image_width: uint32 = 0
    image_height: uint32 = 0
    fx: float64 = 0.0
    fy: float64 = 0.0
    cx: float64 = 0.0
    cy: float64 = 0.0
    distortion_model: str = ""
    encoding: str = ""
    dense_layout: str = ""
    num_frequencies: uint8 = 0
    rois: sequence[RoiEncoding] = field(default_factory=list)


@final
@dataclass
class KeyValue(IdlStruct, typename=ros("diagnostic_msgs", "KeyValue")):
    key: str = ""
    value: str = ""


@final
@dataclass
class DiagnosticStatus(IdlStruct, typename=ros("diagnostic_msgs", "DiagnosticStatus")):
    level: uint8 = 0
    name: str = ""
    message: str = ""
    hardware_id: str = ""
    values: sequence[KeyValue] = field(default_factory=list)


@final
@dataclass
class DiagnosticArray(IdlStruct, typename=ros("diagnostic_msgs", "DiagnosticArray")):
    header: Header = field(default_factory=Header)
    status: sequence[DiagnosticStatus] = field(default_factory=list)


# rcl_interfaces services (parameter get/set/list).
@final
@dataclass
class ParameterValue(IdlStruct, typename=ros("rcl_interfaces", "ParameterValue")):
    type: uint8 = 0
    bool_value: bool = False
    integer_value: int64 = 0
    double_value: float64 = 0.0
    string_value: str = ""
    byte_array_value: sequence[uint8] = field(default_factory=list)
    bool_array_value: sequence[bool] = field(default_factory=list)
    integer_array_value: sequence[int64] = field(default_factory=list)
    double_array_value: sequence[float64] = field(default_factory=list)
    string_array_value: sequence[str] = field(default_factory=list)


@final
@dataclass
class Parameter(IdlStruct, typename=ros("rcl_interfaces", "Parameter")):
    name: str = ""
    value: ParameterValue = field(default_factory=ParameterValue)


@final
@dataclass
class SetParametersResult(IdlStruct, typename=ros("rcl_interfaces", "SetParametersResult")):
    successful: bool = False
    reason: str = ""


@final
@dataclass
class GetParametersRequest(IdlStruct, typename=ros("rcl_interfaces", "GetParameters_Request", "srv")):
    names: sequence[str] = field(default_factory=list)


@final
@dataclass
class GetParametersResponse(IdlStruct, typename=ros("rcl_interfaces", "GetParameters_Response", "srv")):
    values: sequence[ParameterValue] = field(default_factory=list)


@final
@dataclass
class SetParametersRequest(IdlStruct, typename=ros("rcl_interfaces", "SetParameters_Request", "srv")):
    parameters: sequence[Parameter] = field(default_factory=list)


@final
@dataclass
class SetParametersResponse(IdlStruct, typename=ros("rcl_interfaces", "SetParameters_Response", "srv")):
    results: sequence[SetParametersResult] = field(default_factory=list)


@final
@dataclass
class ListParametersResult(IdlStruct, typename=ros("rcl_interfaces", "ListParametersResult")):
    names: sequence[str] = field(default_factory=list)
    prefixes: sequence[str] = field(default_factory=list)


@final
@dataclass
class ListParametersRequest(IdlStruct, typename=ros("rcl_interfaces", "ListParameters_Request", "srv")):
    prefixes: sequence[str] = field(default_factory=list)
    depth: uint64 = 0


@final
@dataclass
class ListParametersResponse(IdlStruct, typename=ros("rcl_interfaces", "ListParameters_Response", "srv")):
    result: ListParametersResult = field(default_factory=ListParametersResult)


@final
@dataclass
class Clock(IdlStruct, typename=ros("rosgraph_msgs", "Clock")):
    clock: Time = field(default_factory=Time)


# lifecycle_msgs (run --lifecycle)
@final
@dataclass
class State(IdlStruct, typename=ros("lifecycle_msgs", "State")):
    id: uint8 = 0
    label: str = ""


@final
@dataclass
class Transition(IdlStruct, typename=ros("lifecycle_msgs", "Transition")):
    id: uint8 = 0
    label: str = ""


@final
@dataclass
class TransitionDescription(IdlStruct, typename=ros("lifecycle_msgs", "TransitionDescription")):
    transition: Transition = field(default_factory=Transition)
    start_state: State = field(default_factory=State)
    goal_state: State = field(default_factory=State)


@final
@dataclass
class TransitionEvent(IdlStruct, typename=ros("lifecycle_msgs", "TransitionEvent")):
    timestamp: uint64 = 0
    transition: Transition = field(default_factory=Transition)
    start_state: State = field(default_factory=State)
    goal_state: State = field(default_factory=State)


@final
@dataclass
class CompressedImage(IdlStruct, typename=ros("sensor_msgs", "CompressedImage")):
    header: Header = field(default_factory=Header)
    format: str = ""
    data: sequence[uint8] = field(default_factory=list)


# rcl_interfaces' parameter descriptors (describe_parameters)
@final
@dataclass
class FloatingPointRange(IdlStruct, typename=ros("rcl_interfaces", "FloatingPointRange")):
    from_value: float64 = 0.0
    to_value: float64 = 0.0
    step: float64 = 0.0


@final
@dataclass
class IntegerRange(IdlStruct, typename=ros("rcl_interfaces", "IntegerRange")):
    from_value: int64 = 0
    to_value: int64 = 0
    step: uint64 = 0


@final
@dataclass
class ParameterDescriptor(IdlStruct, typename=ros("rcl_interfaces", "ParameterDescriptor")):
    name: str = ""
    type: uint8 = 0
    description: str = ""
    additional_constraints: str = ""
    read_only: bool = False
    dynamic_typing: bool = False
    floating_point_range: sequence[FloatingPointRange, 1] = field(default_factory=list)
    integer_range: sequence[IntegerRange, 1] = field(default_factory=list)


def service_struct_maker(pkg, cyclone_header):
    """`struct(srv, part, fields)`: the IDL type `pkg/srv/<srv>_<part>` with `fields`
    (name, type, default factory), after rmw_cyclonedds_cpp's 16-byte request header when
    `cyclone_header` (the client GUID's last 8 bytes, the sequence number as int32 high,
    uint32 low, which the server echoes before its reply). Built per run, because both
    layouts share one DDS type name."""
    import types

    head = [("guid", array[uint8, 8], lambda: [0] * 8), ("seq_high", int32, int), ("seq_low", uint32, int)]
    head = head if cyclone_header else []

    def struct(srv, part, fields):
        fields = head + fields

        def body(ns):
            ns["__annotations__"] = {k: t for k, t, _ in fields}
            for k, _, d in fields:
                ns[k] = field(default_factory=d)
        cls = types.new_class(f"{srv}_{part}", (IdlStruct,), {"typename": ros(pkg, f"{srv}_{part}", "srv")}, body)
        return final(dataclass(cls))
    return struct


def lifecycle_services(cyclone_header):
    """The lifecycle_msgs service types, {service: (Request, Response)}. With
    `cyclone_header`, each starts with the 16-byte header rmw_cyclonedds_cpp puts in the
    payload (the client GUID's last 8 bytes, the sequence number as int32 high, uint32 low),
    which the server echoes before its reply. Built here, once per run, because both layouts
    share one DDS type name."""
    struct = service_struct_maker("lifecycle_msgs", cyclone_header)
    empty = [("structure_needs_at_least_one_member", uint8, int)]
    transitions = [("available_transitions", sequence[TransitionDescription], list)]
    return {
        "change_state": (struct("ChangeState", "Request", [("transition", Transition, Transition)]),
                         struct("ChangeState", "Response", [("success", bool, bool)])),
        "get_state": (struct("GetState", "Request", empty),
                      struct("GetState", "Response", [("current_state", State, State)])),
        "get_available_states": (struct("GetAvailableStates", "Request", empty),
                                 struct("GetAvailableStates", "Response", [("available_states", sequence[State], list)])),
        "get_available_transitions": (struct("GetAvailableTransitions", "Request", empty),
                                      struct("GetAvailableTransitions", "Response", transitions)),
        "get_transition_graph": (struct("GetTransitionGraph", "Request", empty),
                                 struct("GetTransitionGraph", "Response", transitions)),
    }


def parameter_services(cyclone_header):
    """The six rcl_interfaces parameter services, {service: (Request, Response)}, with rmw_cyclonedds_cpp's 16-byte header first when
    `cyclone_header` (see `lifecycle_services`)."""
    struct = service_struct_maker("rcl_interfaces", cyclone_header)
    return {
        "list_parameters": (struct("ListParameters", "Request", [("prefixes", sequence[str], list), ("depth", uint64, int)]),
                            struct("ListParameters", "Response", [("result", ListParametersResult, ListParametersResult)])),
        "get_parameters": (struct("GetParameters", "Request", [("names", sequence[str], list)]),
                           struct("GetParameters", "Response", [("values", sequence[ParameterValue], list)])),
        "set_parameters": (struct("SetParameters", "Request", [("parameters", sequence[Parameter], list)]),
                           struct("SetParameters", "Response", [("results", sequence[SetParametersResult], list)])),
        "describe_parameters": (struct("DescribeParameters", "Request", [("names", sequence[str], list)]),
                                struct("DescribeParameters", "Response",
                                       [("descriptors", sequence[ParameterDescriptor], list)])),
        "get_parameter_types": (struct("GetParameterTypes", "Request", [("names", sequence[str], list)]),
                                struct("GetParameterTypes", "Response", [("types", sequence[uint8], list)])),
        "set_parameters_atomically": (struct("SetParametersAtomically", "Request", [("parameters", sequence[Parameter], list)]),
                                      struct("SetParametersAtomically", "Response",
                                             [("result", SetParametersResult, SetParametersResult)])),
    }


@final
@dataclass
class Log(IdlStruct, typename=ros("rcl_interfaces", "Log")):
    stamp: Time = field(default_factory=Time)
    level: uint8 = 0
    name: str = ""
    msg: str = ""
    file: str = ""
    function: str = ""
    line: uint32 = 0
