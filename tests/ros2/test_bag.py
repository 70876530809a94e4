"""pilot evaluate --record: each trial as a ROS 2 bag (MCAP) that two independent decoders
read with the standard ROS 2 definitions, holding what the vehicle saw and planned."""

from collections import Counter, defaultdict

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from pilot.cli import main
from pilot.errors import MissingDependencyError, require_ros2
from pilot.eval.montecarlo import EvaluateConfig, evaluate
from pilot.ros2 import messages as M
from pilot.world import make_arena


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    out = tmp_path_factory.mktemp("rec")
    plain = evaluate(EvaluateConfig(planner="pilot", arena="dense", trials=1, seed=1000,
                                    out=str(out / "plain"), progress=False))
    rec = evaluate(EvaluateConfig(planner="pilot", arena="dense", trials=1, seed=1000,
                                  out=str(out / "rec"), progress=False, record=True))
    return plain.logs[0], rec.logs[0], out / "rec" / "bags" / "1000.mcap"


def _decoded(path):
    """(topic, message) decoded by mcap-ros2-support from the schema text in the file."""
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        return [(c.topic, m) for _, c, _, m in reader.iter_decoded_messages()]


def _by_topic(path):
    topics = defaultdict(list)
    for topic, message in _decoded(path):
        topics[topic].append(message)
    return topics


def test_recording_does_not_change_the_flight(recorded):
    plain, rec, _ = recorded
    assert plain.outcome == rec.outcome
    np.testing.assert_array_equal(plain.position, rec.position)


def test_the_bag_holds_each_planning_step_on_every_topic(recorded):
    _, log, path = recorded
    counts = Counter(topic for topic, _ in _decoded(path))
    steps = len(log.plan_index)
    assert counts == {**{t: steps for t in M.TOPICS}, "/tf_static": 1, "/pilot/obstacles": 1,
                      "/goal_pose": 1}


def test_odometry_and_depth_decode_to_what_the_vehicle_had(recorded):
    _, log, path = recorded
    topics = _by_topic(path)
    odom = np.array([[o.pose.pose.position.x, o.pose.pose.position.y,
                      o.pose.pose.position.z] for o in topics["/odom"]])
    np.testing.assert_allclose(odom, log.position[log.plan_index], atol=1e-9)
    stamps = [o.header.stamp.sec + 1e-9 * o.header.stamp.nanosec for o in topics["/odom"]]
    np.testing.assert_allclose(stamps, log.t[log.plan_index], atol=1e-6)
    image = topics["/camera/depth/image_rect_raw"][-1]
    depth = np.frombuffer(bytes(image.data), "<f4").reshape(image.height, image.width)
    assert image.encoding == "32FC1" and image.step == 4 * image.width
    valid = depth[np.isfinite(depth)]  # invalid pixels are NaN (REP 118), never 0
    assert depth.shape == (64, 112) and 0.0 < valid.min() and valid.max() <= 7.0
    frames = [np.frombuffer(bytes(i.data), "<f4") for i in topics["/camera/depth/image_rect_raw"]]
    assert any(np.isnan(f).any() for f in frames)  # the stereo dropouts are there


def test_the_plans_start_where_the_vehicle_is(recorded):
    topics = _by_topic(recorded[2])
    for odom, plan, points in zip(topics["/odom"], topics["/pilot/trajectory"],
                                  topics["/pilot/control_points"], strict=True):
        p = odom.pose.pose.position
        first = plan.poses[0].pose.position
        assert np.allclose([first.x, first.y, first.z], [p.x, p.y, p.z], atol=0.05)
        assert len(points.poses) == 3 * 6  # M = 3 segments of degree 5


def test_the_standard_definitions_decode_every_message(recorded):
    """rosbags' own ROS 2 Humble definitions, not the schema text in the file."""
    store = M.typestore()
    with open(recorded[2], "rb") as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages():
            assert schema.encoding == "ros2msg" and channel.message_encoding == "cdr"
            decoded = store.deserialize_cdr(message.data, schema.name)
            assert type(decoded).__msgtype__ == M.TOPICS[channel.topic]


def test_the_obstacle_markers_are_the_arena(recorded):
    markers = _by_topic(recorded[2])["/pilot/obstacles"][0].markers
    arena = make_arena("quadrotor", "dense", 1000)
    assert len(markers) == len(arena.obstacles)
    first, cylinder = markers[0], arena.obstacles[0].to_dict()
    assert first.type == 3 and first.scale.x == pytest.approx(2 * cylinder["radius"])
    assert [first.pose.position.x, first.pose.position.y] == \
        pytest.approx(cylinder["center"][:2])


def test_quaternions_rotate_as_their_matrices():
    rng = np.random.default_rng(0)
    for _ in range(20):
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        r = q * np.sign(np.linalg.det(q))
        x, y, z, w = M.quaternion_xyzw(r)
        back = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                         [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                         [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        np.testing.assert_allclose(back, r, atol=1e-9)
    axis = np.array([0.3, -0.2, 0.9]) / np.linalg.norm([0.3, -0.2, 0.9])
    x, y, z, w = M._z_to(axis)
    v = np.array([x, y, z])
    up = np.array([0, 0, 1.0])
    rotated = up + 2 * np.cross(v, np.cross(v, up) + w * up)  # q · up · q*
    np.testing.assert_allclose(rotated, axis, atol=1e-9)


def test_a_fixed_wing_flight_records_its_plans_at_its_altitude(tmp_path):
    result = evaluate(EvaluateConfig(planner="straight", platform="fixedwing", arena="sparse",
                                     trials=1, out=str(tmp_path / "fw"), progress=False,
                                     record=True))
    topics = _by_topic(tmp_path / "fw" / "bags" / f"{result.logs[0].seed}.mcap")
    z = {round(p.pose.position.z, 6) for plan in topics["/pilot/trajectory"] for p in plan.poses}
    assert z == {round(float(result.logs[0].position[0, 2]), 6)}


def test_without_the_extra_record_is_one_line(monkeypatch, capsys, tmp_path):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "rosbags" else real(name, *a))
    with pytest.raises(MissingDependencyError, match=r"pilot-uav\[ros2\]"):
        require_ros2("--record")
    assert main(["evaluate", "--planner", "straight", "--arena", "sparse", "--trials", "1",
                 "--record", "--out", str(tmp_path / "x")]) == 2
    assert "needs rosbags" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_without_the_extra_pilot_ros2_is_one_line(monkeypatch, capsys):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "cyclonedds" else real(name, *a))
    assert main(["ros2", "--replay", "x.mcap"]) == 2
    err = capsys.readouterr().err
    assert "pilot ros2 needs cyclonedds" in err and "pilot-uav[ros2]" in err


def test_latched_topics_are_offered_transient_local_and_the_rest_volatile(recorded):
    import yaml

    with open(recorded[2], "rb") as f:
        channels = make_reader(f).get_summary().channels.values()
    durability = {c.topic: yaml.safe_load(c.metadata["offered_qos_profiles"])[0]["durability"]
                  for c in channels}
    assert durability == {t: 1 if t in ("/tf_static", "/pilot/obstacles", "/goal_pose") else 2
                          for t in M.TOPICS}  # rosbag2: 1 transient local, 2 volatile


def test_the_camera_info_unprojects_as_the_simulated_camera(recorded):
    from pilot.sensors import DepthCamera

    info = _by_topic(recorded[2])["/camera/depth/camera_info"][0]
    k = DepthCamera(height=64, width=112).intrinsics
    assert (info.height, info.width) == (64, 112) and info.header.frame_id == M.OPTICAL
    np.testing.assert_allclose(np.asarray(info.k).reshape(3, 3),
                               [[k.fx, 0, k.cx], [0, k.fy, k.cy], [0, 0, 1]])
    assert not np.any(info.d)


def test_odometry_carries_the_body_rate_and_paths_stamp_each_pose(recorded):
    _, log, path = recorded
    topics = _by_topic(path)
    from scipy.spatial.transform import Rotation

    odom = topics["/odom"]
    rates = np.array([[o.twist.twist.angular.x, o.twist.twist.angular.y,
                       o.twist.twist.angular.z] for o in odom])
    # the recorded attitudes, from the decoded quaternions: R_{k-1}⁻¹ R_k = exp(ω_k dt)
    q = Rotation.from_quat([[o.pose.pose.orientation.x, o.pose.pose.orientation.y,
                             o.pose.pose.orientation.z, o.pose.pose.orientation.w]
                            for o in odom])
    dt = np.diff(log.t[log.plan_index])
    np.testing.assert_allclose((q[:-1].inv() * q[1:]).as_rotvec() / dt[:, None], rates[1:],
                               atol=1e-6)
    assert np.abs(rates[:, 2]).max() > 0.1  # the vehicle turns
    yaw_rate = np.diff(np.unwrap(log.yaw[log.plan_index])) / dt  # the body z rate, roughly
    assert np.median(np.abs(rates[1:, 2] - yaw_rate)) < 0.05
    plan = topics["/pilot/trajectory"][3]
    t0 = plan.header.stamp.sec + 1e-9 * plan.header.stamp.nanosec
    stamps = [p.header.stamp.sec + 1e-9 * p.header.stamp.nanosec - t0 for p in plan.poses]
    np.testing.assert_allclose(stamps, 0.1 * np.arange(len(stamps)), atol=1e-6)
    points = topics["/pilot/control_points"][3]
    stamps = [p.header.stamp.sec + 1e-9 * p.header.stamp.nanosec - t0 for p in points.poses]
    np.testing.assert_allclose(stamps[:6], 0.5 * np.arange(6) / 5, atol=1e-6)  # segment 0
    assert stamps[6] == pytest.approx(0.5)  # segment 1 starts where segment 0 ends


def test_the_odometry_covariances_are_the_noise_of_the_flights_conditions(tmp_path):
    evaluate(EvaluateConfig(planner="straight", arena="sparse", trials=1, seed=1000,
                            out=str(tmp_path / "noisy"), progress=False, record=True,
                            world_options={"odometry_noise_m": 0.05,
                                           "odometry_noise_mps": 0.1}))
    odom = _by_topic(tmp_path / "noisy" / "bags" / "1000.mcap")["/odom"][0]
    pose, twist = (np.asarray(c).reshape(6, 6) for c in (odom.pose.covariance,
                                                          odom.twist.covariance))
    np.testing.assert_allclose(np.diag(pose)[:3], 0.05 ** 2)
    np.testing.assert_allclose(np.diag(twist)[:3], 0.1 ** 2)
    assert not pose[3:].any() and not twist[3:].any()
