"""Flights as ROS 2 bags: one MCAP file per trial, ROS 2 schemas (``ros2msg``) and CDR.

:class:`FlightRecorder` wraps any planner and keeps, at each planning step, what the vehicle
saw (the newest depth frame, odometry) and what it planned; :func:`write_bag` turns that,
with the arena's obstacles, into an MCAP file that Foxglove and ``ros2 bag`` (Iron and
later read a bare ``.mcap``) open, on the topics of :data:`pilot.ros2.messages.TOPICS`.
Written to ``PATH.tmp`` and renamed, so a killed run leaves no half file under the name.
Needs ``pilot-uav[ros2]`` (``mcap``, ``rosbags``).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from pilot.ros2 import messages as M

#: topics written once at t = 0 and offered transient-local, so that late joiners (tf2's
#: static listener, RViz) get them from ``ros2 bag play``
LATCHED = ("/tf_static", "/pilot/obstacles", "/goal_pose")


def offered_qos(latched: bool) -> str:
    """A channel's ``offered_qos_profiles`` as rosbag2 writes it (Humble's numeric form,
    which later distributions read too): keep-last 1, reliable, transient-local for a
    latched topic and volatile otherwise, the durations infinite."""
    infinite = "\n    sec: 9223372036\n    nsec: 854775807"
    return (f"- history: 1\n  depth: 1\n  reliability: 1\n  durability: {1 if latched else 2}"
            f"\n  deadline:{infinite}\n  lifespan:{infinite}\n  liveliness: 1"
            f"\n  liveliness_lease_duration:{infinite}"
            f"\n  avoid_ros_namespace_conventions: false")


@dataclass
class Step:
    """One planning step: time (s), the newest depth frame float32[H, W] (m), odometry
    (position float[3] m in ``map``, rotation float[3, 3] body → map, velocity float[3] m/s
    in the body frame) and the plan's positions float[N, 3] and control points
    float[M·(m+1), 3] in ``map`` (none for a velocity command), with their times on the plan
    (s; a control point's is its Bézier parameter's)."""

    time_s: float
    depth_m: np.ndarray
    position_w: np.ndarray
    rotation_wb: np.ndarray
    velocity_b: np.ndarray
    path_w: np.ndarray
    control_points_w: np.ndarray
    path_times_s: np.ndarray
    control_times_s: np.ndarray


class FlightRecorder:
    """A planner that flies ``planner`` and keeps each step (:class:`Step`); the plans it
    returns are the wrapped planner's, untouched."""

    def __init__(self, planner: Any) -> None:
        self.planner = planner
        self.steps: list[Step] = []
        self.goal_w: np.ndarray | None = None

    @property
    def needs_privileged(self) -> bool:
        return self.planner.needs_privileged

    @property
    def name(self) -> str:
        return getattr(self.planner, "name", type(self.planner).__name__)

    def reset(self, context: Any) -> None:
        self.steps, self.goal_w = [], np.array(context.goal_w, float)
        self.planner.reset(context)

    def plan(self, observation: Any, privileged: Any = None) -> Any:
        plan = self.planner.plan(observation, privileged)
        altitude = float(observation.position_w[2])
        if plan.trajectory is not None:
            trajectory = plan.trajectory
            times = np.arange(0.0, trajectory.horizon + 1e-9, M.PATH_STEP_S)
            path = M.lift(trajectory.position(times), altitude)
            points = M.lift(trajectory.control_points.reshape(-1, trajectory.basis.dim),
                           altitude)
            b = trajectory.basis
            point_times = ((np.arange(b.num_segments)[:, None] + np.arange(b.degree + 1)
                            / b.degree) * b.segment_duration).reshape(-1)
        else:
            v = M.lift(np.asarray(plan.velocity_command_w, float)[None], 0.0)[0]
            times = np.arange(0.0, 1.0 + 1e-9, M.PATH_STEP_S)
            path = observation.position_w + times[:, None] * v
            points, point_times = np.zeros((0, 3)), np.zeros(0)
        self.steps.append(Step(float(observation.time_s),
                               np.array(observation.depth_m[-1], dtype=np.float32),
                               np.array(observation.position_w, float),
                               np.array(observation.rotation_wb, float),
                               np.array(observation.velocity_b, float), path, points, times,
                               point_times))
        return plan


def body_rates(steps: list[Step]) -> np.ndarray:
    """float[N, 3] body rates (rad/s) at the steps, from consecutive attitudes: the rotation
    vector of R_{k−1}ᵀ R_k over the time between (the first step's: the next one's)."""
    from scipy.spatial.transform import Rotation

    rates = np.zeros((len(steps), 3))
    for k in range(1, len(steps)):
        dt = steps[k].time_s - steps[k - 1].time_s
        if dt > 0:
            turn = steps[k - 1].rotation_wb.T @ steps[k].rotation_wb
            rates[k] = Rotation.from_matrix(turn).as_rotvec() / dt
    if len(steps) > 1:
        rates[0] = rates[1]
    return rates


def intrinsics(height: int, width: int) -> tuple[float, float, float, float]:
    """(fx, fy, cx, cy) px of the simulated D435i at this resolution."""
    from pilot.sensors import DepthCamera

    k = DepthCamera(height=height, width=width).intrinsics
    return k.fx, k.fy, k.cx, k.cy


def write_bag(path: str | Path, steps: list[Step], obstacles: list, goal_w: np.ndarray,
              position_sigma_m: float = 0.0, velocity_sigma_mps: float = 0.0) -> Path:
    """Write one flight's MCAP file (see the module docstring); returns its path. The
    sigmas: the odometry's white noise (m, m/s), written as its covariances."""
    from mcap.writer import Writer

    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as f:
        writer = Writer(f)
        writer.start(profile="ros2", library="pilot-uav")
        channels = {}
        for topic, typename in M.TOPICS.items():
            schema = writer.register_schema(name=typename, encoding="ros2msg",
                                            data=M.msgdef(typename).encode())
            channels[topic] = writer.register_channel(
                topic=topic, message_encoding="cdr", schema_id=schema,
                metadata={"offered_qos_profiles": offered_qos(topic in LATCHED)})
        sequence = 0

        def put(topic: str, t_s: float, message: Any) -> None:
            nonlocal sequence
            ns = round(t_s * 1e9)
            writer.add_message(channels[topic], log_time=ns, publish_time=ns,
                               data=M.serialize(message), sequence=sequence)
            sequence += 1

        put("/tf_static", 0.0, M.tf_message([M.transform(0.0, M.BASE, M.OPTICAL, np.zeros(3),
                                                         M.OPTICAL_IN_BASE_XYZW)]))
        put("/pilot/obstacles", 0.0, M.obstacle_markers(obstacles))
        put("/goal_pose", 0.0, M.pose_stamped(0.0, goal_w))
        shape = steps[0].depth_m.shape if steps else (1, 1)  # one resolution a flight
        camera = intrinsics(*shape)
        for s, rate_b in zip(steps, body_rates(steps), strict=True):
            t = s.time_s
            # odometry first: a reader in log-time order has the pose before the frame
            put("/odom", t, M.odometry(t, s.position_w, s.rotation_wb, s.velocity_b, rate_b,
                                       position_sigma_m, velocity_sigma_mps))
            put("/tf", t, M.tf_message([M.transform(t, M.MAP, M.BASE, s.position_w,
                                                    M.quaternion_xyzw(s.rotation_wb))]))
            put("/camera/depth/camera_info", t, M.camera_info(t, *shape, *camera))
            put("/camera/depth/image_rect_raw", t, M.image(t, s.depth_m))
            put("/pilot/trajectory", t, M.path(t, s.path_w, s.path_times_s))
            put("/pilot/control_points", t, M.path(t, s.control_points_w, s.control_times_s))
        writer.finish()
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
    return path
