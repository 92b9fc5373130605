#!/usr/bin/env python3
"""Write a small ROS 2 MCAP file with mcap-ros2-support, to prove the reader harness.

Usage: write_sample_mcap.py OUT.mcap

Topics (message counts are fixed, the Rust test checks them):
  /chatter  std_msgs/msg/String          5
  /em/tip   ctr_msgs/msg/EmSample        7   (custom type with constants, nested Pose/Header)
  /omni     omni_msgs/msg/OmniState      4   (custom type, bools, Vector3)
  /image    sensor_msgs/msg/CompressedImage  2   (uint8[] payload)
plus one metadata record and one attachment.
"""

import sys

from mcap_ros2.writer import Writer
from types import SimpleNamespace as M

SEP = "=" * 80 + "\n"

TIME = "int32 sec\nuint32 nanosec\n"
HEADER = "builtin_interfaces/Time stamp\nstring frame_id\n"
POINT = "float64 x\nfloat64 y\nfloat64 z\n"
QUAT = "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n"
POSE = "Point position\nQuaternion orientation\n"


def deps(*parts):
    return "".join(f"{SEP}MSG: {name}\n{text}" for name, text in parts)


STRING_DEF = "string data\n"

EM_SAMPLE_DEF = (
    "# One EM-tracker sensor sample.\n"
    "uint8 STATUS_OK=0\n"
    "uint8 STATUS_OUT_OF_VOLUME=1\n"
    "uint8 STATUS_MISSING=2\n"
    "uint8 STATUS_DISTURBED=3\n"
    "\n"
    "std_msgs/Header header\n"
    "string sensor\n"
    "geometry_msgs/Pose pose\n"
    "float64 rms_error\n"
    "uint8 status\n"
    + deps(
        ("std_msgs/Header", HEADER),
        ("builtin_interfaces/Time", TIME),
        ("geometry_msgs/Pose", POSE),
        ("geometry_msgs/Point", POINT),
        ("geometry_msgs/Quaternion", QUAT),
    )
)

OMNI_STATE_DEF = (
    "std_msgs/Header header\n"
    "bool locked\n"
    "bool close_gripper\n"
    "geometry_msgs/Pose pose\n"
    "geometry_msgs/Vector3 current\n"
    "geometry_msgs/Vector3 velocity\n"
    + deps(
        ("std_msgs/Header", HEADER),
        ("builtin_interfaces/Time", TIME),
        ("geometry_msgs/Pose", POSE),
        ("geometry_msgs/Point", POINT),
        ("geometry_msgs/Quaternion", QUAT),
        ("geometry_msgs/Vector3", POINT),
    )
)

COMPRESSED_IMAGE_DEF = (
    "std_msgs/Header header\n"
    "string format\n"
    "uint8[] data\n"
    + deps(("std_msgs/Header", HEADER), ("builtin_interfaces/Time", TIME))
)


def header(t_ns, frame):
    return M(stamp=M(sec=t_ns // 10**9, nanosec=t_ns % 10**9), frame_id=frame)


def pose(i):
    return M(
        position=M(x=0.001 * i, y=-0.002 * i, z=0.1),
        orientation=M(x=0.0, y=0.0, z=0.0, w=1.0),
    )


def main(out):
    t0 = 1_700_000_000_000_000_000
    with open(out, "wb") as f:
        w = Writer(f)
        string = w.register_msgdef("std_msgs/msg/String", STRING_DEF)
        em = w.register_msgdef("ctr_msgs/msg/EmSample", EM_SAMPLE_DEF)
        omni = w.register_msgdef("omni_msgs/msg/OmniState", OMNI_STATE_DEF)
        image = w.register_msgdef("sensor_msgs/msg/CompressedImage", COMPRESSED_IMAGE_DEF)
        for i in range(5):
            w.write_message("/chatter", string, {"data": f"hello {i}"}, log_time=t0 + i * 10**8)
        for i in range(7):
            t = t0 + i * 25_000_000
            w.write_message(
                "/em/tip",
                em,
                M(
                    header=header(t, "em"),
                    sensor="tip",
                    pose=pose(i),
                    rms_error=1e-4 * i,
                    status=0 if i % 3 else 3,
                ),
                log_time=t,
            )
        for i in range(4):
            t = t0 + i * 10**6
            w.write_message(
                "/omni",
                omni,
                M(
                    header=header(t, "omni"),
                    locked=bool(i % 2),
                    close_gripper=False,
                    pose=pose(i),
                    current=M(x=0.1, y=0.2, z=0.3),
                    velocity=M(x=0.0, y=0.0, z=-0.01 * i),
                ),
                log_time=t,
            )
        for i in range(2):
            t = t0 + i * 5 * 10**8
            w.write_message(
                "/image",
                image,
                M(header=header(t, "cam_yz"), format="jpeg", data=bytes(range(200)) * (i + 1)),
                log_time=t,
            )
        w.add_metadata("session", {"operator": "test", "robot": "ctr-3tube"})
        w.add_attachment(t0, t0, "calibration.json", "application/json", b'{"k": 1}')
        w.finish()


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    main(sys.argv[1])
