"""ROS 2 messages of a flight, as the standard definitions have them (rosbags' ROS 2 Humble
type store: no ROS install).

Frames (REP 103/105): ``map`` is our world frame (x forward, start → goal; y left; z up:
right-handed, z up, as REP 103 asks), ``base_link`` the body (FLU: x forward, y left, z up),
``camera_depth_optical_frame`` the depth camera's optical frame (OpenCV: z forward, x right,
y down) at the body origin, looking along the body's x (our camera has no offset). Stamps
are the trial's time from 0 (s → ``builtin_interfaces/Time``).

What each topic carries (:data:`TOPICS`):

- ``/camera/depth/image_rect_raw`` ``sensor_msgs/msg/Image``: the newest depth frame,
  ``32FC1`` metres (NaN: invalid, as REP 118 has it), the camera's resolution;
- ``/camera/depth/camera_info`` ``sensor_msgs/msg/CameraInfo``: its pinhole intrinsics (no
  distortion), so that RViz's DepthCloud and ``depth_image_proc`` can unproject it;
- ``/odom`` ``nav_msgs/msg/Odometry``: pose in ``map``, twist in ``base_link`` (REP 105's
  child frame) with the body rate (from consecutive attitudes), at the planning rate; the
  covariances hold the odometry noise of the flight's conditions (zero: exact);
- ``/tf`` ``tf2_msgs/msg/TFMessage``: ``map`` → ``base_link``; ``/tf_static``: ``base_link``
  → ``camera_depth_optical_frame``;
- ``/pilot/trajectory`` ``nav_msgs/msg/Path``: the plan sampled every 0.1 s over its
  horizon, in ``map``, stamped at the planning time, each pose at its own time on the plan;
- ``/pilot/control_points`` ``nav_msgs/msg/Path``: the plan's Bézier control points in
  ``map``, segment by segment (pose ``i·(m+1) + j`` is control point j of segment i; the
  segment duration is the horizon over the segment count; orientation identity);
- ``/pilot/obstacles`` ``visualization_msgs/msg/MarkerArray``: the arena's obstacles
  (``CYLINDER`` along its axis, ``CUBE`` yawed), once at t = 0;
- ``/goal_pose`` ``geometry_msgs/msg/PoseStamped``: the goal in ``map``, once at t = 0 (what
  ``pilot ros2 --replay`` gives the node as its goal).
"""

from __future__ import annotations

from functools import cache
from typing import Any

import numpy as np

#: topic → message type
TOPICS = {
    "/camera/depth/image_rect_raw": "sensor_msgs/msg/Image",
    "/camera/depth/camera_info": "sensor_msgs/msg/CameraInfo",
    "/odom": "nav_msgs/msg/Odometry",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/tf_static": "tf2_msgs/msg/TFMessage",
    "/pilot/trajectory": "nav_msgs/msg/Path",
    "/pilot/control_points": "nav_msgs/msg/Path",
    "/pilot/obstacles": "visualization_msgs/msg/MarkerArray",
    "/goal_pose": "geometry_msgs/msg/PoseStamped",
}
MAP, BASE, OPTICAL = "map", "base_link", "camera_depth_optical_frame"
#: base_link → optical frame (x, y, z, w): optical z along body x, x along −y, y along −z
OPTICAL_IN_BASE_XYZW = (-0.5, 0.5, -0.5, 0.5)
PATH_STEP_S = 0.1  # the planned trajectory's sampling on /pilot/trajectory (s)


def lift(points: np.ndarray, altitude: float) -> np.ndarray:
    """float[..., 3] points: 3-D ones as they are, 2-D ones (the fixed-wing's horizontal
    plans) at ``altitude`` (m)."""
    p = np.asarray(points, float)
    if p.shape[-1] == 3:
        return p
    return np.concatenate([p, np.full((*p.shape[:-1], 1), altitude)], axis=-1)


@cache
def typestore():
    """rosbags' ROS 2 Humble type store (the standard message definitions)."""
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_HUMBLE)


@cache
def type_hash(typename: str) -> str | None:
    """The RIHS01 type hash of a standard type (``nav_msgs/msg/Path``) as ROS 2 Jazzy
    computes it (rosbags' Jazzy definitions), or None for a type they do not hold."""
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    return store.hash_rihs01(typename) if typename in store.types else None


def msgdef(typename: str) -> str:
    """The ``ros2msg`` definition text of a type with its dependencies (MCAP schemas)."""
    return typestore().generate_msgdef(typename, ros_version=2)[0]


def _t(name: str):
    return typestore().types[name]


def stamp(t_s: float):
    ns = round(t_s * 1e9)
    return _t("builtin_interfaces/msg/Time")(sec=ns // 1_000_000_000,
                                             nanosec=ns % 1_000_000_000)


def header(t_s: float, frame: str):
    return _t("std_msgs/msg/Header")(stamp=stamp(t_s), frame_id=frame)


def quaternion_xyzw(rotation: np.ndarray) -> np.ndarray:
    """float[4] (x, y, z, w), w ≥ 0, of a rotation matrix float[3, 3]."""
    r = np.asarray(rotation, float)
    w = np.sqrt(max(0.0, 1.0 + r[0, 0] + r[1, 1] + r[2, 2])) / 2
    x = np.sqrt(max(0.0, 1.0 + r[0, 0] - r[1, 1] - r[2, 2])) / 2
    y = np.sqrt(max(0.0, 1.0 - r[0, 0] + r[1, 1] - r[2, 2])) / 2
    z = np.sqrt(max(0.0, 1.0 - r[0, 0] - r[1, 1] + r[2, 2])) / 2
    x = np.copysign(x, r[2, 1] - r[1, 2])
    y = np.copysign(y, r[0, 2] - r[2, 0])
    z = np.copysign(z, r[1, 0] - r[0, 1])
    q = np.array([x, y, z, w])
    return q / np.linalg.norm(q)


def rotation_from_xyzw(q) -> np.ndarray:
    """float[3, 3] of a unit quaternion (x, y, z, w)."""
    x, y, z, w = np.asarray(q, float) / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _point(p) -> Any:
    return _t("geometry_msgs/msg/Point")(x=float(p[0]), y=float(p[1]), z=float(p[2]))


def _quat(q) -> Any:
    return _t("geometry_msgs/msg/Quaternion")(x=float(q[0]), y=float(q[1]), z=float(q[2]),
                                              w=float(q[3]))


def _vector(v) -> Any:
    return _t("geometry_msgs/msg/Vector3")(x=float(v[0]), y=float(v[1]), z=float(v[2]))


def _pose(p, q=(0.0, 0.0, 0.0, 1.0)) -> Any:
    return _t("geometry_msgs/msg/Pose")(position=_point(p), orientation=_quat(q))


def image(t_s: float, depth_m: np.ndarray):
    """``sensor_msgs/msg/Image``, ``32FC1`` metres, little-endian; the simulator's invalid
    0 written as NaN (REP 118)."""
    d = np.ascontiguousarray(np.where(depth_m > 0, depth_m, np.nan), dtype="<f4")
    h, w = d.shape
    return _t("sensor_msgs/msg/Image")(header=header(t_s, OPTICAL), height=h, width=w,
                                       encoding="32FC1", is_bigendian=0, step=4 * w,
                                       data=d.view(np.uint8).reshape(-1))


def camera_info(t_s: float, height: int, width: int, fx: float, fy: float, cx: float,
                cy: float):
    """``sensor_msgs/msg/CameraInfo`` of a distortion-free pinhole (pixels)."""
    k = np.array([fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0])
    p = np.array([fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0])
    roi = _t("sensor_msgs/msg/RegionOfInterest")(x_offset=0, y_offset=0, height=0, width=0,
                                                 do_rectify=False)
    return _t("sensor_msgs/msg/CameraInfo")(
        header=header(t_s, OPTICAL), height=height, width=width, distortion_model="plumb_bob",
        d=np.zeros(5), k=k, r=np.eye(3).reshape(-1), p=p, binning_x=0, binning_y=0, roi=roi)


def odometry(t_s: float, position_w, rotation_wb, velocity_b, rate_b=(0.0, 0.0, 0.0),
             position_sigma_m: float = 0.0, velocity_sigma_mps: float = 0.0):
    """``nav_msgs/msg/Odometry``: pose in ``map``, twist (velocity and body rate ``rate_b``,
    rad/s) in ``base_link``; the covariances' position and linear-velocity diagonals are
    the odometry noise's variances (zero: exact)."""
    pose_cov, twist_cov = np.zeros((6, 6)), np.zeros((6, 6))
    pose_cov[:3, :3] = position_sigma_m ** 2 * np.eye(3)
    twist_cov[:3, :3] = velocity_sigma_mps ** 2 * np.eye(3)
    pose = _t("geometry_msgs/msg/PoseWithCovariance")(
        pose=_pose(position_w, quaternion_xyzw(rotation_wb)), covariance=pose_cov.reshape(-1))
    twist = _t("geometry_msgs/msg/TwistWithCovariance")(
        twist=_t("geometry_msgs/msg/Twist")(linear=_vector(velocity_b),
                                            angular=_vector(rate_b)),
        covariance=twist_cov.reshape(-1))
    return _t("nav_msgs/msg/Odometry")(header=header(t_s, MAP), child_frame_id=BASE,
                                       pose=pose, twist=twist)


def transform(t_s: float, parent: str, child: str, translation, rotation_xyzw):
    tf = _t("geometry_msgs/msg/Transform")(translation=_vector(translation),
                                           rotation=_quat(rotation_xyzw))
    return _t("geometry_msgs/msg/TransformStamped")(header=header(t_s, parent),
                                                    child_frame_id=child, transform=tf)


def tf_message(transforms: list) -> Any:
    return _t("tf2_msgs/msg/TFMessage")(transforms=transforms)


def pose_stamped(t_s: float, position_w):
    return _t("geometry_msgs/msg/PoseStamped")(header=header(t_s, MAP), pose=_pose(position_w))


def path(t_s: float, positions_w: np.ndarray, times_s=None):
    """``nav_msgs/msg/Path`` of float[N, 3] positions in ``map`` (orientation identity),
    stamped ``t_s``; pose i at ``t_s + times_s[i]`` (None: all at ``t_s``)."""
    stamped = _t("geometry_msgs/msg/PoseStamped")
    times = np.zeros(len(positions_w)) if times_s is None else np.asarray(times_s, float)
    poses = [stamped(header=header(t_s + dt, MAP), pose=_pose(p))
             for p, dt in zip(positions_w, times, strict=True)]
    return _t("nav_msgs/msg/Path")(header=header(t_s, MAP), poses=poses)


def obstacle_markers(obstacles) -> Any:
    """``visualization_msgs/msg/MarkerArray`` of an arena's cylinders and boxes."""
    marker, colour = _t("visualization_msgs/msg/Marker"), _t("std_msgs/msg/ColorRGBA")
    duration = _t("builtin_interfaces/msg/Duration")(sec=0, nanosec=0)
    out = []
    for i, o in enumerate(obstacles):
        d = o.to_dict()
        if d["type"] == "cylinder":
            axis = np.asarray(d["axis"], float)
            q = _z_to(axis)
            kind, scale = marker.CYLINDER, (2 * d["radius"], 2 * d["radius"], d["height"])
        else:
            yaw = d["yaw"]
            q = np.array([0.0, 0.0, np.sin(yaw / 2), np.cos(yaw / 2)])
            kind, scale = marker.CUBE, d["size"]
        out.append(marker(
            header=header(0.0, MAP), ns="obstacles", id=i, type=kind, action=marker.ADD,
            pose=_pose(d["center"], q), scale=_vector(scale),
            color=colour(r=0.3, g=0.5, b=0.8, a=0.8), lifetime=duration, frame_locked=False,
            points=[], colors=[], texture_resource="",
            texture=_t("sensor_msgs/msg/CompressedImage")(header=header(0.0, MAP), format="",
                                                          data=np.zeros(0, np.uint8)),
            uv_coordinates=[], text="", mesh_resource="",
            mesh_file=_t("visualization_msgs/msg/MeshFile")(filename="",
                                                            data=np.zeros(0, np.uint8)),
            mesh_use_embedded_materials=False))
    return _t("visualization_msgs/msg/MarkerArray")(markers=out)


def _z_to(axis: np.ndarray) -> np.ndarray:
    """The quaternion (x, y, z, w) turning +z onto the unit ``axis``."""
    z = np.array([0.0, 0.0, 1.0])
    axis = axis / np.linalg.norm(axis)
    c = float(z @ axis)
    if c < -1 + 1e-12:
        return np.array([1.0, 0.0, 0.0, 0.0])
    v = np.cross(z, axis)
    q = np.array([*v, 1.0 + c])
    return q / np.linalg.norm(q)


def serialize(message: Any) -> bytes:
    """CDR (little-endian, with its encapsulation header), as ROS 2 puts it on the wire."""
    return bytes(typestore().serialize_cdr(message, message.__msgtype__))
