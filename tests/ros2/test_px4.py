"""PX4's messages and frames: the IDL structs field for field against px4_msgs' ``.msg``
definitions (PX4 v1.16, the release pinned in docs/ros2.md), the NED/FRD ↔ ENU/FLU
conversions on hand-computed cases, and the offboard heartbeat over DDS."""

from __future__ import annotations

import math
import os
import time
import typing

os.environ["CYCLONEDDS_URI"] = (  # all traffic on loopback, before any participant exists
    "<CycloneDDS><Domain><General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces>"
    "<AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto"
    "</ParticipantIndex><Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery></Domain>"
    "</CycloneDDS>")

import numpy as np
import pytest

from pilot.errors import PilotError
from pilot.ros2 import dds
from pilot.ros2.node import HEARTBEAT_PERIOD_S, NodeConfig, PilotNode
from pilot.ros2.px4 import odometry_from_px4, offboard_mode

# px4_msgs release/1.16 (github.com/PX4/px4_msgs), the field lines of each .msg (constants
# and comments left out)
MSG = {
    "TrajectorySetpoint": """uint64 timestamp
float32[3] position
float32[3] velocity
float32[3] acceleration
float32[3] jerk
float32 yaw
float32 yawspeed""",
    "OffboardControlMode": """uint64 timestamp
bool position
bool velocity
bool acceleration
bool attitude
bool body_rate
bool thrust_and_torque
bool direct_actuator""",
    "VehicleOdometry": """uint64 timestamp
uint64 timestamp_sample
uint8 pose_frame
float32[3] position
float32[4] q
uint8 velocity_frame
float32[3] velocity
float32[3] angular_velocity
float32[3] position_variance
float32[3] orientation_variance
float32[3] velocity_variance
uint8 reset_counter
int8 quality""",
}


def _idl_type(hint) -> str:
    """The .msg spelling of an IDL field type (``array[float32, 3]`` → ``float32[3]``)."""
    from cyclonedds.idl.types import array

    if hint is bool:
        return "bool"
    (meta,) = hint.__metadata__
    if isinstance(meta, array):
        return f"{_idl_type(meta.subtype)}[{meta.length}]"
    return meta


@pytest.mark.parametrize("name", sorted(MSG))
def test_the_structs_are_px4_msgs_field_for_field(name):
    cls = getattr(dds, name)
    assert cls.__idl_typename__ == f"px4_msgs::msg::dds_::{name}_"
    hints = typing.get_type_hints(cls, include_extras=True)
    ours = [f"{_idl_type(hints[f])} {f}" for f in cls.__dataclass_fields__]
    assert ours == MSG[name].splitlines()


def _px4(position=(1.0, 2.0, -3.0), q=(1.0, 0.0, 0.0, 0.0), velocity=(0.0, 0.0, 0.0),
         velocity_frame=1, pose_frame=1, angular=(0.0, 0.0, 0.0)):
    return dds.VehicleOdometry(pose_frame=pose_frame, position=list(position), q=list(q),
                               velocity_frame=velocity_frame, velocity=list(velocity),
                               angular_velocity=list(angular))


def _pose(odom):
    p, o = odom.pose.pose.position, odom.pose.pose.orientation
    return np.array([p.x, p.y, p.z]), np.array([o.x, o.y, o.z, o.w])


def test_ned_positions_and_headings_become_enu():
    stamp = dds.to_time(2.0)
    # NED (north 1, east 2, down −3) is ENU (east 2, north 1, up 3)
    odom = odometry_from_px4(_px4(), stamp, "map", "base_link")
    p, q = _pose(odom)
    assert p.tolist() == pytest.approx([2.0, 1.0, 3.0])
    # PX4 heading north (identity) is ENU yaw +90° (facing y): q = (0, 0, sin 45°, cos 45°)
    assert np.abs(q) == pytest.approx([0.0, 0.0, math.sqrt(0.5), math.sqrt(0.5)])
    assert (odom.header.frame_id, odom.child_frame_id) == ("map", "base_link")
    assert dds.stamp_s(odom.header.stamp) == 2.0
    # PX4 heading east (yaw +90° about down) is ENU yaw 0: the identity
    east = (math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4))
    _, q = _pose(odometry_from_px4(_px4(q=east), stamp, "map", "base_link"))
    assert abs(q[3]) == pytest.approx(1.0) and np.abs(q[:3]) == pytest.approx([0, 0, 0], abs=1e-9)


def test_velocities_in_each_px4_frame_become_the_body_flu_twist():
    stamp = dds.to_time(0.0)
    east = (math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4))  # facing east
    # 1 m/s north while facing east: to the body's left (FLU +y); climbing 0.5 m/s: up
    odom = odometry_from_px4(_px4(q=east, velocity=(1.0, 0.0, -0.5)), stamp, "map", "b")
    v = odom.twist.twist.linear
    assert [v.x, v.y, v.z] == pytest.approx([0.0, 1.0, 0.5], abs=1e-9)
    # body FRD (1 forward, 2 right, 3 down) is FLU (1, −2, −3), whatever the heading
    odom = odometry_from_px4(_px4(q=east, velocity=(1.0, 2.0, 3.0), velocity_frame=3,
                                  angular=(0.1, 0.2, 0.3)), stamp, "map", "b")
    v, w = odom.twist.twist.linear, odom.twist.twist.angular
    assert [v.x, v.y, v.z] == pytest.approx([1.0, -2.0, -3.0])
    assert [w.x, w.y, w.z] == pytest.approx([0.1, -0.2, -0.3])


def test_unknown_frames_and_invalid_poses_are_refused():
    stamp = dds.to_time(0.0)
    with pytest.raises(PilotError, match="pose frame 0"):
        odometry_from_px4(_px4(pose_frame=0), stamp, "map", "b")
    with pytest.raises(PilotError, match="velocity frame 0"):
        odometry_from_px4(_px4(velocity_frame=0), stamp, "map", "b")
    with pytest.raises(PilotError, match="without a valid pose"):
        odometry_from_px4(_px4(q=(float("nan"), 0, 0, 0)), stamp, "map", "b")
    # an FRD world (no compass) is flown as if NED
    frd = odometry_from_px4(_px4(pose_frame=2), stamp, "map", "b")
    assert _pose(frd)[0].tolist() == pytest.approx([2.0, 1.0, 3.0])


def test_a_node_on_px4_odometry_plans_and_counts_what_it_cannot_use():
    node = PilotNode(NodeConfig(odometry_source="px4"))
    node.set_goal(dds.PoseStamped(pose=dds.Pose(dds.Point(20.0, 0.0, 1.5))))
    node.set_px4_odometry(_px4(position=(0.0, 0.0, -1.5)), dds.to_time(1.0))
    depth = np.full((64, 112), 3.0, "<f4")
    image = dds.Image(dds.Header(dds.to_time(1.0), "camera_depth_optical_frame"), 64, 112,
                      "32FC1", 0, 112 * 4, depth.tobytes())
    assert node.plan(image)[2] is not None
    node.set_px4_odometry(_px4(pose_frame=0), dds.to_time(1.05))
    assert node.counts["PX4 odometry in pose frame 0 (expected NED 1 or FRD 2)"] == 1
    assert node.plan(image)[2] is not None  # the last good odometry is kept


def test_the_heartbeat_flows_over_dds_once_a_pose_is_known():
    from cyclonedds.core import Policy, Qos
    from cyclonedds.domain import DomainParticipant
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic

    assert offboard_mode(5).position and offboard_mode(5).velocity and \
        offboard_mode(5).acceleration and not offboard_mode(5).attitude
    participant = DomainParticipant(41)
    node = PilotNode(NodeConfig(domain_id=41))
    node.attach(participant)
    reader = DataReader(participant, Topic(participant, "rt/fmu/in/offboard_control_mode",
                                           dds.OffboardControlMode),
                        qos=Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(100)))
    assert node.spin_once(timeout_s=0.3) is False  # no frame, and no pose: no heartbeat
    assert reader.take(N=100) == []
    node.odometry = dds.Odometry(dds.Header(dds.to_time(0.0), "map"), "base_link")
    started = time.monotonic()
    node.spin_once(timeout_s=1.0)
    beats = reader.take(N=100)
    elapsed = time.monotonic() - started
    assert len(beats) >= int(elapsed / HEARTBEAT_PERIOD_S) - 1 >= 5  # ≥ 10 Hz, PX4 needs 2
    assert all(b.position and b.velocity and b.acceleration for b in beats)


@pytest.mark.parametrize("distro,gid_bytes", [("humble", 24), ("jazzy", 16)])
def test_the_node_announces_itself_on_ros_discovery_info(distro, gid_bytes):
    """As rmw_cyclonedds does (rmw_dds_common's ParticipantEntitiesInfo, transient local):
    a late reader gets the participant's Gid and node /pilot with every endpoint's Gid."""
    from cyclonedds.core import Policy, Qos
    from cyclonedds.domain import DomainParticipant
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic

    participant = DomainParticipant(42)
    node = PilotNode(NodeConfig(domain_id=42, ros_distro=distro))
    node.attach(participant)
    _, _, info_type = dds.discovery_types(distro)
    late = DataReader(participant, Topic(participant, "ros_discovery_info", info_type),
                      qos=Qos(Policy.Reliability.Reliable(max_blocking_time=0),
                              Policy.Durability.TransientLocal, Policy.History.KeepLast(1)))
    deadline = time.monotonic() + 5
    got = []
    while not got and time.monotonic() < deadline:
        got = late.take()
        time.sleep(0.01)
    (info,) = got
    assert bytes(info.gid.data) == participant.guid.bytes + bytes(gid_bytes - 16)
    (entry,) = info.node_entities_info_seq
    assert (entry.node_namespace, entry.node_name) == ("/", "pilot")
    readers = {bytes(g.data)[:16] for g in entry.reader_gid_seq}
    writers = {bytes(g.data)[:16] for g in entry.writer_gid_seq}
    assert readers == {r.guid.bytes for r in (node._depth, node._odom, node._goal)}
    assert writers == {w.guid.bytes for w in node._writers.values()} and len(writers) == 4


def _px4_odometry(state) -> dds.VehicleOdometry:
    """PX4's odometry of a simulated state (NED world, FRD body), written out here."""
    from pilot.ros2.messages import quaternion_xyzw
    from pilot.ros2.px4 import FRD_TO_FLU, NED_TO_ENU

    x, y, z, w = quaternion_xyzw(NED_TO_ENU @ state.rotation_wb @ FRD_TO_FLU)
    return _px4(position=NED_TO_ENU @ state.position_w, q=(w, x, y, z),
                velocity=NED_TO_ENU @ state.velocity_w, velocity_frame=1)


def _fly_through_px4(node, seconds: float, send, arena, seed: int):
    """Our simulator as PX4: each 0.1 s it gives the node its VehicleOdometry and a depth
    frame (``send``: over DDS or in process) and flies the TrajectorySetpoint it gets back
    (NED → our frame) for 0.1 s. Returns the positions float[N, 3] and the outcome."""
    from pilot.sensors import DepthCamera
    from pilot.vehicles import Reference, make_vehicle

    vehicle, camera = make_vehicle("quadrotor"), DepthCamera.for_platform("quadrotor")
    state = vehicle.reset(arena.start, math.atan2(*(arena.goal - arena.start)[1::-1]))
    rng, positions, t = np.random.default_rng(seed), [], 0.0
    for _ in range(round(seconds * 10)):
        depth = camera.render(arena, state.position_w, state.rotation_wb, rng)
        image = dds.Image(dds.Header(dds.to_time(t), "camera_depth_optical_frame"), 64, 112,
                          "32FC1", 0, 112 * 4, depth.astype("<f4").tobytes())
        setpoint = send(_px4_odometry(state), dds.to_time(t), image)
        p_ned, v_ned, a_ned = (np.asarray(x, float) for x in (
            setpoint.position, setpoint.velocity, setpoint.acceleration))
        t_enu = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
        yaw = math.pi / 2 - setpoint.yaw
        ref = Reference(t_enu @ p_ned, t_enu @ v_ned, t_enu @ a_ned,
                        t_enu @ p_ned + t_enu @ v_ned, yaw)
        for _ in range(20):
            state = vehicle.step(ref)
            positions.append(state.position_w.copy())
        t += 0.1
        if float(arena.sdf(state.position_w)[0]) < vehicle.radius_m:
            return np.array(positions), "collision"
        if np.linalg.norm(state.position_w - arena.goal) <= 0.5:
            return np.array(positions), "success"
    return np.array(positions), "timeout"


@pytest.mark.slow
def test_a_px4_closed_loop_over_dds_flies_as_the_in_process_one():
    """The simulator plays PX4's side over DDS (VehicleOdometry out, TrajectorySetpoint in)
    in a Dense trial; the same loop with the node called in process flies the same way."""
    from cyclonedds.core import Policy, Qos
    from cyclonedds.domain import DomainParticipant
    from cyclonedds.pub import DataWriter
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic
    from cyclonedds.util import duration

    from pilot.world import make_arena

    arena, seed = make_arena("quadrotor", "dense", 1000), 1000
    goal = dds.PoseStamped(dds.Header(frame_id="map"), dds.Pose(dds.Point(*arena.goal)))

    local = PilotNode(NodeConfig(odometry_source="px4"))
    local.set_goal(goal)

    def in_process(odometry, stamp, image):
        local.set_px4_odometry(odometry, stamp)
        return local.plan(image)[1]

    expected, outcome = _fly_through_px4(local, 12.0, in_process, arena, seed)

    node = PilotNode(NodeConfig(odometry_source="px4", domain_id=43))
    node.attach(DomainParticipant(43))
    bench = DomainParticipant(43)
    reliable = Qos(Policy.Reliability.Reliable(max_blocking_time=duration(seconds=1)),
                   Policy.History.KeepLast(8))
    px4_out = Qos(Policy.Reliability.BestEffort, Policy.Durability.TransientLocal,
                  Policy.History.KeepLast(1))
    odom_w = DataWriter(bench, Topic(bench, "rt/fmu/out/vehicle_odometry",
                                     dds.VehicleOdometry), qos=px4_out)
    image_w = DataWriter(bench, Topic(bench, "rt/camera/depth/image_rect_raw", dds.Image),
                         qos=reliable)
    goal_w = DataWriter(bench, Topic(bench, "rt/goal_pose", dds.PoseStamped), qos=reliable)
    setpoints = DataReader(bench, Topic(bench, "rt/fmu/in/trajectory_setpoint",
                                        dds.TrajectorySetpoint),
                           qos=Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(8)))
    deadline = time.monotonic() + 30
    while not (image_w.get_matched_subscriptions() and odom_w.get_matched_subscriptions()
               and setpoints.get_matched_publications()):
        assert time.monotonic() < deadline
        time.sleep(0.05)
    goal_w.write(goal)

    def over_dds(odometry, stamp, image):
        odom_w.write(odometry)
        time.sleep(0.005)  # the odometry lands before the frame, as the bag replay does
        image_w.write(image)
        assert node.spin_once(timeout_s=5.0)
        deadline = time.monotonic() + 5
        while not (got := setpoints.take()):
            assert time.monotonic() < deadline, "no setpoint came back"
            time.sleep(0.001)
        return got[-1]

    flown, dds_outcome = _fly_through_px4(node, 12.0, over_dds, arena, seed)
    assert dds_outcome == outcome == "success"
    # the node stamps PX4's odometry on arrival, so only the odometry's age may differ
    assert np.abs(flown - expected).max() < 1e-3


def test_on_jazzy_each_standard_endpoint_carries_its_type_hash():
    """rmw_cyclonedds (Jazzy) puts ``typehash=RIHS01_…;`` in each endpoint's USER_DATA;
    the hashes are rosbags' Jazzy ones (an independent computation of REP 2011's)."""
    from cyclonedds.core import Policy
    from cyclonedds.domain import DomainParticipant
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    participant = DomainParticipant(44)
    node = PilotNode(NodeConfig(domain_id=44, ros_distro="jazzy"))
    node.attach(participant)
    for entity, name in ((node._depth, "sensor_msgs/msg/Image"),
                         (node._odom, "nav_msgs/msg/Odometry"),
                         (node._goal, "geometry_msgs/msg/PoseStamped"),
                         (node._writers["trajectory"], "nav_msgs/msg/Path")):
        user_data = entity.get_qos()[Policy.Userdata].data
        assert user_data == f"typehash={store.hash_rihs01(name)};".encode()
    assert Policy.Userdata not in node._writers["setpoint"].get_qos()  # PX4's: unknown here
    humble = PilotNode(NodeConfig(domain_id=44))
    humble.attach(DomainParticipant(44))
    assert Policy.Userdata not in humble._goal.get_qos()
