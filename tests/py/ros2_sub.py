"""An independent ROS 2 subscriber for the recorder's tests: Cyclone DDS (PyPI `cyclonedds`)
taking what a motor node takes, on loopback only (no multicast; discovery by unicast to
127.0.0.1).

    ros2_sub.py DOMAIN COUNT SECONDS

Subscribes (reliable, keep all) to `sensor_msgs/msg/JointState` on /ctr/joint_command, prints
"ready", then "matched" once a publisher matched, then collects until COUNT messages arrived,
SECONDS passed or none came for 2 s, and prints one JSON
line: {"messages": [{"stamp": ns, "source_ns": ns, "name": [...], "position": [...]}, ...]}.
"""

import json
import os
import sys
import time

sys.path.insert(0, os.path.dirname(__file__))
from ros2_peer import LOOPBACK, JointState  # noqa: E402  (sets CYCLONEDDS_URI)

assert os.environ["CYCLONEDDS_URI"] == LOOPBACK

from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402


def main():
    domain, count, seconds = int(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3])
    qos = Qos(Policy.Reliability.Reliable(max_blocking_time=1_000_000_000), Policy.History.KeepAll)
    dp = DomainParticipant(domain)
    reader = DataReader(dp, Topic(dp, "rt/ctr/joint_command", JointState), qos=qos)
    print("ready", flush=True)
    end = time.monotonic() + seconds
    while not reader.get_matched_publications():
        if time.monotonic() > end:
            print(json.dumps({"error": "no publisher matched"}), flush=True)
            sys.exit(3)
        time.sleep(0.01)
    print("matched", flush=True)
    out = []
    last = time.monotonic()
    # Until COUNT, SECONDS, or 2 s without a message once some came.
    while len(out) < count and time.monotonic() < end and not (out and time.monotonic() - last > 2):
        for s in reader.take(N=1000):
            last = time.monotonic()
            info = s.sample_info
            if not info.valid_data:
                # The writer went away (its instance disposed), not a message.
                continue
            out.append(
                {
                    "stamp": s.header.stamp.sec * 1_000_000_000 + s.header.stamp.nanosec,
                    "source_ns": info.source_timestamp,
                    "name": list(s.name),
                    "position": list(s.position),
                }
            )
        time.sleep(0.002)
    print(json.dumps({"messages": out}), flush=True)


if __name__ == "__main__":
    main()
