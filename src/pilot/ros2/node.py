"""``pilot ros2``: the student as a ROS 2-compatible node over Cyclone DDS (no ROS install).

It speaks ROS 2's own types and topic naming (:mod:`.dds`), so ``rmw_cyclonedds`` nodes on
the same domain talk to it. Per depth frame (the planning rate is the camera's):

1. take the newest odometry and goal; build the student's observation: the depth image in
   metres (``32FC1``, or ``16UC1`` millimetres × ``depth_scale_16uc1``), resampled to the
   model's resolution by nearest pixel centres; the pose and the body-frame twist from
   ``nav_msgs/Odometry`` (REP 105: pose in ``map``, twist in ``base_link``); the goal from
   the last ``geometry_msgs/PoseStamped`` (in ``map``);
2. plan with :class:`pilot.planners.student.StudentPlanner` — ``pilot.deploy.Runtime``
   (onnxruntime) and, with ``limits: true``, the same dynamic-limits projection as the
   simulated student's default — so the node's plan is the simulator's on the same inputs;
3. publish the plan as ``nav_msgs/Path`` (every 0.1 s over the horizon, ``map``), its Bézier
   control points as a second ``nav_msgs/Path`` (pose i·(m+1)+j: point j of segment i), and
   a PX4 ``TrajectorySetpoint`` ``setpoint_lookahead_s`` ahead on the plan (NED: north = our
   y, east = our x, down = −z; yaw toward the planned position 1 s ahead, as in simulation).

Inputs that cannot be planned from — no goal yet, no odometry within
``odometry_timeout_s`` of the frame's stamp (stamps, not wall clock: a replayed bag behaves
as the flight did), an image of another encoding, non-finite odometry, or one the runtime
refuses — are counted (``counts``), logged (the first of each kind, then every 100th) and
answered with a hold: a setpoint at the last odometry's position and heading, zero velocity
and acceleration, and no setpoint at all before the first odometry. An empty image is such
an input too. Invalid depth pixels — 16UC1 zeros, NaN and ±inf in 32FC1 (REP 118) — are
read as the simulated camera's invalid 0, which the model learnt. The model expects its
camera at the body origin, along the body's x; the YAML's
``camera_rotation_xyzw`` must be that (the optical frame in ``base_link``).
"""

from __future__ import annotations

import logging
import math
import os
import time
from collections import Counter
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from pilot.domain import bounded, check_domains
from pilot.errors import ConfigError, PilotError
from pilot.ros2 import dds
from pilot.ros2.messages import OPTICAL_IN_BASE_XYZW, PATH_STEP_S, lift, rotation_from_xyzw
from pilot.validation import check_choice, read_config

LOG = logging.getLogger("pilot.ros2")
#: DDS maps domain d to UDP ports 7400 + 250·d: 232 is the last that fits
MAX_DOMAIN_ID = 232
TOPICS = {"depth": "/camera/depth/image_rect_raw", "odometry": "/odom", "goal": "/goal_pose",
          "px4_odometry": "/fmu/out/vehicle_odometry",
          "trajectory": "/pilot/trajectory", "control_points": "/pilot/control_points",
          "setpoint": "/fmu/in/trajectory_setpoint",
          "offboard_mode": "/fmu/in/offboard_control_mode"}
ODOMETRY_SOURCES = ("odometry", "px4")
#: the offboard heartbeat's period (s): PX4 leaves offboard mode below 2 Hz
HEARTBEAT_PERIOD_S = 0.1
#: frames per latency summary line in the log (10 s at 10 Hz)
LATENCY_WINDOW = 100
#: the node's name in the ROS graph (namespace ``/``)
NODE_NAME = "pilot"
#: role → (type, QoS, frame) of each topic, as the node reads and writes it
TOPIC_SPECS = {
    "depth": ("`sensor_msgs/msg/Image`, `16UC1` mm or `32FC1` m", "best effort, depth 1",
              "`camera_frame` (checked)"),
    "odometry": ("`nav_msgs/msg/Odometry`", "best effort, depth 1",
                 "pose in `map_frame`, twist in `base_frame` (REP 105; checked)"),
    "goal": ("`geometry_msgs/msg/PoseStamped`", "reliable", "`map_frame` (checked)"),
    "px4_odometry": ("`px4_msgs/msg/VehicleOdometry`, with `odometry_source: px4`",
                     "best effort, transient local, depth 1 (PX4's)",
                     "NED or FRD world, FRD body (converted)"),
    "trajectory": ("`nav_msgs/msg/Path`, every 0.1 s over the plan", "reliable",
                   "the odometry's"),
    "control_points": ("`nav_msgs/msg/Path`: pose i·(m+1) + j is Bézier point j of "
                       "segment i", "reliable", "the odometry's"),
    "setpoint": ("`px4_msgs/msg/TrajectorySetpoint` (position, velocity, acceleration, yaw)",
                 "best effort", "PX4's NED"),
    "offboard_mode": ("`px4_msgs/msg/OffboardControlMode` (position, velocity, "
                      "acceleration) every 0.1 s once a pose is known", "best effort", "-"),
}


@dataclass(frozen=True)
class NodeConfig:
    """The node's settings (one YAML file; every key optional).

    Attributes:
        model: an ONNX export of a student; None: the shipped ``planner`` for ``platform``.
        planner, platform: the student (``pilot``, ``pilot-paper``, ``pilot-s``, …) and
            its platform.
        limits: also project each plan into the vehicle's limits, as the simulated
            student does by default (off: the node's plan is ``Runtime.step``'s, in the map
            frame; on: ~0.6 ms more a frame, a small QP — docs/ros2.md).
        domain_id: the DDS domain; None (the default): the ``ROS_DOMAIN_ID`` environment
            variable, as every ROS 2 node reads it, else 0. A value here (or
            ``--domain-id``) overrides the variable.
        topics: ROS topic names by role (:data:`TOPICS`).
        sensor_reliability, sensor_depth: the QoS of the depth and odometry subscriptions
            and of the setpoint (ROS 2's sensor-data profile: ``best_effort``, depth 1);
            the goal and the plans are ``reliable``, depth 1.
        map_frame, base_frame, camera_frame: the frames the inputs must be in: the
            odometry's pose and the goal in ``map_frame`` (e.g. ``odom`` for an odometry
            source without a map), its twist in ``base_frame``, the depth image in
            ``camera_frame``. An input in another frame is a counted hold (an empty
            ``frame_id``, unset, passes); the plans are stamped with the odometry's frame.
        camera_rotation_xyzw: the optical frame in ``base_link`` (must be the model's).
        odometry_timeout_s: odometry older than this at a frame's stamp is stale (a hold).
        ros_distro: ``humble`` or ``jazzy``: the layout of the ``ros_discovery_info`` entry
            that announces the node and its endpoints to ``ros2 node list`` (its Gid is 24
            bytes in Humble, 16 from Jazzy on).
        odometry_source: ``odometry`` (``nav_msgs/Odometry`` on ``topics.odometry``) or
            ``px4`` (PX4's ``VehicleOdometry`` on ``topics.px4_odometry``, converted from
            NED/FRD, stamped on arrival: PX4's timestamps count from its boot).
        depth_scale_16uc1: metres per unit of a ``16UC1`` image (RealSense: 0.001).
        setpoint_lookahead_s: where on the plan the setpoint is taken (s after the frame).
        planning_period_s: the node plans on the first frame at least this long (by stamp)
            after the last one it planned on, and drops those in between (``skipped``): the
            student's history of k frames spans k × 0.1 s in training.
    """

    model: str | None = None
    planner: str = "pilot"
    platform: str = "quadrotor"
    limits: bool = False
    domain_id: int | None = bounded(None, ge=0, le=MAX_DOMAIN_ID, kind="computational",
                                    note="DDS maps domain d to UDP ports 7400 + 250·d: 232 "
                                         "is the last that fits")
    topics: dict[str, str] = field(default_factory=lambda: dict(TOPICS))
    sensor_reliability: str = "best_effort"
    odometry_source: str = "odometry"
    ros_distro: str = "humble"
    sensor_depth: int = bounded(1, ge=1, le=1000, unit="messages", kind="computational",
                                note="a QoS history deeper than this only queues stale "
                                     "frames")
    map_frame: str = "map"
    base_frame: str = "base_link"
    camera_frame: str = "camera_depth_optical_frame"
    camera_rotation_xyzw: tuple[float, ...] = OPTICAL_IN_BASE_XYZW  # one value: checked so
    odometry_timeout_s: float = bounded(0.2, gt=0, le=10, unit="s",
                                        note="odometry seconds old is no estimate of the "
                                             "vehicle's state")
    depth_scale_16uc1: float = bounded(0.001, gt=0, le=1, unit="m",
                                       note="metres per unit, RealSense's 0.001; a unit of "
                                            "a metre or more resolves no obstacle")
    setpoint_lookahead_s: float = bounded(0.1, ge=0, le=10, unit="s",
                                          note="a time on the plan, taken at most at its "
                                               "end: 1.5 s for the shipped students")
    planning_period_s: float = bounded(0.1, gt=0, le=10, unit="s",
                                       note="the student's k frames span k × 0.1 s in "
                                            "training; a plan seconds old is no plan")

    def __post_init__(self) -> None:
        if not isinstance(self.topics, dict):
            raise ConfigError(f"ros2 config: topics must be a mapping of roles to topic "
                              f"names, got {self.topics!r:.60}")
        unknown = set(self.topics) - set(TOPICS)
        if unknown:
            raise ConfigError(f"ros2 config: unknown topic role {sorted(unknown)[0]!r} "
                              f"(known: {', '.join(TOPICS)})")
        object.__setattr__(self, "topics", {**TOPICS, **self.topics})
        if self.domain_id is None:
            object.__setattr__(self, "domain_id", environment_domain())
        check_choice(self.sensor_reliability, ("best_effort", "reliable"),
                     "ros2 sensor_reliability")
        check_choice(self.odometry_source, ODOMETRY_SOURCES, "ros2 odometry_source")
        check_choice(self.ros_distro, tuple(dds.GID_BYTES), "ros2 ros_distro")
        check_domains(self)
        for name in ("domain_id", "sensor_depth"):  # the types (check_domains: the ranges)
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int):
                raise ConfigError(f"ros2 config: {name} must be an integer, got {value!r}")
        q = np.asarray(self.camera_rotation_xyzw, float)
        if q.shape != (4,) or abs(abs(float(q @ np.asarray(OPTICAL_IN_BASE_XYZW))) - 1) > 1e-3:
            raise ConfigError(f"ros2 config: camera_rotation_xyzw {q.tolist()} is not the "
                              f"model's camera (optical frame along base_link x: "
                              f"{list(OPTICAL_IN_BASE_XYZW)})")
        for name in ("odometry_timeout_s", "depth_scale_16uc1", "setpoint_lookahead_s",
                     "planning_period_s"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ConfigError(f"ros2 config: {name} must be a number, got {value!r}")

    @classmethod
    def load(cls, path: str | Path | None, **overrides: Any) -> NodeConfig:
        """The YAML file's settings (None: the defaults), ``overrides`` that are not None
        applied."""
        names = {f.name for f in fields(cls)}
        data = (read_config(path, "ros2 config", names, overrides) if path is not None
                else {k: v for k, v in overrides.items() if v is not None})
        if "camera_rotation_xyzw" in data:
            data["camera_rotation_xyzw"] = tuple(data["camera_rotation_xyzw"])
        try:
            return cls(**data)
        except TypeError as err:
            raise ConfigError(f"{path}: {err}") from None


def environment_domain() -> int:
    """The DDS domain ``ROS_DOMAIN_ID`` names (unset or empty: 0, ROS 2's default), or one
    ConfigError naming the variable."""
    value = os.environ.get("ROS_DOMAIN_ID", "").strip()
    if not value:
        return 0
    if not value.isdigit() or int(value) > MAX_DOMAIN_ID:
        raise ConfigError(f"ROS_DOMAIN_ID={value!r} is not a DDS domain (an integer from 0 "
                          f"to {MAX_DOMAIN_ID})")
    return int(value)


def depth_metres(image: dds.Image, shape: tuple[int, int], scale_16uc1: float) -> np.ndarray:
    """float32[h, w] metres from a ``32FC1`` or ``16UC1`` image, nearest-resampled to
    ``shape``, its invalid pixels 0 (the simulated camera's invalid value, which the model
    learnt): 16UC1 zeros, and NaN and ±inf in 32FC1 (REP 118 and ``depth_image_proc`` write
    invalid pixels as NaN). PilotError for another encoding, an empty image, or a size that
    does not match its data."""
    kinds = {"32FC1": "f4", "16UC1": "u2"}
    if image.encoding not in kinds:
        raise PilotError(f"depth encoding {image.encoding!r} (expected 32FC1 or 16UC1)")
    if image.height <= 0 or image.width <= 0:
        raise PilotError(f"empty depth image ({image.height}×{image.width})")
    dtype = np.dtype(kinds[image.encoding]).newbyteorder(">" if image.is_bigendian else "<")
    raw = np.frombuffer(bytes(image.data), dtype=dtype)
    if raw.size != image.height * image.width or image.step != image.width * dtype.itemsize:
        raise PilotError(f"depth image {image.height}×{image.width} (step {image.step}) "
                         f"holds {len(image.data)} bytes")
    depth = raw.reshape(image.height, image.width)
    if (image.height, image.width) != tuple(shape):
        rows = ((np.arange(shape[0]) + 0.5) * image.height / shape[0]).astype(int)
        cols = ((np.arange(shape[1]) + 0.5) * image.width / shape[1]).astype(int)
        depth = depth[np.ix_(rows, cols)]
    out = depth.astype(np.float32)
    if image.encoding == "16UC1":
        return out * np.float32(scale_16uc1)
    out[~np.isfinite(out)] = 0.0
    return out


def _vec(v) -> np.ndarray:
    return np.array([v.x, v.y, v.z], float)


class PilotNode:
    """The planning core of ``pilot ros2``: :meth:`plan` maps the latest messages to the
    node's outputs (no DDS), :meth:`attach` and :meth:`spin_once` move them over DDS."""

    def __init__(self, config: NodeConfig) -> None:
        from pilot.geometry.bezier import BezierBasis
        from pilot.models import SHIPPED, shipped_files
        from pilot.planners import make

        students = {name for _, name in SHIPPED}

        self.config = config
        model = config.model
        if model is None:  # the shipped model of this platform
            files = shipped_files(config.planner, config.platform)
            if files is None or config.planner not in students:
                raise ConfigError(f"ros2: no shipped student {config.planner!r} for the "
                                  f"{config.platform}; give one with --model FILE.onnx")
            model = str(files["onnx"])
        self.planner = make(config.planner, checkpoint=model, limits=config.limits)
        c = self.planner.config
        if c["platform"] != config.platform:
            raise ConfigError(f"{config.model}: a {c['platform']} model, not "
                              f"{config.platform}")
        self.basis = BezierBasis(c["degree"], c["segments"], c["segment_duration_s"],
                                 c["plan_dim"])
        self.shape = (c["depth_height"], c["depth_width"])
        # the published samples of a plan, as maps from its stacked control points
        b = self.basis
        self._path_map = b.sampling_matrix(np.arange(0.0, b.horizon + 1e-9, PATH_STEP_S))
        lookahead = np.array([min(config.setpoint_lookahead_s, b.horizon)])
        self._setpoint_maps = [b.sampling_matrix(lookahead, d) for d in (0, 1, 2)]
        self._ahead_map = b.sampling_matrix(np.array([min(1.0, b.horizon)]))
        self.odometry: dds.Odometry | None = None
        self.goal_w: np.ndarray | None = None
        self.goal_frame = ""
        self.counts: Counter[str] = Counter()
        self.skipped = 0  # frames within the planning period of the last planned one
        #: inputs dropped for arriving older than what the node already had
        self.out_of_order: Counter[str] = Counter()
        self._last_planned_s: float | None = None
        self.latency_s: list[float] = []
        self.summary: str | None = None  # the last latency summary line
        self._writers: dict[str, Any] = {}

    # -- planning (no DDS) --------------------------------------------------------------------

    def set_goal(self, goal: dds.PoseStamped) -> None:
        """A new goal (in ``map``) starts a new flight: the planner's history is reset."""
        from pilot.geometry.bounds import Bounds
        from pilot.planners.base import EpisodeContext
        from pilot.vehicles import make_vehicle

        goal_w = _vec(goal.pose.position)
        if self.goal_w is not None and np.array_equal(goal_w, self.goal_w):
            return
        self._last_planned_s = None
        self.goal_frame = goal.header.frame_id
        vehicle = make_vehicle(self.config.platform)
        big = (-1e4, 1e4)  # the planner keeps no bounds of its own onboard
        self.planner.reset(EpisodeContext(
            platform=self.config.platform, goal_w=goal_w, bounds=Bounds(big, big, big),
            basis=self.basis, max_speed=vehicle.max_speed,
            max_acceleration=vehicle.max_acceleration,
            min_speed=getattr(vehicle.config, "min_speed", 0.0),
            planning_period_s=self.config.planning_period_s,
            vehicle_radius_m=vehicle.radius_m,  # the depth guard's clearance builds on it
            rng=np.random.default_rng(0)))
        self.goal_w = goal_w

    def observation(self, image: dds.Image):
        """The student's observation at ``image``'s stamp, or PilotError saying why not."""
        from pilot.planners.base import Observation

        if self.goal_w is None:
            raise PilotError("no goal yet")
        odom, t = self.odometry, dds.stamp_s(image.header.stamp)
        if odom is None or t - dds.stamp_s(odom.header.stamp) > self.config.odometry_timeout_s:
            raise PilotError("no odometry within "
                             f"{self.config.odometry_timeout_s:g} s of the frame")
        c = self.config
        for what, found, expected in (
                ("the odometry's pose", odom.header.frame_id, c.map_frame),
                ("the odometry's twist", odom.child_frame_id, c.base_frame),
                ("the goal", self.goal_frame, c.map_frame),
                ("the depth image", image.header.frame_id, c.camera_frame)):
            if found and found != expected:
                raise PilotError(f"{what} is in frame {found!r}, not {expected!r}")
        p = _vec(odom.pose.pose.position)
        o = odom.pose.pose.orientation
        r_wb = rotation_from_xyzw([o.x, o.y, o.z, o.w])
        v_b = _vec(odom.twist.twist.linear)
        if not (np.isfinite(p).all() and np.isfinite(r_wb).all() and np.isfinite(v_b).all()):
            raise PilotError("non-finite odometry")
        depth = depth_metres(image, self.shape, self.config.depth_scale_16uc1)
        return Observation(t, depth[None], v_b, np.zeros(3), r_wb.T @ (self.goal_w - p), p,
                           r_wb)

    def plan(self, image: dds.Image) -> tuple[Any, dds.TrajectorySetpoint, dds.Path | None,
                                              dds.Path | None]:
        """(outcome, setpoint, trajectory path, control-point path) for one frame; outcome
        is the plan, or the reason for a hold (paths None)."""
        try:
            observation = self.observation(image)
            plan = self.planner.plan(observation)
        except PilotError as err:
            return self._hold(str(err), image)
        stamp, n = image.header.stamp, self.basis.dim
        frame = self.odometry.header.frame_id or self.config.map_frame
        u = plan.trajectory.control_points.reshape(-1)
        altitude = observation.position_w[2]
        path = dds.SerializedPath(stamp, frame,
                                  lift((self._path_map @ u).reshape(-1, n), altitude))
        points = dds.SerializedPath(stamp, frame, lift(u.reshape(-1, n), altitude))
        return plan, self._setpoint(u, observation, stamp), path, points

    def _hold(self, why: str, image: dds.Image):
        """A hold at the last odometry's pose (its position and heading, zero velocity and
        acceleration); no setpoint at all before the first odometry: the node knows no pose
        to hold, and the origin is no place to fly to."""
        first = self.counts[why] == 0
        self.counts[why] += 1
        if first or self.counts[why] % 100 == 0:
            LOG.warning("hold (%s), %d so far", why, self.counts[why])
        if self.odometry is None:
            return why, None, None, None
        pose = self.odometry.pose.pose
        q = np.array([pose.orientation.x, pose.orientation.y, pose.orientation.z,
                      pose.orientation.w])
        yaw = float("nan")  # PX4 keeps its heading where the odometry gives none
        if np.isfinite(q).all() and np.linalg.norm(q) > 0:
            r_wb = rotation_from_xyzw(q)
            yaw = _ned_yaw(math.atan2(r_wb[1, 0], r_wb[0, 0]))
        setpoint = dds.TrajectorySetpoint(
            timestamp=round(dds.stamp_s(image.header.stamp) * 1e6),
            position=_ned(_vec(pose.position)).tolist(), yaw=yaw)
        return why, setpoint, None, None

    def _setpoint(self, u: np.ndarray, observation, stamp) -> dds.TrajectorySetpoint:
        """The plan's state ``setpoint_lookahead_s`` ahead, in NED; yaw toward the planned
        position 1 s ahead."""
        p, v, a = (m @ u for m in self._setpoint_maps)
        if self.basis.dim == 2:  # the fixed-wing's plan is horizontal, at its altitude
            p, v, a = np.append(p, observation.position_w[2]), np.append(v, 0), np.append(a, 0)
        ahead = self._ahead_map @ u - observation.position_w[:self.basis.dim]
        yaw_enu = math.atan2(ahead[1], ahead[0])
        return dds.TrajectorySetpoint(
            timestamp=round(dds.stamp_s(stamp) * 1e6), position=_ned(p).tolist(),
            velocity=_ned(v).tolist(), acceleration=_ned(a).tolist(),
            yaw=_ned_yaw(yaw_enu),
            yawspeed=float("nan"))

    # -- DDS ---------------------------------------------------------------------------------

    def attach(self, participant=None) -> None:
        """Create this node's readers and writers (on ``participant``, or a new one on the
        configured domain)."""
        from cyclonedds.core import (
            InstanceState,
            Policy,
            Qos,
            ReadCondition,
            SampleState,
            ViewState,
            WaitSet,
        )
        from cyclonedds.domain import DomainParticipant
        from cyclonedds.pub import DataWriter
        from cyclonedds.sub import DataReader
        from cyclonedds.topic import Topic
        from cyclonedds.util import duration

        from pilot.ros2.messages import type_hash

        self.participant = participant or DomainParticipant(self.config.domain_id)
        reliable_policy = Policy.Reliability.Reliable(max_blocking_time=duration(milliseconds=100))
        sensor = Qos(reliable_policy if self.config.sensor_reliability == "reliable"
                     else Policy.Reliability.BestEffort,
                     Policy.History.KeepLast(self.config.sensor_depth))
        reliable = Qos(reliable_policy, Policy.History.KeepLast(1))
        t = self.config.topics

        def topic(role: str, kind):
            return Topic(self.participant, dds.topic_name(t[role]), kind)

        def typed(qos, kind):
            """``qos`` with, on Jazzy, the endpoint's ``typehash=RIHS01_…;`` USER_DATA, as
            ``rmw_cyclonedds`` writes it (PX4's types: none known here)."""
            name = kind.__idl_typename__.replace("::dds_::", "/").replace("::", "/")[:-1]
            digest = type_hash(name) if self.config.ros_distro == "jazzy" else None
            return qos if digest is None else Qos(
                *qos, Policy.Userdata(data=f"typehash={digest};".encode()))

        self._depth = DataReader(self.participant, topic("depth", dds.Image),
                                 qos=typed(sensor, dds.Image))
        self._waitset = WaitSet(self.participant)
        self._waitset.attach(ReadCondition(
            self._depth, SampleState.Any | ViewState.Any | InstanceState.Any))
        if self.config.odometry_source == "px4":  # PX4's publishers: best effort, transient
            px4_out = Qos(Policy.Reliability.BestEffort, Policy.Durability.TransientLocal,
                          Policy.History.KeepLast(1))
            self._odom = DataReader(self.participant,
                                    topic("px4_odometry", dds.VehicleOdometry), qos=px4_out)
        else:
            self._odom = DataReader(self.participant, topic("odometry", dds.Odometry),
                                    qos=typed(sensor, dds.Odometry))
        self._goal = DataReader(self.participant, topic("goal", dds.PoseStamped),
                                qos=typed(reliable, dds.PoseStamped))
        self._writers = {
            "trajectory": DataWriter(self.participant, topic("trajectory", dds.Path),
                                     qos=typed(reliable, dds.Path)),
            "control_points": DataWriter(self.participant, topic("control_points", dds.Path),
                                         qos=typed(reliable, dds.Path)),
            "setpoint": DataWriter(self.participant,
                                   topic("setpoint", dds.TrajectorySetpoint), qos=sensor),
            "offboard_mode": DataWriter(self.participant,
                                        topic("offboard_mode", dds.OffboardControlMode),
                                        qos=sensor)}
        self._last_beat = -math.inf
        self._announce()

    def _announce(self) -> None:
        """Publish the node on ``ros_discovery_info`` as ``rmw_cyclonedds`` does (reliable,
        transient local, keep last 1): the participant's Gid and the node ``/pilot`` with
        its readers' and writers' Gids, in the configured distribution's layout."""
        from cyclonedds.core import Policy, Qos
        from cyclonedds.pub import DataWriter
        from cyclonedds.topic import Topic

        distro = self.config.ros_distro
        _, node_info, participant_info = dds.discovery_types(distro)
        readers = [self._depth, self._odom, self._goal]
        self.discovery_info = participant_info(
            dds.gid(self.participant.guid, distro),
            [node_info("/", NODE_NAME, [dds.gid(r.guid, distro) for r in readers],
                       [dds.gid(w.guid, distro) for w in self._writers.values()])])
        latched = Qos(Policy.Reliability.Reliable(max_blocking_time=0),
                      Policy.Durability.TransientLocal, Policy.History.KeepLast(1))
        self._discovery = DataWriter(
            self.participant, Topic(self.participant, "ros_discovery_info", participant_info),
            qos=latched)
        self._discovery.write(self.discovery_info)

    def due(self, t_s: float) -> bool:
        """Whether a frame stamped ``t_s`` is planned on (``planning_period_s`` since the last
        planned one, or the clock went back by more than that: a new recording); if so it
        becomes the last. One that arrives out of order, older than the last planned one by
        less than a period, is dropped and counted (``out_of_order``)."""
        last, period = self._last_planned_s, self.config.planning_period_s
        if last is not None and -period < t_s - last < 0.0:
            self.out_of_order["depth"] += 1
            return False
        if last is not None and 0.0 <= t_s - last < period - 1e-3:
            return False
        self._last_planned_s = t_s
        return True

    def _newer(self, odometry: dds.Odometry) -> bool:
        """Whether ``odometry`` may replace the one held: not older than it by less than
        ``odometry_timeout_s`` (out of order: counted; older by more is a new recording)."""
        if self.odometry is None:
            return True
        back = dds.stamp_s(self.odometry.header.stamp) - dds.stamp_s(odometry.header.stamp)
        if 0.0 < back < self.config.odometry_timeout_s:
            self.out_of_order["odometry"] += 1
            return False
        return True

    def take_inputs(self) -> int:
        """Take the goal and odometry that arrived; returns how many messages."""
        goals, odometry = self._goal.take(N=16), self._odom.take()
        for goal in goals:
            self.set_goal(goal)
        if odometry and self.config.odometry_source == "px4":
            self.set_px4_odometry(odometry[-1], dds.to_time(time.time()))
        elif odometry and self._newer(odometry[-1]):
            self.odometry = odometry[-1]
        return len(goals) + len(odometry)

    def set_px4_odometry(self, message: dds.VehicleOdometry, stamp: dds.Time) -> None:
        """PX4's odometry as the node's (:func:`pilot.ros2.px4.odometry_from_px4`); one in
        a frame the node cannot use is counted and the last good one kept."""
        from pilot.ros2.px4 import odometry_from_px4

        try:
            self.odometry = odometry_from_px4(message, stamp, self.config.map_frame,
                                              self.config.base_frame)
        except PilotError as err:
            self.counts[str(err)] += 1

    def heartbeat(self) -> None:
        """PX4's offboard heartbeat, every ``HEARTBEAT_PERIOD_S``, once a pose is known
        (before it, PX4 has no setpoint to hold and must not enter offboard)."""
        from pilot.ros2.px4 import offboard_mode

        now = time.monotonic()
        if self.odometry is not None and now - self._last_beat >= HEARTBEAT_PERIOD_S:
            self._writers["offboard_mode"].write(offboard_mode(round(time.time() * 1e6)))
            self._last_beat = now

    def spin_once(self, timeout_s: float = 1.0) -> bool:
        """Wait up to ``timeout_s`` for a depth frame and answer it; False if none came."""
        deadline = time.monotonic() + timeout_s
        while True:
            images = self._depth.take()
            if images:
                break
            left = deadline - time.monotonic()
            if left <= 0:
                return False
            self.take_inputs()
            self.heartbeat()
            # woken by the frame's arrival (no polling), or in time for the next heartbeat
            self._waitset.wait(round(min(left, HEARTBEAT_PERIOD_S) * 1e9))
        arrived = time.perf_counter()
        self.take_inputs()
        if not self.due(dds.stamp_s(images[-1].header.stamp)):
            self.skipped += 1
            return True
        _, setpoint, path, points = self.plan(images[-1])
        if path is not None:
            self._writers["trajectory"].write(path)
            self._writers["control_points"].write(points)
        if setpoint is not None:  # none before the first odometry
            self._writers["setpoint"].write(setpoint)
        self.record_latency(time.perf_counter() - arrived)
        return True

    def record_latency(self, seconds: float) -> str | None:
        """Keep a frame's latency (its arrival to its last write); each time another
        ``LATENCY_WINDOW`` frames have been answered, the summary line of those (logged, and
        returned for ``pilot ros2`` to print), else None."""
        self.latency_s.append(seconds)
        if len(self.latency_s) % LATENCY_WINDOW:
            return None
        window = np.array(self.latency_s[-LATENCY_WINDOW:]) * 1e3
        line = (f"latency over the last {LATENCY_WINDOW} frames: median "
                f"{np.median(window):.2f} ms, p95 {np.percentile(window, 95):.2f} ms, max "
                f"{window.max():.2f} ms; {len(self.latency_s)} frames, holds "
                f"{dict(self.counts) or 'none'}, {self.skipped} skipped")
        LOG.info(line)
        self.summary = line
        return line


def _ned_yaw(yaw_enu: float) -> float:
    """PX4's yaw (from north, clockwise; rad in [−π, π]) of our heading (from x, ccw)."""
    return float(math.remainder(math.pi / 2 - yaw_enu, 2 * math.pi))


def _ned(v: np.ndarray) -> np.ndarray:
    """Our map frame (x forward taken as east, y as north, z up) to PX4's NED."""
    return np.array([v[1], v[0], -v[2]], float)
