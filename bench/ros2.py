"""``lagr ros2``'s CPU beside the robot: the bridge under the robot's traffic, against ``lagr view``.

A publisher in this process sends what the hosts send (both stereo pairs at 4 Hz with the simulator's
320×240 images, odometry and IMU at 50 Hz, votes and commands at 10 Hz, the map at 1 Hz), a plain Zenoh
subscriber on ``0/**`` stands for a ROS 2 tool receiving all of it, and the bridge's CPU time over a window
is its share of a core. The peer is ``lagr view`` (the Foxglove bridge, which also forwards every sample)
on the same traffic, measured in the same run; windows alternate between the two.
"""

from __future__ import annotations

import statistics
import threading
import time

import numpy as np

from bench.figures import Figure
from deploy.processes import Child, cpu_seconds, python_module, router_process
from lagr.hosting.session import open_client
from lagr.wire import images, messages
from lagr.wire.keys import PAIRS, Keys

KEYS = Keys()
IMAGE_SIZE = (240, 320)  # the simulator's cameras


def _traffic(session, stop: threading.Event) -> None:
    rng = np.random.default_rng(0)
    frame = rng.integers(0, 255, (*IMAGE_SIZE, 3), dtype=np.uint8)
    odom = messages.default("nav_msgs/msg/Odometry", child_frame_id="base_link")
    imu = messages.default("sensor_msgs/msg/Imu")
    twist = messages.default("geometry_msgs/msg/TwistStamped")
    votes = messages.default("lagr_msgs/msg/Votes", angles=np.linspace(-1, 1, 21, dtype=np.float32),
                             total=np.ones(21, np.float32), vetoed=np.zeros(21, bool), chosen=10)
    grid = messages.default("nav_msgs/msg/OccupancyGrid", data=np.zeros(400 * 400, np.int8))
    grid.info.width = grid.info.height = 400

    def put(key: str, msg, t: float, frame_id: str = "map") -> None:
        if hasattr(msg, "header"):
            msg.header = messages.header(t, frame_id)
        session.put(key, messages.encode(msg), encoding=messages.encoding_for(msg.__msgtype__))

    tick = 0
    start = time.monotonic()
    while not stop.is_set():
        t = time.time()
        put(KEYS.odom(), odom, t)
        put(KEYS.imu(), imu, t, "base_link")
        if tick % 5 == 0:
            put(KEYS.votes(), votes, t, "base_link")
            put(KEYS.cmd(), twist, t, "base_link")
        if tick % 50 == 0:
            put(KEYS.map(), grid, t)
        if tick % 25 == 0:  # both pairs, each at 4 Hz
            for pair in PAIRS:
                pair_msg = images.stereo_pair_msg(t, pair, frame, frame, 300.0, 0.3)
                session.put(KEYS.stereo(pair), messages.encode(pair_msg),
                            encoding=messages.encoding_for("lagr_msgs/msg/StereoPair"))
        tick += 1
        time.sleep(max(0.0, start + tick * 0.02 - time.monotonic()))


def _share(child: Child, window_s: float) -> float:
    cpu0, t0 = cpu_seconds(child.proc.pid), time.monotonic()
    time.sleep(window_s)
    return (cpu_seconds(child.proc.pid) - cpu0) / (time.monotonic() - t0)


def run(quick: bool = False) -> list[Figure]:
    window_s, rounds = (5.0, 2) if quick else (15.0, 3)
    bridge_shares, view_shares = [], []
    received = [0]
    with router_process() as endpoint:
        session = open_client(endpoint)
        ros_side = session.declare_subscriber("0/**", lambda _: received.__setitem__(0, received[0] + 1))
        stop = threading.Event()
        traffic = threading.Thread(target=_traffic, args=(session, stop), daemon=True)
        bridge = Child(python_module("ros2_bridge", "--connect", endpoint), name="ros2")
        view = Child(python_module("bag.view", "--connect", endpoint, "--port", "0"), name="view")
        try:
            bridge.wait_for_line("started", 60)
            view.wait_for_line("started", 60)
            traffic.start()
            time.sleep(2.0)  # both past their first samples (codecs prepared)
            for _ in range(rounds):
                bridge_shares.append(_share(bridge, window_s))
                view_shares.append(_share(view, window_s))
        finally:
            stop.set()
            traffic.join(5)
            ros_side.undeclare()
            session.close()
            bridge.stop()
            view.stop()

    def spread(values: list[float]) -> str:
        return f"{min(values):.3f}-{max(values):.3f} over {len(values)} windows of {window_s:g} s"

    return [Figure("ros2.cpu_share_4hz_images", statistics.median(bridge_shares), "cores", peer="lagr view",
                   peer_value=statistics.median(view_shares),
                   note=f"bridge {spread(bridge_shares)}; lagr view {spread(view_shares)}; "
                        f"{received[0]} ROS 2 samples received")]
