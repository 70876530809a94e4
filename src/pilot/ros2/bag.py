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


@dataclass
class Step:
    """One planning step: time (s), the newest depth frame float32[H, W] (m), odometry
    (position float[3] m in ``map``, rotation float[3, 3] body → map, velocity float[3] m/s
    in the body frame) and the plan's positions float[N, 3] and control points
    float[M·(m+1), 3] in ``map`` (none for a velocity command)."""

    time_s: float
    depth_m: np.ndarray
    position_w: np.ndarray
    rotation_wb: np.ndarray
    velocity_b: np.ndarray
    path_w: np.ndarray
    control_points_w: np.ndarray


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
        else:
            v = M.lift(np.asarray(plan.velocity_command_w, float)[None], 0.0)[0]
            path = observation.position_w + np.arange(0.0, 1.0 + 1e-9, M.PATH_STEP_S)[:, None] * v
            points = np.zeros((0, 3))
        self.steps.append(Step(float(observation.time_s),
                               np.array(observation.depth_m[-1], dtype=np.float32),
                               np.array(observation.position_w, float),
                               np.array(observation.rotation_wb, float),
                               np.array(observation.velocity_b, float), path, points))
        return plan


def write_bag(path: str | Path, steps: list[Step], obstacles: list, goal_w: np.ndarray
              ) -> Path:
    """Write one flight's MCAP file (see the module docstring); returns its path."""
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
            channels[topic] = writer.register_channel(topic=topic, message_encoding="cdr",
                                                      schema_id=schema)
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
        for s in steps:
            t = s.time_s
            # odometry first: a reader in log-time order has the pose before the frame
            put("/odom", t, M.odometry(t, s.position_w, s.rotation_wb, s.velocity_b))
            put("/tf", t, M.tf_message([M.transform(t, M.MAP, M.BASE, s.position_w,
                                                    M.quaternion_xyzw(s.rotation_wb))]))
            put("/camera/depth/image_rect_raw", t, M.image(t, s.depth_m))
            put("/pilot/trajectory", t, M.path(t, s.path_w))
            put("/pilot/control_points", t, M.path(t, s.control_points_w))
        writer.finish()
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
    return path
