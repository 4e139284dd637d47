"""A separate process that publishes a known sequence of odometry messages.

``python -m tests.helpers.publisher ENDPOINT KEY COUNT`` waits until a
subscriber matches, sends COUNT ``nav_msgs/Odometry`` with x = index, and exits.
"""

from __future__ import annotations

import sys
import time

import zenoh

from lagr.hosting.session import open_client, wait_for_subscribers
from lagr.wire import messages


def odometry(i: int):
    pose = messages.default("geometry_msgs/msg/PoseWithCovariance")
    pose.pose.position.x = float(i)
    pose.pose.position.y = -0.5 * i
    pose.pose.orientation.w = 1.0
    return messages.default(
        "nav_msgs/msg/Odometry", header=messages.header(100.0 + i * 0.02, "map"), child_frame_id="base_link", pose=pose
    )


def main(endpoint: str, key: str, count: int) -> int:
    session = open_client(endpoint)
    publisher = session.declare_publisher(key, encoding=zenoh.Encoding(messages.encoding_for("nav_msgs/msg/Odometry")))
    if not wait_for_subscribers(publisher, 20):
        print("no subscriber matched", file=sys.stderr)
        return 1
    for i in range(count):
        publisher.put(messages.encode(odometry(i)))
    time.sleep(0.2)  # give the last samples time to leave before the session closes
    publisher.undeclare()
    session.close()
    print("published", count, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2], int(sys.argv[3])))
