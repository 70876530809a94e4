"""pilot ros2: the node's messages are ROS 2's on the wire, a recorded flight replayed over
DDS on loopback gives the simulator's plans, and bad inputs are counted holds."""

import math
import os

os.environ["CYCLONEDDS_URI"] = (  # all traffic on loopback, before any participant exists
    "<CycloneDDS><Domain><General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces>"
    "<AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto"
    "</ParticipantIndex><Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery></Domain>"
    "</CycloneDDS>")

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pilot.cli import main
from pilot.errors import ConfigError
from pilot.eval.montecarlo import EvaluateConfig, evaluate
from pilot.planners import make
from pilot.planners.base import Observation
from pilot.ros2 import dds
from pilot.ros2 import messages as M
from pilot.ros2.node import NodeConfig, PilotNode, depth_metres, rotation_from_xyzw
from pilot.ros2.replay import bag_inputs, replay

DOMAIN = 37  # away from a developer's ROS 2 default of 0


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    out = tmp_path_factory.mktemp("ros2") / "rec"
    evaluate(EvaluateConfig(planner="pilot", arena="dense", trials=1, seed=1000, out=str(out),
                            progress=False, record=True))
    return out / "bags" / "1000.mcap"


def _expected(bag, limits: bool, platform: str = "quadrotor"):
    """The student's plans on the bag's inputs, decoded here with rosbags and scipy (not the
    node's code): control points float[N, 3] per frame, in map (a 2-D plan at the
    vehicle's altitude)."""
    from mcap.reader import make_reader

    from pilot.models import shipped_files

    store, goal, odom, plans = M.typestore(), None, None, []
    planner = make("pilot", limits=limits,
                   checkpoint=str(shipped_files("pilot", platform)["onnx"]))
    node_for_context = PilotNode(NodeConfig(limits=limits, platform=platform))
    with open(bag, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages(log_time_order=True):
            m = store.deserialize_cdr(message.data, schema.name)
            if channel.topic == "/goal_pose":
                goal = np.array([m.pose.position.x, m.pose.position.y, m.pose.position.z])
                node_for_context.set_goal(dds.PoseStamped(pose=dds.Pose(dds.Point(*goal))))
                planner.reset(node_for_context.planner.context)
            elif channel.topic == "/odom":
                odom = m
            elif channel.topic == "/camera/depth/image_rect_raw":
                q = odom.pose.pose.orientation
                # the node's own conversion (held to scipy's by a test below): the guard's
                # repairs are OSQP solves, where 1e-16 apart can end a few iterations apart
                r_wb = rotation_from_xyzw([q.x, q.y, q.z, q.w])
                p = np.array([odom.pose.pose.position.x, odom.pose.pose.position.y,
                              odom.pose.pose.position.z])
                v = odom.twist.twist.linear
                depth = np.frombuffer(m.data.tobytes(), "<f4").reshape(m.height, m.width)
                depth = np.where(np.isnan(depth), 0.0, depth)  # REP 118's invalid: the sim's 0
                t = m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec
                o = Observation(t, depth[None], np.array([v.x, v.y, v.z]), np.zeros(3),
                                r_wb.T @ (goal - p), p, r_wb)
                points = planner.plan(o).trajectory.control_points
                points = points.reshape(-1, points.shape[-1])
                if points.shape[1] == 2:
                    points = np.column_stack([points, np.full(len(points), p[2])])
                plans.append(points)
    return plans


def _points(path: dds.Path) -> np.ndarray:
    return np.array([[s.pose.position.x, s.pose.position.y, s.pose.position.z]
                     for s in path.poses])


@pytest.mark.parametrize("limits", [True, False])
def test_a_replayed_flight_over_loopback_gives_the_simulators_plans(bag, limits):
    result = replay(bag, NodeConfig(domain_id=DOMAIN, limits=limits))
    expected = _expected(bag, limits)
    assert result.frames == result.plans == len(expected) > 50 and result.holds == {}
    assert len(result.outputs) == len(expected)
    for got, want in zip(result.outputs, expected, strict=True):
        np.testing.assert_allclose(_points(got), want, atol=1e-6)


def test_a_fixed_wing_flight_replays_to_the_simulators_plans(tmp_path):
    out = tmp_path / "fw"
    evaluate(EvaluateConfig(planner="pilot", platform="fixedwing", arena="sparse", trials=1,
                            seed=1000, out=str(out), progress=False, record=True))
    bag = out / "bags" / "1000.mcap"
    result = replay(bag, NodeConfig(domain_id=DOMAIN, platform="fixedwing"))
    expected = _expected(bag, False, "fixedwing")  # the node's default: no projection
    assert result.frames == result.plans == len(result.outputs) == len(expected) > 50
    for got, want in zip(result.outputs, expected, strict=True):
        np.testing.assert_allclose(_points(got), want, atol=1e-6)


def test_without_limits_the_node_publishes_the_runtime_step_in_the_map_frame(bag):
    from pilot.deploy import Runtime
    from pilot.models import shipped_files

    node = PilotNode(NodeConfig(limits=False))
    runtime = Runtime(shipped_files("pilot")["onnx"])
    for role, message in bag_inputs(bag)[:40]:
        if role == "goal":
            node.set_goal(message)
            runtime.reset()
        elif role == "odometry":
            node.odometry = message
        else:
            o = node.observation(message)
            out = runtime.step(o.depth_m[-1], o.velocity_h, o.goal_h)
            _, _, _, points = node.plan(message)
            want = (out @ o.rotation_wh.T + o.position_w).reshape(-1, 3)
            np.testing.assert_allclose(_decode_path(points), want, atol=1e-9)


def _decode_path(path) -> np.ndarray:
    return _points(dds.Path.deserialize(path.serialize()))


def _rosbags(name: str, **fields):
    return M.typestore().types[name](**fields)


def test_the_dds_structs_serialize_as_the_standard_definitions():
    """Byte for byte the CDR of rosbags' ROS 2 Humble messages (what rmw_cyclonedds puts on
    the wire for the same definitions)."""
    t = 12.25
    image = dds.Image(dds.Header(dds.to_time(t), M.OPTICAL), 2, 3, "32FC1", 0, 12,
                      bytes(range(24)))
    theirs = M.image(t, np.frombuffer(bytes(range(24)), "<f4").reshape(2, 3))
    assert image.serialize() == M.serialize(theirs)
    rotation = Rotation.from_euler("xyz", [0.1, -0.2, 0.7]).as_matrix()
    q = M.quaternion_xyzw(rotation)
    odom = dds.Odometry(dds.Header(dds.to_time(t), M.MAP), M.BASE, dds.PoseWithCovariance(
        dds.Pose(dds.Point(1.0, 2.0, 3.0), dds.Quaternion(*q))), dds.TwistWithCovariance(
        dds.Twist(dds.Vector3(0.5, -0.1, 0.2))))
    assert odom.serialize() == M.serialize(M.odometry(t, [1, 2, 3], rotation, [0.5, -0.1, 0.2]))
    positions = np.array([[0.0, 1.0, 2.0], [3.0, 4.0, 5.5]])
    assert dds.SerializedPath(dds.to_time(t), M.MAP, positions).serialize() == \
        M.serialize(M.path(t, positions))
    goal = dds.PoseStamped(dds.Header(dds.to_time(t), M.MAP), dds.Pose(dds.Point(20, 0, 1.5)))
    assert goal.serialize() == M.serialize(M.pose_stamped(t, [20, 0, 1.5]))


def test_the_setpoint_is_px4s_trajectory_setpoint():
    from rosbags.typesys import get_types_from_msg

    msg = ("uint64 timestamp\nfloat32[3] position\nfloat32[3] velocity\n"
           "float32[3] acceleration\nfloat32[3] jerk\nfloat32 yaw\nfloat32 yawspeed\n")
    store = M.typestore()
    name = "px4_msgs/msg/TrajectorySetpoint"
    if name not in store.types:
        store.register(get_types_from_msg(msg, name))
    ours = dds.TrajectorySetpoint(timestamp=123, position=[1, 2, 3], velocity=[4, 5, 6],
                                  yaw=0.5, yawspeed=float("nan"))
    f32 = np.array
    theirs = store.types[name](timestamp=123, position=f32([1, 2, 3], np.float32),
                               velocity=f32([4, 5, 6], np.float32),
                               acceleration=np.zeros(3, np.float32),
                               jerk=np.zeros(3, np.float32), yaw=0.5, yawspeed=float("nan"))
    assert ours.serialize() == bytes(store.serialize_cdr(theirs, name))


def _image(t=1.0, encoding="32FC1", shape=(64, 112), value=3.0):
    dtype = {"32FC1": "<f4", "16UC1": "<u2"}[encoding]
    data = np.full(shape, value, dtype=dtype)
    return dds.Image(dds.Header(dds.to_time(t), M.OPTICAL), shape[0], shape[1], encoding, 0,
                     shape[1] * data.itemsize, data.tobytes())


def _odom(t=1.0, p=(0.0, 0.0, 1.5), q=(0.0, 0.0, 0.0, 1.0)):
    return dds.Odometry(dds.Header(dds.to_time(t), M.MAP), M.BASE,
                        dds.PoseWithCovariance(dds.Pose(dds.Point(*p), dds.Quaternion(*q))))


def test_inputs_that_cannot_be_planned_from_are_counted_holds():
    node = PilotNode(NodeConfig())
    why, setpoint, path, _ = node.plan(_image())
    assert why == "no goal yet" and path is None
    node.set_goal(dds.PoseStamped(pose=dds.Pose(dds.Point(20.0, 0.0, 1.5))))
    node.odometry = _odom(t=0.5, p=(1.0, 2.0, 1.5))
    why, setpoint, path, _ = node.plan(_image(t=1.0))
    assert why.startswith("no odometry within 0.2 s") and path is None
    assert list(setpoint.position) == pytest.approx([2.0, 1.0, -1.5])  # NED: hold here
    assert list(setpoint.velocity) == [0.0, 0.0, 0.0]
    node.odometry = _odom(t=1.0)
    assert node.plan(_image(encoding="32FC1"))[2] is not None
    assert node.plan(_image(t=1.05, encoding="16UC1", value=3000))[2] is not None
    bad = _image(t=1.1)
    bad.encoding = "rgb8"
    assert node.plan(bad)[0].startswith("depth encoding 'rgb8'")
    node.odometry = _odom(t=1.1, p=(float("nan"), 0.0, 1.5))
    assert node.plan(_image(t=1.1))[0] == "non-finite odometry"
    assert sum(node.counts.values()) == 4


def test_a_16uc1_realsense_frame_is_millimetres_resampled_to_the_model():
    frame = np.arange(480 * 848, dtype=np.uint16).reshape(480, 848) % 7000
    image = dds.Image(dds.Header(), 480, 848, "16UC1", 0, 848 * 2, frame.tobytes())
    depth = depth_metres(image, (64, 112), 0.001)
    rows = ((np.arange(64) + 0.5) * 480 / 64).astype(int)
    cols = ((np.arange(112) + 0.5) * 848 / 112).astype(int)
    np.testing.assert_allclose(depth, frame[np.ix_(rows, cols)] * 0.001, rtol=1e-6)
    assert depth.dtype == np.float32


def test_the_config_is_checked(tmp_path):
    with pytest.raises(ConfigError, match="camera_rotation_xyzw"):
        NodeConfig(camera_rotation_xyzw=(0.0, 0.0, 0.0, 1.0))
    with pytest.raises(ConfigError, match="unknown topic role 'lidar'"):
        NodeConfig(topics={"lidar": "/scan"})
    path = tmp_path / "ros2.yaml"
    with pytest.raises(ConfigError, match="unknown ros2 sensor_reliability 'fast'"):
        NodeConfig(sensor_reliability="fast")
    for bad, message in (({"sensor_depth": 0}, "sensor_depth=0 is outside its domain"),
                         ({"domain_id": 233}, "domain_id=233 is outside its domain 0 ≤ x"),
                         ({"planning_period_s": float("nan")}, "planning_period_s=nan is"),
                         ({"setpoint_lookahead_s": -0.1}, "setpoint_lookahead_s=-0.1 is"),
                         ({"sensor_depth": "1"}, "sensor_depth must be an integer"),
                         ({"depth_scale_16uc1": "0.001"}, "depth_scale_16uc1 must be a number")):
        with pytest.raises(ConfigError, match=message):
            NodeConfig(**bad)
    path.write_text("odometry_timout_s: 0.5\n")
    with pytest.raises(ConfigError, match="odometry_timout_s"):
        NodeConfig.load(path)
    assert NodeConfig.load("configs/ros2.yaml") == NodeConfig()


def test_replaying_what_is_no_bag_is_one_line(capsys, tmp_path):
    (tmp_path / "x.mcap").write_bytes(b"not an mcap file")
    assert main(["ros2", "--replay", str(tmp_path / "x.mcap")]) == 2
    err = capsys.readouterr().err
    assert "not a readable MCAP flight" in err and err.count("\n") == 1
    assert main(["ros2", "--replay", str(tmp_path / "missing.mcap")]) == 2
    assert "no such bag" in capsys.readouterr().err


@pytest.mark.parametrize("frame, encoding, shape, itemsize", [
    ("camera_depth_optical_frame", "16UC1", (480, 848), 2), ("c", "32FC1", (64, 112), 4),
    ("", "16UC1", (3, 5), 2)])
def test_the_fast_image_reader_equals_cyclonedds_generic_one(frame, encoding, shape, itemsize):
    from cyclonedds.idl import IdlStruct

    rng = np.random.default_rng(1)
    data = rng.integers(0, 256, shape[0] * shape[1] * itemsize, dtype=np.uint8).tobytes()
    image = dds.Image(dds.Header(dds.Time(-3, 999_999_999), frame), shape[0], shape[1],
                      encoding, 0, shape[1] * itemsize, data)
    raw = image.serialize()
    fast, generic = dds.Image.deserialize(raw), IdlStruct.deserialize.__func__(dds.Image, raw)
    assert fast.data == bytes(generic.data) == data
    assert (fast.header, fast.height, fast.width, fast.encoding, fast.is_bigendian,
            fast.step) == (generic.header, generic.height, generic.width, generic.encoding,
                           generic.is_bigendian, generic.step)


@pytest.mark.slow
def test_the_node_answers_a_ros2_publisher_and_stops_on_ctrl_c(bag):
    """``pilot ros2`` in its own process: a participant here publishes a flight's goal,
    odometry and depth; the node's control points come back; SIGINT ends it with 130."""
    import signal
    import subprocess
    import sys
    import time

    from cyclonedds.core import Policy, Qos
    from cyclonedds.domain import DomainParticipant
    from cyclonedds.pub import DataWriter
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic
    from cyclonedds.util import duration

    node = subprocess.Popen([sys.executable, "-m", "pilot.cli", "ros2", "--domain-id", "39"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ))
    try:
        bench = DomainParticipant(39)
        qos = Qos(Policy.Reliability.Reliable(max_blocking_time=duration(seconds=1)),
                  Policy.History.KeepAll)
        kinds = {"/goal_pose": dds.PoseStamped, "/odom": dds.Odometry,
                 "/camera/depth/image_rect_raw": dds.Image}
        writers = {t: DataWriter(bench, Topic(bench, dds.topic_name(t), k), qos=qos)
                   for t, k in kinds.items()}
        reader = DataReader(bench, Topic(bench, "rt/pilot/control_points", dds.Path), qos=qos)
        deadline = time.monotonic() + 60
        while not (all(w.get_matched_subscriptions() for w in writers.values())
                   and reader.get_matched_publications()):
            assert time.monotonic() < deadline and node.poll() is None, node.stderr.read()
            time.sleep(0.05)
        topic = {"goal": "/goal_pose", "odometry": "/odom",
                 "depth": "/camera/depth/image_rect_raw"}
        got = []
        for role, message in bag_inputs(bag)[:9]:  # the goal, then 4 (odometry, frame) pairs
            writers[topic[role]].write(message)
            time.sleep(0.3)
            got += reader.take(N=8)
        deadline = time.monotonic() + 10
        while len(got) < 4 and time.monotonic() < deadline:
            got += reader.take(N=8)
            time.sleep(0.05)
        assert len(got) == 4 and all(len(p.poses) == 18 for p in got)
    finally:
        node.send_signal(signal.SIGINT)
        _, err = node.communicate(timeout=30)
    assert node.returncode == 130, err
    assert err.strip().count("\n") == 0 and "interrupted" in err


def test_a_30_fps_camera_is_planned_on_at_10_hz():
    node = PilotNode(NodeConfig())
    stamps = np.arange(0, 1.0, 1 / 30)
    planned = [t for t in stamps if node.due(float(t))]
    np.testing.assert_allclose(np.diff(planned), 0.1, atol=1 / 30 + 1e-9)
    assert len(planned) == 10
    assert node.due(0.0)  # the clock went back: a new recording, planned at once


def test_the_nodes_quaternion_conversion_is_scipys():
    quaternions = np.random.default_rng(0).normal(size=(50, 4))
    quaternions /= np.linalg.norm(quaternions, axis=1, keepdims=True)
    for q in quaternions:
        np.testing.assert_allclose(rotation_from_xyzw(q), Rotation.from_quat(q).as_matrix(),
                                   atol=1e-12)


@pytest.mark.parametrize("shape", [(0, 0), (64, 0), (0, 112)])
def test_an_empty_image_is_a_counted_hold_and_the_node_plans_on(shape):
    node = PilotNode(NodeConfig())
    node.set_goal(dds.PoseStamped(pose=dds.Pose(dds.Point(20.0, 0.0, 1.5))))
    node.odometry = _odom()
    empty = dds.Image(dds.Header(dds.to_time(1.0), M.OPTICAL), shape[0], shape[1], "32FC1", 0,
                      shape[1] * 4, b"")
    why, setpoint, path, _ = node.plan(empty)
    assert why == f"empty depth image ({shape[0]}×{shape[1]})" and path is None
    assert list(setpoint.position) == pytest.approx([0.0, 0.0, -1.5])
    assert node.counts[why] == 1
    assert node.plan(_image(t=1.1))[2] is not None  # alive


@pytest.mark.parametrize("value", [float("nan"), float("inf"), -float("inf")])
def test_non_finite_32fc1_depth_is_invalid_like_a_16uc1_zero(value):
    """REP 118: NaN (and here ±inf) is an invalid pixel; the model learnt invalid as 0, so
    the frame plans as the same frame in 16UC1 with zeros does, not as open space."""
    node = PilotNode(NodeConfig())
    node.set_goal(dds.PoseStamped(pose=dds.Pose(dds.Point(20.0, 0.0, 1.5))))
    node.odometry = _odom()
    assert not depth_metres(_image(value=value), (64, 112), 0.001).any()
    plan_32 = node.plan(_image(value=value))[0]
    node.set_goal(dds.PoseStamped(pose=dds.Pose(dds.Point(20.0, 0.0, 1.6))))  # a fresh start
    node.set_goal(dds.PoseStamped(pose=dds.Pose(dds.Point(20.0, 0.0, 1.5))))
    plan_16 = node.plan(_image(encoding="16UC1", value=0))[0]
    np.testing.assert_allclose(plan_32.trajectory.control_points,
                               plan_16.trajectory.control_points, atol=1e-6)


def test_no_setpoint_before_the_first_odometry_then_a_hold_at_its_pose():
    node = PilotNode(NodeConfig())
    why, setpoint, path, _ = node.plan(_image())
    assert why == "no goal yet" and setpoint is None and path is None
    turned = (0.0, 0.0, math.sin(math.pi / 8), math.cos(math.pi / 8))  # yaw 45° in ENU
    node.odometry = _odom(p=(3.0, 4.0, 1.2), q=turned)
    why, setpoint, _, _ = node.plan(_image())
    assert why == "no goal yet"
    assert list(setpoint.position) == pytest.approx([4.0, 3.0, -1.2])  # NED
    assert setpoint.yaw == pytest.approx(math.pi / 4)  # NED yaw = π/2 − ENU yaw
    assert list(setpoint.velocity) == [0.0, 0.0, 0.0]


def test_ros_domain_id_is_honoured_and_an_explicit_domain_overrides_it(monkeypatch):
    monkeypatch.setenv("ROS_DOMAIN_ID", "80")
    assert NodeConfig().domain_id == 80
    assert NodeConfig(domain_id=3).domain_id == 3
    assert NodeConfig.load("configs/ros2.yaml").domain_id == 80
    monkeypatch.setenv("ROS_DOMAIN_ID", "")
    assert NodeConfig().domain_id == 0
    for bad in ("eighty", "-1", "233"):
        monkeypatch.setenv("ROS_DOMAIN_ID", bad)
        with pytest.raises(ConfigError, match=f"ROS_DOMAIN_ID='{bad}' is not a DDS domain"):
            NodeConfig()
    monkeypatch.delenv("ROS_DOMAIN_ID")
    assert NodeConfig().domain_id == 0


def test_inputs_in_other_frames_are_holds_and_plans_take_the_odometrys_frame():
    node = PilotNode(NodeConfig())
    node.set_goal(dds.PoseStamped(dds.Header(frame_id="map"),
                                  dds.Pose(dds.Point(20.0, 0.0, 1.5))))
    node.odometry = _odom()
    node.odometry.header.frame_id = "odom"
    assert node.plan(_image())[0] == "the odometry's pose is in frame 'odom', not 'map'"
    node.odometry = _odom()
    node.odometry.child_frame_id = "imu_link"
    assert node.plan(_image())[0] == "the odometry's twist is in frame 'imu_link', not " \
                                     "'base_link'"
    node.odometry = _odom()
    wrong_camera = _image()
    wrong_camera.header.frame_id = "camera_color_optical_frame"
    assert node.plan(wrong_camera)[0].startswith("the depth image is in frame 'camera_color")
    # an odometry source without a map: the config says odom, and the plans say so too
    node = PilotNode(NodeConfig(map_frame="odom"))
    node.set_goal(dds.PoseStamped(dds.Header(frame_id="odom"),
                                  dds.Pose(dds.Point(20.0, 0.0, 1.5))))
    node.odometry = _odom()
    node.odometry.header.frame_id = "odom"
    _, _, path, points = node.plan(_image())
    assert path.header.frame_id == points.header.frame_id == "odom"
    node.set_goal(dds.PoseStamped(dds.Header(frame_id="map"),
                                  dds.Pose(dds.Point(20.0, 1.0, 1.5))))
    assert node.plan(_image(t=1.1))[0] == "the goal is in frame 'map', not 'odom'"


def test_the_node_logs_a_latency_summary_every_hundred_frames(caplog):
    import logging

    from pilot.ros2.node import LATENCY_WINDOW

    node = PilotNode(NodeConfig())
    with caplog.at_level(logging.INFO, logger="pilot.ros2"):
        for k in range(2 * LATENCY_WINDOW + 5):
            node.record_latency(0.001 * (1 + k % 10))
    lines = [r.getMessage() for r in caplog.records if "latency" in r.getMessage()]
    assert len(lines) == 2
    assert lines[0].startswith("latency over the last 100 frames: median 5.50 ms, p95 10.00")
    assert node.summary == lines[1] and "205" not in lines[1] and "200 frames" in lines[1]


def test_inputs_out_of_order_are_dropped_and_counted_but_a_new_recording_is_not():
    node = PilotNode(NodeConfig())
    assert node.due(1.0) and not node.due(0.95)  # a frame 50 ms older than the last planned
    assert node.out_of_order["depth"] == 1
    assert node.due(1.1) and node.due(0.3)  # 0.8 s back: a new recording, planned at once
    node.odometry = _odom(t=2.0, p=(1.0, 0.0, 1.5))
    assert not node._newer(_odom(t=1.9))  # 0.1 s older than the one held
    assert node.out_of_order["odometry"] == 1
    assert node._newer(_odom(t=2.05)) and node._newer(_odom(t=0.5))  # newer; a restart
