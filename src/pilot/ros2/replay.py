"""``pilot ros2 --replay FILE.mcap``: a recorded flight's goal, odometry and depth fed to the
node over DDS, in the bag's order, each frame answered before the next is sent (so a bench
run is deterministic, whatever the machine's speed).

The bench side is a second DDS participant in this process: it publishes what a RealSense
driver and an odometry source would (:func:`bag_inputs`), and the node answers on its own
topics, where any ROS 2 tool on the domain sees them.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from pilot.errors import ConfigError
from pilot.ros2 import dds
from pilot.ros2.node import NodeConfig, PilotNode

INPUT_ROLES = ("goal", "odometry", "depth")


def _time(t) -> dds.Time:
    return dds.Time(int(t.sec), int(t.nanosec))


def _header(h) -> dds.Header:
    return dds.Header(_time(h.stamp), str(h.frame_id))


def _point(p) -> dds.Point:
    return dds.Point(float(p.x), float(p.y), float(p.z))


def _pose(p) -> dds.Pose:
    o = p.orientation
    return dds.Pose(_point(p.position), dds.Quaternion(float(o.x), float(o.y), float(o.z),
                                                       float(o.w)))


def to_dds(role: str, m: Any) -> Any:
    """A decoded standard message (rosbags) as the node's DDS struct."""
    if role == "depth":
        return dds.Image(_header(m.header), int(m.height), int(m.width), str(m.encoding),
                         int(m.is_bigendian), int(m.step), np.asarray(m.data, np.uint8).tobytes())
    if role == "odometry":
        t = m.twist.twist
        return dds.Odometry(
            _header(m.header), str(m.child_frame_id),
            dds.PoseWithCovariance(_pose(m.pose.pose), [float(c) for c in m.pose.covariance]),
            dds.TwistWithCovariance(
                dds.Twist(dds.Vector3(float(t.linear.x), float(t.linear.y), float(t.linear.z)),
                          dds.Vector3(float(t.angular.x), float(t.angular.y),
                                      float(t.angular.z))),
                [float(c) for c in m.twist.covariance]))
    return dds.PoseStamped(_header(m.header), _pose(m.pose))


def bag_inputs(path: str | Path, topics: dict[str, str] | None = None
               ) -> list[tuple[str, Any]]:
    """(role, DDS message) of a bag's goal, odometry and depth, in log-time order, read on
    ``topics`` (role → topic; default the node's: :data:`pilot.ros2.node.TOPICS`)."""
    from pilot.ros2.node import TOPICS

    by_topic = {(topics or TOPICS)[role]: role for role in INPUT_ROLES}
    from mcap.exceptions import McapError
    from mcap.reader import make_reader

    from pilot.ros2.messages import typestore

    store, out = typestore(), []
    try:
        with open(path, "rb") as f:
            for schema, channel, message in make_reader(f).iter_messages(
                    topics=list(by_topic), log_time_order=True):
                role = by_topic[channel.topic]
                out.append((role, to_dds(role, store.deserialize_cdr(message.data,
                                                                     schema.name))))
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such bag") from None
    except (McapError, OSError, ValueError, KeyError) as err:
        raise ConfigError(f"{path}: not a readable MCAP flight ({type(err).__name__}: "
                          f"{err})") from None
    depth = next(t for t, r in by_topic.items() if r == "depth")
    if not any(role == "depth" for role, _ in out):
        raise ConfigError(f"{path}: holds no depth images on {depth}")
    return out


@dataclass
class ReplayResult:
    frames: int
    plans: int
    holds: dict[str, int]
    latency_ms_median: float
    outputs: list[dds.Path] = field(default_factory=list)
    latency_s: list[float] = field(default_factory=list)  # per frame, arrival → published


def replay(path: str | Path, config: NodeConfig, timeout_s: float = 5.0) -> ReplayResult:
    """Drive a node with a bag over DDS (see the module docstring); the node's control-point
    paths come back as ``outputs``."""
    from cyclonedds.core import Policy, Qos
    from cyclonedds.domain import DomainParticipant
    from cyclonedds.pub import DataWriter
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic
    from cyclonedds.util import duration

    inputs = bag_inputs(path, config.topics)
    node = PilotNode(config)
    participant = DomainParticipant(config.domain_id)
    node.attach(participant)
    bench = DomainParticipant(config.domain_id)
    t = config.topics
    kinds = {"depth": dds.Image, "odometry": dds.Odometry, "goal": dds.PoseStamped}
    reliable = Qos(Policy.Reliability.Reliable(max_blocking_time=duration(seconds=1)),
                   Policy.History.KeepAll)
    writers = {role: DataWriter(bench, Topic(bench, dds.topic_name(t[role]), kind),
                                qos=reliable) for role, kind in kinds.items()}
    results = DataReader(bench, Topic(bench, dds.topic_name(t["control_points"]), dds.Path),
                         qos=reliable)
    _wait_matched(writers.values(), results, timeout_s)
    outputs, frames = [], 0
    for role, message in inputs:
        writers[role].write(message)
        if role != "depth":  # odometry and goal land before the frame that follows them
            deadline = time.monotonic() + timeout_s
            while not node.take_inputs():
                if time.monotonic() > deadline:
                    raise ConfigError(f"{path}: the node received no {role} within "
                                      f"{timeout_s:g} s")
                time.sleep(0.0002)
            continue
        frames += 1
        if not node.spin_once(timeout_s):
            raise ConfigError(f"{path}: frame {frames} did not reach the node within "
                              f"{timeout_s:g} s (DDS discovery?)")
        outputs += results.take(N=64)
    deadline = time.monotonic() + timeout_s
    while len(outputs) < frames - sum(node.counts.values()) and time.monotonic() < deadline:
        outputs += results.take(N=64)
        time.sleep(0.005)
    latency = float(np.median(node.latency_s)) * 1e3 if node.latency_s else float("nan")
    return ReplayResult(frames, frames - sum(node.counts.values()), dict(node.counts),
                        latency, outputs, list(node.latency_s))


def _wait_matched(writers, reader, timeout_s: float) -> None:
    """Until every writer sees a reader (the node's) and ``reader`` a writer (the node's)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if all(w.get_matched_subscriptions() for w in writers) and \
                reader.get_matched_publications():
            return
        time.sleep(0.01)
    raise ConfigError(f"DDS discovery did not match the bench and the node within "
                      f"{timeout_s:g} s")
