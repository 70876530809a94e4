"""What the ROS 2 node adds to the student's step: a recorded flight replayed over DDS on
loopback (``pilot ros2 --replay``), each frame timed from the image's arrival at the node
(the sample taken from its reader) to the publication of its trajectory, control points and
setpoint.

Reported, per setting (``limits`` off: the node's own machinery; on: plus the dynamic-limits
projection the planner applies, as in simulation): the median and p95 of the frame's
latency, and the median latency less the median ``Runtime.step`` on the same frames, timed
alone in the same run (the target: ≤ 1 ms). Outside that window, the
cost of decoding a depth image in cyclonedds-python when it is taken from the reader, for
the model's 64×112 ``32FC1`` and a full D435i 848×480 ``16UC1`` frame.

And the way a user meets it (``across_processes``): ``pilot ros2`` started as its own
process, this one publishing the flight's goal, odometry and frames to it over loopback DDS
and timing each frame from its write to its trajectory's arrival here, the frames at 10 Hz
and back to back, idle and beside one busy process (a Python spin loop).

    python benchmarks/bench_ros2.py [--out benchmarks/results/bench_ros2.json]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("CYCLONEDDS_URI", (
    "<CycloneDDS><Domain><General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces>"
    "<AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto"
    "</ParticipantIndex><Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery></Domain>"
    "</CycloneDDS>"))

import numpy as np

from common import machine, write_result
from pilot.eval.montecarlo import EvaluateConfig, evaluate
from pilot.ros2 import dds
from pilot.ros2.node import NodeConfig, PilotNode
from pilot.ros2.replay import bag_inputs, replay


def runtime_steps_ms(bag: Path) -> np.ndarray:
    """``Runtime.step`` alone on the bag's frames (the node's observations), ms each."""
    from pilot.deploy import Runtime
    from pilot.models import shipped_files

    node, runtime, times = PilotNode(NodeConfig()), Runtime(shipped_files("pilot")["onnx"]), []
    for role, message in bag_inputs(bag):
        if role == "goal":
            node.set_goal(message)
        elif role == "odometry":
            node.odometry = message
        else:
            o = node.observation(message)
            t = time.perf_counter()
            runtime.step(o.depth_m[-1], o.velocity_h, o.goal_h)
            times.append(time.perf_counter() - t)
    return np.asarray(times) * 1e3


def timed_replay(bag: Path, limits: bool, runtime_ms: np.ndarray) -> dict:
    result = replay(bag, NodeConfig(domain_id=38, limits=limits))
    latency = np.asarray(result.latency_s) * 1e3
    return {"frames": result.frames, "plans": result.plans, "holds": result.holds,
            "latency_ms_median": float(np.median(latency)),
            "latency_ms_p95": float(np.percentile(latency, 95)),
            "added_to_runtime_step_ms_median": float(np.median(latency) -
                                                     np.median(runtime_ms))}


def decode_ms(height: int, width: int, encoding: str, itemsize: int, repeats: int = 20) -> float:
    image = dds.Image(dds.Header(), height, width, encoding, 0, width * itemsize,
                      bytes(height * width * itemsize))
    raw = image.serialize()
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        dds.Image.deserialize(raw)
        times.append(time.perf_counter() - t)
    return float(np.median(times) * 1e3)


def across_processes(bag: Path, period_s: float, busy: bool, domain: int = 37) -> dict:
    """Each frame's latency (ms) from its write here to its trajectory's arrival here, the
    node in its own process; frames every ``period_s`` (0: back to back, each sent once the
    last one's trajectory came back), beside a spinning process when ``busy``."""
    from cyclonedds.core import Policy, Qos
    from cyclonedds.domain import DomainParticipant
    from cyclonedds.pub import DataWriter
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic
    from cyclonedds.util import duration

    spinner = subprocess.Popen([sys.executable, "-c", "while True: pass"]) if busy else None
    node = subprocess.Popen([sys.executable, "-m", "pilot.cli", "ros2", "--domain-id",
                             str(domain)], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            env=dict(os.environ))
    try:
        bench = DomainParticipant(domain)
        qos = Qos(Policy.Reliability.Reliable(max_blocking_time=duration(seconds=1)),
                  Policy.History.KeepAll)
        kinds = {"goal": ("/goal_pose", dds.PoseStamped), "odometry": ("/odom", dds.Odometry),
                 "depth": ("/camera/depth/image_rect_raw", dds.Image)}
        writers = {role: DataWriter(bench, Topic(bench, dds.topic_name(name), kind), qos=qos)
                   for role, (name, kind) in kinds.items()}
        reader = DataReader(bench, Topic(bench, "rt/pilot/trajectory", dds.Path), qos=qos)
        deadline = time.monotonic() + 120
        while not (all(w.get_matched_subscriptions() for w in writers.values())
                   and reader.get_matched_publications()):
            if time.monotonic() > deadline or node.poll() is not None:
                raise RuntimeError(f"the node did not come up: {node.stderr.read()}")
            time.sleep(0.05)
        latencies, next_s = [], time.perf_counter()
        for role, message in bag_inputs(bag):
            if role != "depth":
                writers[role].write(message)
                continue
            time.sleep(max(0.0, next_s - time.perf_counter()))
            sent = time.perf_counter()
            writers["depth"].write(message)
            while not reader.take():
                if time.perf_counter() - sent > 5:
                    raise RuntimeError("a frame got no trajectory within 5 s")
            latencies.append(time.perf_counter() - sent)
            next_s = sent + period_s
    finally:
        node.terminate()
        node.wait(timeout=30)
        if spinner is not None:
            spinner.kill()
    ms = np.asarray(latencies) * 1e3
    return {"frames": len(ms), "latency_ms_median": float(np.median(ms)),
            "latency_ms_p95": float(np.percentile(ms, 95)),
            "latency_ms_first": float(ms[0]), "latency_ms_max": float(ms.max())}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="benchmarks/results/bench_ros2.json")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        evaluate(EvaluateConfig(planner="pilot", arena="dense", trials=1, seed=1000,
                                out=f"{tmp}/rec", progress=False, record=True))
        bag = Path(tmp) / "rec" / "bags" / "1000.mcap"
        runtime_steps_ms(bag), replay(bag, NodeConfig(domain_id=38))  # warm-up, discarded
        runtime_ms = runtime_steps_ms(bag)
        runs = {f"limits_{'on' if limits else 'off'}": timed_replay(bag, limits, runtime_ms)
                for limits in (False, True)}
        across = {f"{'10 Hz' if period else 'back to back'}, {'busy' if busy else 'idle'}":
                  across_processes(bag, period, busy)
                  for busy in (False, True) for period in (0.1, 0.0)}
    write_result({"benchmark": "bench_ros2", "machine": machine(), "flight": "pilot, "
                  "quadrotor dense seed 1000, recorded by pilot evaluate --record",
                  "runtime_step_ms_median": float(np.median(runtime_ms)), "runs": runs,
                  "across_processes": across,
                  "image_decode_ms_median": {
                      "64x112 32FC1 (the model's)": decode_ms(64, 112, "32FC1", 4),
                      "480x848 16UC1 (a full D435i frame)": decode_ms(480, 848, "16UC1", 2,
                                                                      repeats=5)}},
                 args.out)


if __name__ == "__main__":
    main()
