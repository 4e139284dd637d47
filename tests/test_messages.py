"""The wire codec: every type round-trips; garbage, truncation and other
types raise DecodeError and nothing else."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lagr.wire import images, messages
from tests.helpers.publisher import odometry

WIRE_TYPES = messages.wire_types()


def test_project_types_are_registered():
    project = messages.project_types()
    for name in ("CanFrame", "StereoPair", "TerrainPatch", "TraversabilityPatch", "Hazard", "Votes", "MapUpdate"):
        assert f"lagr_msgs/msg/{name}" in project


def test_can_frame_mirrors_can_msgs_frame():
    _, fields = messages.typestore().fielddefs["lagr_msgs/msg/CanFrame"]
    names = [name for name, _ in fields]
    assert names == ["header", "id", "is_rtr", "is_extended", "is_error", "dlc", "data"]


@pytest.mark.parametrize("typename", WIRE_TYPES)
def test_every_type_round_trips(typename):
    msg = messages.default(typename)
    payload = messages.encode(msg)
    again = messages.decode(payload, typename)
    assert messages.encode(again) == payload


def test_populated_message_round_trips_exactly():
    msg = odometry(7)
    decoded = messages.decode(messages.encode(msg), "nav_msgs/msg/Odometry")
    assert decoded.pose.pose.position.x == 7.0
    assert decoded.pose.pose.position.y == -3.5
    assert decoded.child_frame_id == "base_link"
    assert messages.seconds(decoded.header.stamp) == pytest.approx(100.14)


def test_stereo_pair_images_survive():
    rng = np.random.default_rng(1)
    left = rng.integers(0, 255, (240, 320, 3), dtype=np.uint8)
    right = rng.integers(0, 255, (240, 320, 3), dtype=np.uint8)
    msg = images.stereo_pair_msg(3.25, "left", left, right, fx=250.0, baseline_m=0.12)
    decoded = messages.decode(messages.encode(msg), "lagr_msgs/msg/StereoPair")
    assert np.array_equal(images.image_array(decoded.left), left)
    assert np.array_equal(images.image_array(decoded.right, "rgb8", (320, 240)), right)
    assert decoded.right_info.p[3] == pytest.approx(-250.0 * 0.12)
    with pytest.raises(images.ImageError):
        images.image_array(decoded.left, expect_size=(640, 480))


@settings(max_examples=40, deadline=None)
@given(data=st.binary(max_size=512))
@pytest.mark.parametrize("typename", WIRE_TYPES)
def test_random_bytes_raise_only_decode_error(typename, data):
    for payload in (data, b"\x00\x01\x00\x00" + data):
        try:
            messages.decode(payload, typename)
        except messages.DecodeError:
            pass


def _populated(typename):
    msg = messages.default(typename)
    if hasattr(msg, "header"):
        msg.header.frame_id = "some_frame"
    return msg


@settings(max_examples=25, deadline=None)
@given(cut=st.floats(min_value=0.0, max_value=1.0, exclude_max=True))
@pytest.mark.parametrize("typename", WIRE_TYPES)
def test_truncated_payload_raises_decode_error(typename, cut):
    payload = messages.encode(_populated(typename))
    keep = int(cut * (len(payload) - 4))  # strictly shorter than the message body
    truncated = payload[:keep]
    if len(payload) - len(truncated) <= 3:
        return  # only trailing padding removed
    with pytest.raises(messages.DecodeError):
        messages.decode(truncated, typename)


def test_payload_of_another_type_raises():
    clock = messages.encode(messages.default("rosgraph_msgs/msg/Clock"))
    with pytest.raises(messages.DecodeError):
        messages.decode(clock, "sensor_msgs/msg/Image")
    odom = messages.encode(odometry(1))
    with pytest.raises(messages.DecodeError, match="expected sensor_msgs/msg/Image"):
        messages.decode_sample(odom, messages.encoding_for("nav_msgs/msg/Odometry"), "sensor_msgs/msg/Image")
    with pytest.raises(messages.DecodeError):
        messages.decode_sample(odom, "application/octet-stream", "nav_msgs/msg/Odometry")


def test_unknown_type_raises_decode_error():
    with pytest.raises(messages.DecodeError):
        messages.decode(b"\x00\x01\x00\x00", "nope_msgs/msg/Nothing")


def test_encoding_names_the_type():
    enc = messages.encoding_for("nav_msgs/msg/Odometry")
    assert enc == "application/cdr;nav_msgs/msg/Odometry"
    assert messages.type_from_encoding(enc) == "nav_msgs/msg/Odometry"
    assert messages.type_from_encoding("text/plain") is None


def test_time_helpers():
    assert messages.seconds(messages.time_msg(12.345678901)) == pytest.approx(12.345678901)
    assert messages.time_msg(float("nan")).sec == 0


def test_prepare_builds_the_codec_and_names_an_unknown_type():
    store = messages.typestore()
    typename = "geometry_msgs/msg/PointStamped"
    store.cache.pop(typename, None)
    messages.prepare(typename)
    assert typename in store.cache  # the generated (de)serialisers, which the first sample would build
    with pytest.raises(messages.DecodeError, match="unknown message type"):
        messages.prepare("lagr_msgs/msg/NoSuchThing")


def test_a_hosts_subscriptions_publishers_and_clock_are_prepared_at_setup(router):
    from lagr.hosting.host import Host

    store = messages.typestore()
    types = ("geometry_msgs/msg/TwistStamped", "nav_msgs/msg/Odometry", "rosgraph_msgs/msg/Clock")
    for typename in types:
        store.cache.pop(typename, None)
    host = Host(Host.build_parser().parse_args(["--clock", "sim", "--connect", router]))
    host.start()
    try:
        host.subscribe("test/prepare/cmd", types[0], lambda msg: None)
        host.publisher("test/prepare/odom", types[1])
        assert [t for t in types if t not in store.cache] == []
    finally:
        host.close()
