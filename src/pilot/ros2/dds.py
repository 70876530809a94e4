"""ROS 2's message types on Cyclone DDS, without ROS: the IDL structs that ``rmw_cyclonedds``
puts on the wire for the standard messages (``<pkg>::msg::dds_::<Type>_``, final
extensibility, CDR), and ROS 2's topic naming (``rt/`` + the topic name).

Only the types the node speaks: ``sensor_msgs/Image``, ``nav_msgs/Odometry``,
``geometry_msgs/PoseStamped``, ``nav_msgs/Path`` and PX4's ``px4_msgs`` ``TrajectorySetpoint``
and ``OffboardControlMode`` (what PX4's offboard mode takes over its uXRCE-DDS bridge: NED
metres, m/s, m/s², rad) and ``VehicleOdometry`` (what it gives). Field for field the ``.msg``
definitions (ROS 2 Humble; px4_msgs of PX4 v1.16, ``tests/ros2/test_px4.py``). No
``from __future__ import annotations`` here: Cyclone resolves the field types at run time.
"""


from dataclasses import dataclass, field

import cyclonedds.idl.annotations as annotate
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import (
    array,
    bounded_str,
    float32,
    float64,
    int8,
    int32,
    sequence,
    uint8,
    uint32,
    uint64,
)


def topic_name(ros_topic: str) -> str:
    """The DDS topic of a ROS 2 topic (``/odom`` → ``rt/odom``)."""
    return "rt/" + ros_topic.lstrip("/")


@dataclass
@annotate.final
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32 = 0
    nanosec: uint32 = 0


@dataclass
@annotate.final
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time = field(default_factory=Time)
    frame_id: str = ""


@dataclass
@annotate.final
class Image(IdlStruct, typename="sensor_msgs::msg::dds_::Image_"):
    header: Header = field(default_factory=Header)
    height: uint32 = 0
    width: uint32 = 0
    encoding: str = ""
    is_bigendian: uint8 = 0
    step: uint32 = 0
    data: sequence[uint8] = field(default_factory=list)

    @classmethod
    def deserialize(cls, data: bytes, has_header: bool = True, use_version_2=None) -> "Image":
        """Little-endian CDR (what ROS 2 sends) read with ``struct``, ``data`` kept as
        ``bytes`` (cyclonedds' generic reader builds a list of ints: 16 ms for a 848×480
        ``16UC1`` frame, against ~0.05 ms here); anything else goes to the generic one."""
        import struct

        if not has_header or use_version_2 or data[:2] != b"\x00\x01":
            return super().deserialize(data, has_header=has_header,
                                       use_version_2=use_version_2)
        view, at = memoryview(data)[4:], 0

        def u32() -> int:
            nonlocal at
            at += -at % 4
            (value,) = struct.unpack_from("<I", view, at)
            at += 4
            return value

        def string() -> str:
            nonlocal at
            n = u32()
            text = bytes(view[at:at + n - 1]).decode()
            at += n
            return text

        sec, nanosec = u32(), u32()
        frame = string()
        height, width = u32(), u32()
        encoding = string()
        bigendian = view[at]
        at += 1
        step, size = u32(), u32()
        return cls(Header(Time(struct.unpack("<i", struct.pack("<I", sec))[0], nanosec),
                          frame), height, width, encoding, bigendian, step,
                   bytes(view[at:at + size]))


@dataclass
@annotate.final
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
@annotate.final
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
@annotate.final
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0
    w: float64 = 1.0


@dataclass
@annotate.final
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point = field(default_factory=Point)
    orientation: Quaternion = field(default_factory=Quaternion)


@dataclass
@annotate.final
class PoseStamped(IdlStruct, typename="geometry_msgs::msg::dds_::PoseStamped_"):
    header: Header = field(default_factory=Header)
    pose: Pose = field(default_factory=Pose)


@dataclass
@annotate.final
class PoseWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::PoseWithCovariance_"):
    pose: Pose = field(default_factory=Pose)
    covariance: array[float64, 36] = field(default_factory=lambda: [0.0] * 36)


@dataclass
@annotate.final
class Twist(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    linear: Vector3 = field(default_factory=Vector3)
    angular: Vector3 = field(default_factory=Vector3)


@dataclass
@annotate.final
class TwistWithCovariance(IdlStruct,
                          typename="geometry_msgs::msg::dds_::TwistWithCovariance_"):
    twist: Twist = field(default_factory=Twist)
    covariance: array[float64, 36] = field(default_factory=lambda: [0.0] * 36)


@dataclass
@annotate.final
class Odometry(IdlStruct, typename="nav_msgs::msg::dds_::Odometry_"):
    header: Header = field(default_factory=Header)
    child_frame_id: str = ""
    pose: PoseWithCovariance = field(default_factory=PoseWithCovariance)
    twist: TwistWithCovariance = field(default_factory=TwistWithCovariance)


@dataclass
@annotate.final
class Path(IdlStruct, typename="nav_msgs::msg::dds_::Path_"):
    header: Header = field(default_factory=Header)
    poses: sequence[PoseStamped] = field(default_factory=list)


@dataclass
@annotate.final
class TrajectorySetpoint(IdlStruct, typename="px4_msgs::msg::dds_::TrajectorySetpoint_"):
    timestamp: uint64 = 0  # µs
    position: array[float32, 3] = field(default_factory=lambda: [0.0] * 3)  # NED, m
    velocity: array[float32, 3] = field(default_factory=lambda: [0.0] * 3)  # NED, m/s
    acceleration: array[float32, 3] = field(default_factory=lambda: [0.0] * 3)  # m/s²
    jerk: array[float32, 3] = field(default_factory=lambda: [0.0] * 3)  # m/s³
    yaw: float32 = 0.0  # rad, from north, clockwise
    yawspeed: float32 = 0.0  # rad/s


@dataclass
@annotate.final
class OffboardControlMode(IdlStruct, typename="px4_msgs::msg::dds_::OffboardControlMode_"):
    """What PX4's offboard mode controls; its heartbeat (PX4 leaves offboard below 2 Hz)."""

    timestamp: uint64 = 0  # µs
    position: bool = False
    velocity: bool = False
    acceleration: bool = False
    attitude: bool = False
    body_rate: bool = False
    thrust_and_torque: bool = False
    direct_actuator: bool = False


@dataclass
@annotate.final
class VehicleOdometry(IdlStruct, typename="px4_msgs::msg::dds_::VehicleOdometry_"):
    """PX4's odometry (``/fmu/out/vehicle_odometry``): NED or FRD world frame, FRD body."""

    timestamp: uint64 = 0  # µs
    timestamp_sample: uint64 = 0  # µs
    pose_frame: uint8 = 0  # 0 unknown, 1 NED, 2 FRD (world-fixed, a heading offset)
    position: array[float32, 3] = field(default_factory=lambda: [0.0] * 3)  # m
    q: array[float32, 4] = field(default_factory=lambda: [1.0, 0.0, 0.0, 0.0])  # w x y z
    velocity_frame: uint8 = 0  # 0 unknown, 1 NED, 2 FRD, 3 body FRD
    velocity: array[float32, 3] = field(default_factory=lambda: [0.0] * 3)  # m/s
    angular_velocity: array[float32, 3] = field(default_factory=lambda: [0.0] * 3)  # rad/s
    position_variance: array[float32, 3] = field(default_factory=lambda: [0.0] * 3)
    orientation_variance: array[float32, 3] = field(default_factory=lambda: [0.0] * 3)
    velocity_variance: array[float32, 3] = field(default_factory=lambda: [0.0] * 3)
    reset_counter: uint8 = 0
    quality: int8 = 0


#: the rmw_dds_common Gid's size per ROS 2 distribution (Humble pads the 16-byte DDS GUID to
#: 24 bytes; Jazzy and later carry the GUID itself)
GID_BYTES = {"humble": 24, "jazzy": 16}
_DISCOVERY: dict[str, tuple] = {}


def discovery_types(distro: str) -> tuple[type, type, type]:
    """(Gid, NodeEntitiesInfo, ParticipantEntitiesInfo) of ``rmw_dds_common`` for a ROS 2
    distribution: what ``rmw_cyclonedds`` publishes on ``ros_discovery_info`` so that
    ``ros2 node list`` sees a node and its endpoints."""
    if distro not in _DISCOVERY:
        size = GID_BYTES[distro]

        @dataclass
        @annotate.final
        class Gid(IdlStruct, typename="rmw_dds_common::msg::dds_::Gid_"):
            data: array[uint8, size] = field(default_factory=lambda: [0] * size)

        @dataclass
        @annotate.final
        class NodeEntitiesInfo(IdlStruct,
                               typename="rmw_dds_common::msg::dds_::NodeEntitiesInfo_"):
            node_namespace: bounded_str[256] = "/"
            node_name: bounded_str[256] = ""
            reader_gid_seq: sequence[Gid] = field(default_factory=list)
            writer_gid_seq: sequence[Gid] = field(default_factory=list)

        @dataclass
        @annotate.final
        class ParticipantEntitiesInfo(
                IdlStruct, typename="rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_"):
            gid: Gid = field(default_factory=Gid)
            node_entities_info_seq: sequence[NodeEntitiesInfo] = field(default_factory=list)

        _DISCOVERY[distro] = (Gid, NodeEntitiesInfo, ParticipantEntitiesInfo)
    return _DISCOVERY[distro]


def gid(guid, distro: str):
    """The ``Gid`` of a DDS entity's GUID (``uuid.UUID``: its 16 bytes, zero-padded)."""
    cls = discovery_types(distro)[0]
    return cls(list(guid.bytes) + [0] * (GID_BYTES[distro] - 16))


def stamp_s(time: Time) -> float:
    return time.sec + 1e-9 * time.nanosec


def to_time(t_s: float) -> Time:
    ns = round(t_s * 1e9)
    return Time(ns // 1_000_000_000, ns % 1_000_000_000)


def path_cdr(stamp: Time, frame_id: str, positions) -> bytes:
    """A ``nav_msgs/Path`` of poses at ``positions`` (float[N, 3], identity orientation,
    each stamped as the path) in CDR (XCDR1, little-endian, with its encapsulation): the
    bytes ``Path(...).serialize()`` gives, ~20× faster (``struct``, no per-field
    interpretation)."""
    import struct

    name = frame_id.encode() + b"\0"
    out = bytearray(b"\x00\x01\x00\x00")

    def align(n: int) -> None:
        out.extend(b"\0" * (-(len(out) - 4) % n))

    def header() -> None:
        align(4)
        out.extend(struct.pack("<iII", stamp.sec, stamp.nanosec, len(name)))
        out.extend(name)

    header()
    align(4)
    out.extend(struct.pack("<I", len(positions)))
    for p in positions:
        header()
        align(8)
        out.extend(struct.pack("<7d", float(p[0]), float(p[1]), float(p[2]), 0.0, 0.0, 0.0,
                               1.0))
    return bytes(out)


class SerializedPath(Path):
    """A ``Path`` whose CDR is made by :func:`path_cdr` (what the node writes)."""

    def __init__(self, stamp: Time, frame_id: str, positions) -> None:
        super().__init__(Header(stamp, frame_id), [])
        self._cdr = path_cdr(stamp, frame_id, positions)

    def serialize(self, buffer=None, endianness=None, use_version_2=None) -> bytes:
        if use_version_2:
            raise ValueError("SerializedPath holds XCDR1 (ROS 2's representation) only")
        return self._cdr
