"""The ROS 2 bridge's parts without a session: the image cut out of a stereo pair, the input checks, the
markers and the transforms, all read back by rosbags."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lagr.vehicle.vehicle_profile import load_vehicle
from lagr.wire import images, messages
from ros2_bridge import image_span, inputs, markers, transforms


def _pair(frame: str = "left", size: tuple[int, int] = (24, 32)):
    rng = np.random.default_rng(len(frame))
    left = rng.integers(0, 255, (*size, 3), dtype=np.uint8)
    right = rng.integers(0, 255, (*size, 3), dtype=np.uint8)
    mount = messages.default("geometry_msgs/msg/Pose")
    mount.position.x, mount.position.z, mount.orientation.w = 0.3, 1.1, 1.0
    return images.stereo_pair_msg(12.25, frame, left, right, 30.0, 0.3, left_in_base=mount)


@pytest.mark.parametrize("frame", ["left", "right", "ab", "abc", "a" * 9])
def test_the_left_image_cut_from_a_pair_is_byte_for_byte_its_own_cdr(frame):
    pair = _pair(frame)
    cut = image_span.left_image(messages.encode(pair))
    assert cut == messages.encode(pair.left)
    decoded = messages.decode(cut, "sensor_msgs/msg/Image")
    assert np.array_equal(images.image_array(decoded), images.image_array(pair.left))


def test_a_truncated_or_foreign_pair_is_refused_not_misread():
    raw = messages.encode(_pair())
    for bad in (raw[:40], raw[:len(raw) // 4],  # cut inside the left image
                 b"\x00\x00\x00\x00" + raw[4:], b"", b"\x00\x01\x00\x00" + b"\xff" * 64):
        with pytest.raises(image_span.SpanError):
            image_span.left_image(bad)


def _goal(x: float, y: float, frame: str = "map"):
    pose = messages.default("geometry_msgs/msg/PoseStamped", header=messages.header(1.0, frame))
    pose.pose.position.x, pose.pose.position.y = x, y
    return pose


def test_a_goal_is_taken_in_the_map_and_inside_it_only():
    assert inputs.checked_goal(_goal(12.0, -4.5), 200.0) == (12.0, -4.5)
    assert inputs.checked_goal(_goal(1.0, 2.0, "odom"), 200.0) == (1.0, 2.0)
    for goal, kind in ((_goal(math.nan, 0.0), "goal_not_finite"), (_goal(0.0, math.inf), "goal_not_finite"),
                       (_goal(1.0, 1.0, "base_link"), "goal_unknown_frame"),
                       (_goal(1.0, 1.0, ""), "goal_unknown_frame"),
                       (_goal(100.0, 0.0), "goal_outside_map"), (_goal(0.0, -150.0), "goal_outside_map")):
        with pytest.raises(inputs.InputRefused) as refused:
            inputs.checked_goal(goal, 200.0)
        assert refused.value.kind == kind


def _twist(speed: float, yaw_rate: float):
    twist = messages.default("geometry_msgs/msg/Twist")
    twist.linear.x, twist.angular.z = speed, yaw_rate
    return twist


@pytest.mark.parametrize("vehicle_name", ["lagr", "agilex_scout2"])
def test_a_teleop_twist_is_clamped_to_the_vehicle_s_limits(vehicle_name):
    vehicle = load_vehicle(vehicle_name)
    within = inputs.checked_twist(_twist(0.2, 0.1), vehicle)
    assert (within.speed, within.yaw_rate, within.clamped) == (0.2, 0.1, False)
    over = inputs.checked_twist(_twist(50.0, -50.0), vehicle)
    assert over.clamped and over.speed == vehicle.top_speed_mps and over.yaw_rate == -vehicle.max_yaw_rate_rps
    with pytest.raises(inputs.InputRefused) as refused:
        inputs.checked_twist(_twist(math.nan, 0.0), vehicle)
    assert refused.value.kind == "teleop_not_finite"


def test_votes_become_one_arrow_per_action_vetoed_short_and_red_chosen_green():
    votes = messages.default("lagr_msgs/msg/Votes", header=messages.header(3.0, "base_link"),
                             angles=np.array([-0.5, 0.0, 0.5], dtype=np.float32),
                             total=np.array([0.2, 1.0, 0.9], dtype=np.float32),
                             vetoed=np.array([True, False, False]), chosen=1)
    arrows = markers.VoteArrows()
    arrows(messages.default("lagr_msgs/msg/Votes", angles=np.zeros(5, np.float32), total=np.ones(5, np.float32),
                            vetoed=np.zeros(5, bool), chosen=0))  # an earlier cycle with more actions
    array = messages.decode(messages.encode(arrows(votes)), markers.MARKER_ARRAY)
    assert [m.id for m in array.markers] == [0, 1, 2] and {m.header.frame_id for m in array.markers} == {"base_link"}
    vetoed, chosen, other = array.markers
    assert vetoed.scale.x == pytest.approx(markers.ARROW_VETOED_M) and vetoed.color.r > 0.8
    assert chosen.scale.x == pytest.approx(markers.ARROW_MAX_M) and chosen.color.g > 0.8
    assert other.scale.x == pytest.approx(markers.ARROW_MAX_M * 0.9, rel=1e-6)
    assert math.atan2(other.pose.orientation.z, other.pose.orientation.w) * 2 == pytest.approx(0.5, abs=1e-6)


def test_feedback_points_and_hazards_are_markers_where_they_are_in_the_map():
    point = messages.default("lagr_msgs/msg/FeedbackPoint", header=messages.header(4.0, "map"), radius=0.3)
    point.position.x, point.position.y = 5.0, -2.0
    found = messages.default("lagr_msgs/msg/Hazard", header=messages.header(4.0, "map"), kind=0)
    found.position.x = 7.5
    cylinder = messages.decode(messages.encode(markers.feedback_point(point, 4)), markers.MARKER_ARRAY).markers[0]
    cube = messages.decode(messages.encode(markers.hazard(found, 2)), markers.MARKER_ARRAY).markers[0]
    assert (cylinder.ns, cylinder.id, cylinder.type, cylinder.pose.position.x, cylinder.pose.position.y) == \
        ("feedback", 4, markers.CYLINDER, 5.0, -2.0)
    assert cylinder.scale.x == pytest.approx(0.6)
    assert (cube.ns, cube.id, cube.type, cube.pose.position.x) == ("hazards", 2, markers.CUBE, 7.5)


def test_tf_is_map_to_odom_to_base_link_and_each_camera_on_base_link():
    odom = messages.default("nav_msgs/msg/Odometry", header=messages.header(5.5, "map"), child_frame_id="base_link")
    odom.pose.pose.position.x, odom.pose.pose.position.y, odom.pose.pose.orientation.w = 3.0, 4.0, 1.0
    tf = messages.decode(messages.encode(transforms.from_odometry(odom)), transforms.TF_MESSAGE)
    chain = [(t.header.frame_id, t.child_frame_id) for t in tf.transforms]
    assert chain == [("map", "odom"), ("odom", "base_link")]
    assert tf.transforms[0].transform.rotation.w == 1.0 and tf.transforms[1].transform.translation.x == 3.0
    assert messages.seconds(tf.transforms[1].header.stamp) == pytest.approx(5.5)
    mount = messages.decode(messages.encode(transforms.camera_mount(_pair())), transforms.TF_MESSAGE).transforms[0]
    assert (mount.header.frame_id, mount.child_frame_id) == ("base_link", "left_left_optical")
    assert (mount.transform.translation.x, mount.transform.translation.z) == (0.3, 1.1)
