"""The pose and IMU messages packed with struct are byte for byte what rosbags writes."""

from __future__ import annotations

import struct

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lagr.wire import messages, pose_cdr
from lagr.wire.pose_cdr import IMU_FLOATS, IMU_TYPE, ODOMETRY_FLOATS, ODOMETRY_TYPE

stamps = st.one_of(st.just(0.0), st.floats(min_value=0.0, max_value=2.1e9))
names = st.text(max_size=12)


def _floats(count: int):
    return st.lists(st.floats(allow_nan=False, width=64), min_size=count, max_size=count)


def _odometry(t: float, frame_id: str, child: str, v: list[float]):
    msg = messages.default(ODOMETRY_TYPE, header=messages.header(t, frame_id), child_frame_id=child)
    pose, twist = msg.pose.pose, msg.twist.twist
    pose.position.x, pose.position.y, pose.position.z = v[0:3]
    pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w = v[3:7]
    msg.pose.covariance = np.array(v[7:43])
    twist.linear.x, twist.linear.y, twist.linear.z = v[43:46]
    twist.angular.x, twist.angular.y, twist.angular.z = v[46:49]
    msg.twist.covariance = np.array(v[49:85])
    return msg


def _imu(t: float, frame_id: str, v: list[float]):
    msg = messages.default(IMU_TYPE, header=messages.header(t, frame_id))
    msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w = v[0:4]
    msg.orientation_covariance = np.array(v[4:13])
    msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z = v[13:16]
    msg.angular_velocity_covariance = np.array(v[16:25])
    msg.linear_acceleration.x, msg.linear_acceleration.y, msg.linear_acceleration.z = v[25:28]
    msg.linear_acceleration_covariance = np.array(v[28:37])
    return msg


@settings(max_examples=300, deadline=None)
@given(stamps, names, names, _floats(ODOMETRY_FLOATS))
def test_odometry_is_byte_for_byte_what_rosbags_writes(t, frame_id, child, values):
    packed = pose_cdr.odometry(frame_id, child).pack(t, *values)
    assert packed == messages.encode(_odometry(t, frame_id, child, values))
    assert messages.decode(packed, ODOMETRY_TYPE).child_frame_id == child


@settings(max_examples=300, deadline=None)
@given(stamps, names, _floats(IMU_FLOATS))
def test_imu_is_byte_for_byte_what_rosbags_writes(t, frame_id, values):
    packed = pose_cdr.imu(frame_id).pack(t, *values)
    assert packed == messages.encode(_imu(t, frame_id, values))
    assert list(messages.decode(packed, IMU_TYPE).linear_acceleration_covariance) == values[28:37]


def test_a_message_with_too_few_or_too_many_values_is_refused():
    odometry = pose_cdr.odometry("map", "base_link")
    with pytest.raises(struct.error):
        odometry.pack(1.0, *([0.0] * (ODOMETRY_FLOATS - 1)))
    with pytest.raises(struct.error):
        odometry.pack(1.0, *([0.0] * (ODOMETRY_FLOATS + 1)))
