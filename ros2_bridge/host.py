"""``lagr ros2``: join the robot's Zenoh network and be a ROS 2 node there, by rmw_zenoh's rules.

The node is ``lagr`` in namespace ``/<ns>`` on ROS domain ``--ros-domain-id`` (default ``$ROS_DOMAIN_ID`` or
0). It publishes the topics of :mod:`ros2_bridge.topics`, forwarding the hosts' samples as the CDR they
already are, and takes ``goal_pose`` (and with ``--teleop``, ``cmd_vel``) from ROS 2 after checking them. It
runs beside the robot: no host waits for it, and it is never part of lock-step.
"""

from __future__ import annotations

import argparse
import os
import threading
from collections.abc import Sequence
from typing import Any

import zenoh

from lagr.hosting.argtypes import bounded, positive
from lagr.hosting.host import Host, HostError
from lagr.timing.clock import RateLoop
from lagr.vehicle.vehicle_profile import add_vehicle_argument
from lagr.wire import messages, status
from lagr.wire.keys import PAIRS
from ros2_bridge import image_span, inputs, markers, topics, transforms
from ros2_bridge.node import Endpoint, Ros2Node, Ros2Publisher
from ros2_bridge.wire import Qos

NODE_NAME = "lagr"
TELEOP_RATE_HZ = 10.0  # the planner's command rate: the low-level watchdog sees what it sees from the planner
DEFAULT_MAP_SIZE_M = 200.0  # the planning host's default --map-size


class Ros2Bridge(Host):
    """The robot as a ROS 2 node."""

    name = "ros2"
    prog = "lagr ros2"
    description = "the robot as a ROS 2 node on rmw_zenoh's wire (rviz2, ros2 topic, ros2 bag, Nav2 tools)"

    @classmethod
    def add_arguments(cls, parser: argparse.ArgumentParser) -> None:
        parser.add_argument("--ros-domain-id", type=bounded(0, 232, integer=True),
                            default=os.environ.get("ROS_DOMAIN_ID") or "0", metavar="N",
                            help="ROS domain (default: $ROS_DOMAIN_ID or 0)")
        parser.add_argument("--teleop", action="store_true",
                            help="drive from ROS 2's cmd_vel (geometry_msgs/Twist), through the low-level host's "
                                 "limits and watchdog; run it with no planning host, whose commands it would fight")
        parser.add_argument("--teleop-hold", type=positive, default=0.5, metavar="S",
                            help="keep sending the last cmd_vel this long (default 0.5 s; a keyboard teleop sends "
                                 "one per key press, the low-level watchdog stops the robot 0.12 s after the last)")
        parser.add_argument("--map-size", type=positive, default=DEFAULT_MAP_SIZE_M, metavar="M",
                            help="the planning host's --map-size: a goal_pose outside ±M/2 is refused (default 200)")
        add_vehicle_argument(parser)  # its speed and yaw-rate limits clamp cmd_vel

    def __init__(self, args: argparse.Namespace) -> None:
        super().__init__(args)
        if args.lockstep_participant:
            raise HostError("--lockstep: the bridge runs beside the robot and never holds the simulator's clock")
        if self.keys.ns.split("/")[0].isdigit():  # ROS 2's keys begin with the domain number
            raise HostError(f"namespace {self.keys.ns!r} begins with a number, as ROS 2's keys do; choose another")
        self.vehicle = args.vehicle
        self.node: Ros2Node | None = None
        self.publishers: dict[str, Ros2Publisher] = {}
        self._refusals_logged: set[str] = set()
        self._teleop_lock = threading.Lock()
        self._teleop: tuple[float, inputs.Teleop] | None = None  # (time received, twist)
        self._ids = {"feedback": 0, "hazards": 0}
        self.vote_arrows = markers.VoteArrows()

    # --- set-up ----------------------------------------------------------------------------------------------

    def setup(self) -> None:
        self.node = Ros2Node(self.session, self.args.ros_domain_id, "/" + self.keys.ns, NODE_NAME)
        for topic in (*topics.FORWARDED, *topics.DERIVED):
            self.publishers[topic.ros_name] = self.node.publisher(self._endpoint(topic))
        for topic in topics.FORWARDED:
            self._forward(topic.key(self.keys), topic.typename, self.publishers[topic.ros_name])
        self.subscribe(self.keys.odom(), "nav_msgs/msg/Odometry", self._on_odom)
        for pair in PAIRS:
            self._declared.append(self.session.declare_subscriber(
                self.keys.stereo(pair), lambda sample, pair=pair: self._on_stereo(pair, sample)))
        self.subscribe(self.keys.status_all(), status.ARRAY, self._on_status)
        self.subscribe(self.keys.votes(), "lagr_msgs/msg/Votes", self._on_votes)
        self.subscribe(self.keys.feedback(), "lagr_msgs/msg/FeedbackPoint", self._on_feedback)
        self.subscribe(self.keys.hazard(), "lagr_msgs/msg/Hazard", self._on_hazard)
        self.goal_out = self.publisher(topics.GOAL.key(self.keys), topics.GOAL.typename)
        self.node.subscription(self._endpoint(topics.GOAL), self._ros_input(topics.GOAL.typename, self._on_goal))
        if self.args.teleop:
            self.cmd_out = self.publisher(topics.TELEOP.key(self.keys), "geometry_msgs/msg/TwistStamped")
            self.node.subscription(self._endpoint(topics.TELEOP),
                                   self._ros_input(topics.TELEOP.typename, self._on_cmd_vel))
        self.log.info("ROS 2 node /%s/%s on domain %d (%d topics out, goal_pose%s in)", self.keys.ns, NODE_NAME,
                      self.args.ros_domain_id, len(self.publishers), ", cmd_vel" if self.args.teleop else "")

    def _endpoint(self, topic: topics.Topic) -> Endpoint:
        return Endpoint(self.node.topic(topic.ros_name), topic.typename, Qos(reliable=topic.reliable))

    def _forward(self, key: str, typename: str, publisher: Ros2Publisher) -> None:
        encoding = messages.encoding_for(typename)

        def on_sample(sample: zenoh.Sample) -> None:
            if str(sample.encoding) != encoding:  # another type on the key: ROS 2 would misread it
                self.count("wrong_type")
                return
            publisher.put(sample.payload)  # the CDR as it came, not decoded
            self.count("out")

        self._declared.append(self.session.declare_subscriber(key, on_sample))

    def loops(self) -> list[RateLoop]:
        return [RateLoop(TELEOP_RATE_HZ, self._send_teleop)] if self.args.teleop else []

    def teardown(self) -> None:
        if self.node is not None:
            self.node.close()

    # --- from the robot to ROS 2 -----------------------------------------------------------------------------

    def _put(self, topic: topics.Topic, msg: Any) -> None:
        self.publishers[topic.ros_name].put(messages.encode(msg))
        self.count("out")

    def _on_status(self, msg: Any) -> None:
        """A host's status to ROS 2's ``/diagnostics``, once it fits the declared schema."""
        try:
            status.from_message(msg)
        except status.StatusError:
            self.count("malformed")
            return
        self._put(topics.DIAGNOSTICS, msg)

    def _on_odom(self, odom: Any) -> None:
        self._put(topics.TF, transforms.from_odometry(odom))

    def _on_stereo(self, pair: str, sample: zenoh.Sample) -> None:
        payload = sample.payload.to_bytes()
        try:
            image = image_span.left_image(payload)
            stereo = messages.decode(payload, "lagr_msgs/msg/StereoPair")
        except (image_span.SpanError, messages.DecodeError) as exc:
            self.count("malformed")
            self._log_rarely("malformed", "dropped malformed stereo pair on %s: %s", str(sample.key_expr), exc)
            return
        self.publishers[topics.image(pair).ros_name].put(image)
        self._put(topics.camera_info(pair), stereo.left_info)
        self._put(topics.TF, transforms.camera_mount(stereo))

    def _on_votes(self, votes: Any) -> None:
        self._put(topics.MARKERS, self.vote_arrows(votes))

    def _on_feedback(self, point: Any) -> None:
        self._ids["feedback"] += 1
        self._put(topics.MARKERS, markers.feedback_point(point, self._ids["feedback"]))

    def _on_hazard(self, found: Any) -> None:
        self._ids["hazards"] += 1
        self._put(topics.MARKERS, markers.hazard(found, self._ids["hazards"]))

    # --- from ROS 2 to the robot -----------------------------------------------------------------------------

    def _ros_input(self, typename: str, handle) -> Any:
        """A handler of ROS 2 samples of ``typename``: decoded, checked by ``handle``, refusals counted."""
        messages.prepare(typename)

        def on_sample(sample: zenoh.Sample) -> None:
            self.count("in")
            try:
                handle(messages.decode(sample.payload.to_bytes(), typename))
            except messages.DecodeError as exc:
                self._refuse("malformed", f"dropped a malformed {typename} from ROS 2: {exc}")
            except inputs.InputRefused as exc:
                self._refuse(exc.kind, f"refused from ROS 2: {exc}")

        return on_sample

    def _refuse(self, kind: str, message: str) -> None:
        self.count(kind)
        if kind not in self._refusals_logged:  # once per kind: a flood of them is one problem
            self._refusals_logged.add(kind)
            self.log.warning("%s (counted as %s from now on)", message, kind)

    def _on_goal(self, pose: Any) -> None:
        x, y = inputs.checked_goal(pose, self.args.map_size)
        goal = messages.default("geometry_msgs/msg/PoseStamped", header=messages.header(self.clock.now(), "map"))
        goal.pose.position.x, goal.pose.position.y, goal.pose.orientation.w = x, y, 1.0
        self.goal_out.put(goal)
        self.count("goals")
        self.log.info("goal (%.2f, %.2f) from ROS 2", x, y)

    def _on_cmd_vel(self, twist: Any) -> None:
        teleop = inputs.checked_twist(twist, self.vehicle)
        if teleop.clamped:
            self._refuse("teleop_clamped", "cmd_vel over the vehicle's limits, clamped to them")
        with self._teleop_lock:
            self._teleop = (self.clock.now(), teleop)

    def _send_teleop(self, now: float) -> None:
        with self._teleop_lock:
            latest = self._teleop
        if latest is None or now - latest[0] > self.args.teleop_hold:
            return  # nothing fresh: the low-level watchdog brings the robot to a stop
        cmd = messages.default("geometry_msgs/msg/TwistStamped", header=messages.header(now, "base_link"))
        cmd.twist.linear.x, cmd.twist.angular.z = latest[1].speed, latest[1].yaw_rate
        self.cmd_out.put(cmd)

    def status_values(self) -> dict[str, object]:
        published = {name: pub.published for name, pub in self.publishers.items()}
        return {"ros_domain_id": self.args.ros_domain_id, "ros_topics": len(published),
                "ros_published": sum(published.values())}


def main(argv: Sequence[str] | None = None) -> int:
    return Ros2Bridge.main(argv)


if __name__ == "__main__":
    raise SystemExit(main())
