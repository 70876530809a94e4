"""PX4's side of the node: its frames (NED world, FRD body) against ROS's (ENU world, FLU
body, REP 103), its odometry as the node's input, and the offboard heartbeat.

Our world frame's x is taken as east and y as north (``map`` → PX4's local frame: north =
y, east = x, down = −z), and the body's FLU is PX4's FRD with y and z negated:

    p_ENU = T p_NED,   R_ENU←FLU = T R_NED←FRD F,   T = [[0, 1, 0], [1, 0, 0], [0, 0, −1]],
    F = diag(1, −1, −1).

A ``VehicleOdometry`` in an ``FRD`` world frame (heading offset from north: PX4 without a
compass or GNSS) is flown as if NED: the planner needs a z-down world-fixed frame, not
north; one in an unknown frame is refused.
"""

from __future__ import annotations

import numpy as np

from pilot.errors import PilotError
from pilot.ros2 import dds
from pilot.ros2.messages import quaternion_xyzw, rotation_from_xyzw

NED_TO_ENU = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
FRD_TO_FLU = np.diag([1.0, -1.0, -1.0])
POSE_NED, POSE_FRD = 1, 2
VELOCITY_NED, VELOCITY_FRD, VELOCITY_BODY_FRD = 1, 2, 3


def odometry_from_px4(msg: dds.VehicleOdometry, stamp: dds.Time, map_frame: str,
                      base_frame: str) -> dds.Odometry:
    """The ``nav_msgs/Odometry`` (pose in ``map_frame`` ENU, twist in ``base_frame`` FLU)
    of a PX4 odometry, stamped ``stamp`` (PX4's own timestamps count from its boot, not ROS
    time); PilotError for an unknown or invalid frame."""
    if msg.pose_frame not in (POSE_NED, POSE_FRD):
        raise PilotError(f"PX4 odometry in pose frame {msg.pose_frame} (expected NED 1 or "
                         f"FRD 2)")
    q = np.asarray(msg.q, float)
    if not np.isfinite(q).all() or not np.isfinite(msg.position).all():
        raise PilotError("PX4 odometry without a valid pose (NaN)")
    r_ned_frd = rotation_from_xyzw(q[[1, 2, 3, 0]])  # PX4's q is (w, x, y, z)
    r_enu_flu = NED_TO_ENU @ r_ned_frd @ FRD_TO_FLU
    v = np.asarray(msg.velocity, float)
    if msg.velocity_frame in (VELOCITY_NED, VELOCITY_FRD):
        v_flu = r_enu_flu.T @ (NED_TO_ENU @ v)
    elif msg.velocity_frame == VELOCITY_BODY_FRD:
        v_flu = FRD_TO_FLU @ v
    else:
        raise PilotError(f"PX4 odometry in velocity frame {msg.velocity_frame} (expected 1, "
                         f"2 or 3)")
    p = NED_TO_ENU @ np.asarray(msg.position, float)
    w = FRD_TO_FLU @ np.asarray(msg.angular_velocity, float)
    x, y, z, qw = quaternion_xyzw(r_enu_flu)
    return dds.Odometry(
        dds.Header(stamp, map_frame), base_frame,
        dds.PoseWithCovariance(dds.Pose(dds.Point(*map(float, p)),
                                       dds.Quaternion(*map(float, (x, y, z, qw))))),
        dds.TwistWithCovariance(dds.Twist(dds.Vector3(*map(float, v_flu)),
                                          dds.Vector3(*map(float, w)))))


def offboard_mode(timestamp_us: int) -> dds.OffboardControlMode:
    """The heartbeat of trajectory-setpoint offboard control (position, velocity and
    acceleration, as the node's setpoints carry)."""
    return dds.OffboardControlMode(timestamp=timestamp_us, position=True, velocity=True,
                                   acceleration=True)
