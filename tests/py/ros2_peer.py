"""An independent ROS 2 peer for the recorder's tests: Cyclone DDS (PyPI `cyclonedds`, ROS 2's
default middleware on several distributions, written by other people) publishing what the
Touch driver and a motor node publish, on loopback only (no multicast; discovery by unicast to
127.0.0.1).

    ros2_peer.py DOMAIN SECONDS [--best-effort] [--unmatched]
    ros2_peer.py DOMAIN --play FILE --at EPOCH_NS

With --play, FILE is JSON {"omni": [[t_s, x, y, z, qx, qy, qz, qw], ...], "joint": [[t_s, l1,
l2, l3, a1, a2, a3], ...]} (m, rad), and optionally "button": [[t_s, grey, white], ...]
(`OmniButtonEvent` on /phantom/button): each message is published at EPOCH_NS + t_s on the
system clock, stamped then (a recorded stylus and motor node played back); the JSON line then
says how late after EPOCH_NS the first message went ("late_s", negative when early).

Waits (up to 20 s; not with --unmatched) until both writers have a matched reader, then
publishes for SECONDS
`omni_msgs/msg/OmniState` on /phantom/state at 1 kHz and `sensor_msgs/msg/JointState` on
/ctr/joint_state at 100 Hz, message i carrying i in its fields (see `omni_state` and
`joint_state`, which the Rust test mirrors), waits for every reader to acknowledge, and prints
one JSON line: {"omni": N, "joint": M, "omni_stamps": [first, last], "matched_s": T}.
Exit 3 when no reader matched in time.
"""

import json
import os
import sys
import time
from dataclasses import dataclass

LOOPBACK = (
    "<CycloneDDS><Domain id='any'><General>"
    "<Interfaces><NetworkInterface address='127.0.0.1'/></Interfaces>"
    "<AllowMulticast>false</AllowMulticast></General>"
    "<Discovery><ParticipantIndex>auto</ParticipantIndex>"
    "<Peers><Peer address='127.0.0.1'/></Peers></Discovery>"
    "</Domain></CycloneDDS>"
)
os.environ["CYCLONEDDS_URI"] = LOOPBACK

from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.idl import IdlStruct  # noqa: E402
from cyclonedds.idl.types import float64, int32, sequence, uint32  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32
    nanosec: uint32


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time
    frame_id: str


@dataclass
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: float64
    y: float64
    z: float64


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: float64
    y: float64
    z: float64
    w: float64


@dataclass
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point
    orientation: Quaternion


@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: float64
    y: float64
    z: float64


@dataclass
class OmniState(IdlStruct, typename="omni_msgs::msg::dds_::OmniState_"):
    header: Header
    locked: bool
    close_gripper: bool
    pose: Pose
    current: Vector3
    velocity: Vector3


@dataclass
class OmniButtonEvent(IdlStruct, typename="omni_msgs::msg::dds_::OmniButtonEvent_"):
    grey_button: int32
    white_button: int32


@dataclass
class JointState(IdlStruct, typename="sensor_msgs::msg::dds_::JointState_"):
    header: Header
    name: sequence[str]
    position: sequence[float64]
    velocity: sequence[float64]
    effort: sequence[float64]


def stamp(ns):
    return Time(ns // 1_000_000_000, ns % 1_000_000_000)


def omni_state(i, ns):
    """Stylus state i: a few millimetres of motion, i itself in current.x."""
    return OmniState(
        Header(stamp(ns), "stylus"),
        i % 7 == 0,
        i % 2 == 1,
        Pose(Point(1e-6 * (i % 1000), -2e-6 * (i % 500), 0.05), Quaternion(0.0, 0.0, 0.0, 1.0)),
        Vector3(float(i), 0.25, -0.5),
        Vector3(0.001, 0.002, 0.003),
    )


def joint_state(i, ns):
    """Measured joints i (m, rad), within tube set 1's limits; i itself in a1 (mrad)."""
    return JointState(
        Header(stamp(ns), ""),
        ["l1", "l2", "l3", "a1", "a2", "a3"],
        [0.045, 0.035, 0.025, 0.001 * i, 0.2, 0.3],
        [],
        [],
    )


def play(domain, path, at_ns):
    """Publishes the messages of `path` at their times after `at_ns` (see the module doc)."""
    with open(path) as f:
        script = json.load(f)
    qos = Qos(Policy.Reliability.Reliable(max_blocking_time=1_000_000_000), Policy.History.KeepLast(1000))
    dp = DomainParticipant(domain)
    omni = DataWriter(dp, Topic(dp, "rt/phantom/state", OmniState), qos=qos)
    joints = DataWriter(dp, Topic(dp, "rt/ctr/joint_state", JointState), qos=qos)
    writers = [omni, joints]
    if "button" in script:
        button = DataWriter(dp, Topic(dp, "rt/phantom/button", OmniButtonEvent), qos=qos)
        writers.append(button)
    start = time.monotonic()
    while not all(w.get_matched_subscriptions() for w in writers):
        if time.monotonic() - start > 20:
            print(json.dumps({"error": "no reader matched within 20 s"}), flush=True)
            sys.exit(3)
        time.sleep(0.01)
    events = [(t, 0, row) for t, *row in script["omni"]] + [(t, 1, row) for t, *row in script["joint"]]
    events += [(t, 2, row) for t, *row in script.get("button", [])]
    events.sort(key=lambda e: (e[0], e[1]))
    late = None
    for t, kind, row in events:
        due = at_ns + int(t * 1e9)
        while True:
            now = time.time_ns()
            if now >= due:
                break
            time.sleep(min(0.002, (due - now) / 1e9))
        if late is None:
            late = (now - at_ns) / 1e9 - t
        header = Header(stamp(now), "stylus" if kind == 0 else "")
        if kind == 0:
            x, y, z, qx, qy, qz, qw = row
            omni.write(
                OmniState(
                    header, False, False,
                    Pose(Point(x, y, z), Quaternion(qx, qy, qz, qw)),
                    Vector3(0.0, 0.0, 0.0), Vector3(0.0, 0.0, 0.0),
                )
            )
        elif kind == 1:
            joints.write(JointState(header, ["l1", "l2", "l3", "a1", "a2", "a3"], row, [], []))
        else:
            grey, white = row
            button.write(OmniButtonEvent(int(grey), int(white)))
    for w in writers:
        w.wait_for_acks(10_000_000_000)
    print(
        json.dumps({"omni": len(script["omni"]), "joint": len(script["joint"]), "late_s": late}),
        flush=True,
    )


def main():
    if "--play" in sys.argv:
        args = sys.argv
        play(int(args[1]), args[args.index("--play") + 1], int(args[args.index("--at") + 1]))
        return
    domain, seconds = int(sys.argv[1]), float(sys.argv[2])
    best_effort = "--best-effort" in sys.argv
    unmatched = "--unmatched" in sys.argv
    reliability = (
        Policy.Reliability.BestEffort
        if best_effort
        else Policy.Reliability.Reliable(max_blocking_time=1_000_000_000)
    )
    qos = Qos(reliability, Policy.History.KeepLast(1000))
    dp = DomainParticipant(domain)
    omni = DataWriter(dp, Topic(dp, "rt/phantom/state", OmniState), qos=qos)
    joints = DataWriter(dp, Topic(dp, "rt/ctr/joint_state", JointState), qos=qos)
    start = time.monotonic()
    while not unmatched and not (
        omni.get_matched_subscriptions() and joints.get_matched_subscriptions()
    ):
        if time.monotonic() - start > 20:
            print(json.dumps({"error": "no reader matched within 20 s"}), flush=True)
            sys.exit(3)
        time.sleep(0.01)
    matched_s = time.monotonic() - start
    n_omni = n_joint = 0
    first = last = None
    t0 = time.monotonic()
    while True:
        due = t0 + n_omni * 1e-3
        if n_omni >= seconds * 1000:
            break
        now = time.monotonic()
        if now < due:
            time.sleep(due - now)
        ns = time.time_ns()
        omni.write(omni_state(n_omni, ns))
        first = ns if first is None else first
        last = ns
        if n_omni % 10 == 0:
            joints.write(joint_state(n_joint, ns))
            n_joint += 1
        n_omni += 1
    if not unmatched:
        omni.wait_for_acks(10_000_000_000)
        joints.wait_for_acks(10_000_000_000)
    print(
        json.dumps(
            {
                "omni": n_omni,
                "joint": n_joint,
                "omni_stamps": [first, last],
                "matched_s": matched_s,
            }
        ),
        flush=True,
    )


if __name__ == "__main__":
    main()
