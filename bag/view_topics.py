"""Topics derived for viewers: what Foxglove's panels can show directly.

The stereo pairs travel as one ``lagr_msgs/msg/StereoPair`` each; Foxglove's
Image panel wants ``sensor_msgs/msg/Image``, so each pair's two images become
``<ns>/view/camera/<pair>/left|right``. The robot's odometry becomes a
growing ``nav_msgs/msg/Path`` on ``<ns>/view/trajectory`` (a point every
10 cm, published at most twice a second). ``lagr view`` adds these live;
``lagr bag add-view`` adds them to a recording, so the shipped layout
(``deploy/foxglove/lagr.json``) shows the same panels on both.
"""

from __future__ import annotations

import math
from collections.abc import Iterator

from lagr.wire import messages
from lagr.wire.keys import Keys

PAIRS = ("left", "right")
TRAJECTORY_STEP_M = 0.1
TRAJECTORY_PERIOD_S = 0.5
IMAGE = "sensor_msgs/msg/Image"
PATH = "nav_msgs/msg/Path"


class ViewDeriver:
    """Feed it every message; it returns the derived ones (key, type, CDR payload)."""

    def __init__(self, keys: Keys) -> None:
        self.keys = keys
        self.stereo_keys = {keys.stereo(pair): pair for pair in PAIRS}
        self.odom_key = keys.odom()
        self.trajectory: list = []
        self._last_point: tuple[float, float] | None = None
        self._last_publish = -math.inf
        self.malformed = 0

    def derived_keys(self) -> list[str]:
        return [self.keys.view(f"camera/{p}/{side}") for p in PAIRS for side in ("left", "right")] + \
            [self.keys.view("trajectory")]

    def feed(self, key: str, typename: str, payload: bytes) -> Iterator[tuple[str, str, bytes]]:
        try:
            if key in self.stereo_keys and typename == "lagr_msgs/msg/StereoPair":
                pair = self.stereo_keys[key]
                msg = messages.decode(payload, typename)
                yield self.keys.view(f"camera/{pair}/left"), IMAGE, messages.encode(msg.left)
                yield self.keys.view(f"camera/{pair}/right"), IMAGE, messages.encode(msg.right)
            elif key == self.odom_key and typename == "nav_msgs/msg/Odometry":
                yield from self._odometry(messages.decode(payload, typename))
        except messages.DecodeError:
            self.malformed += 1

    def _odometry(self, odom) -> Iterator[tuple[str, str, bytes]]:
        x, y = odom.pose.pose.position.x, odom.pose.pose.position.y
        t = messages.seconds(odom.header.stamp)
        if t + 1.0 < self._last_publish:  # the clock went back (a replay restarted): start a new trajectory
            self.trajectory, self._last_point, self._last_publish = [], None, -math.inf
        if self._last_point is None or math.hypot(x - self._last_point[0], y - self._last_point[1]) >= \
                TRAJECTORY_STEP_M:
            pose = messages.default("geometry_msgs/msg/PoseStamped", header=messages.header(t, "map"))
            pose.pose.position.x, pose.pose.position.y, pose.pose.orientation.w = x, y, 1.0
            self.trajectory.append(pose)
            self._last_point = (x, y)
        if t - self._last_publish >= TRAJECTORY_PERIOD_S:
            self._last_publish = t
            path = messages.default(PATH, header=messages.header(t, "map"), poses=list(self.trajectory))
            yield self.keys.view("trajectory"), PATH, messages.encode(path)
