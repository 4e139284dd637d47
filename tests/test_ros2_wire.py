"""rmw_zenoh's wire format as ``ros2_bridge.wire`` writes it, against the values rmw_zenoh's own design
document (``docs/design.md`` of ros2/rmw_zenoh) gives: data keys, tokens, the attachment, the type hash."""

from __future__ import annotations

import struct

import pytest

from ros2_bridge import wire

# rmw_zenoh docs/design.md, "Topic and Service name mapping" and "Graph Cache"
STRING_HASH = "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"
CHATTER_KEY = f"0/chatter/std_msgs::msg::dds_::String_/{STRING_HASH}"
ROBOT1_CHATTER_KEY = f"0/robot1/chatter/std_msgs::msg::dds_::String_/{STRING_HASH}"
LISTENER_NODE = "@ros2_lv/2/aac3178e146ba6f1fc6e6a4085e77f21/0/0/NN/%/%/listener"
LISTENER_SUBSCRIPTION = ("@ros2_lv/2/aac3178e146ba6f1fc6e6a4085e77f21/0/10/MS/%/%/listener/%chatter/"
                         f"std_msgs::msg::dds_::String_/{STRING_HASH}/")


def test_the_type_hash_of_std_msgs_string_is_the_one_rmw_zenoh_documents():
    assert wire.type_hash("std_msgs/msg/String") == STRING_HASH


def test_data_keys_with_and_without_a_namespace_are_rmw_zenoh_s():
    assert wire.data_key(0, "/chatter", "std_msgs/msg/String") == CHATTER_KEY
    assert wire.data_key(0, wire.fully_qualified("/robot1", "chatter"), "std_msgs/msg/String") == ROBOT1_CHATTER_KEY
    odom = wire.data_key(3, wire.fully_qualified("/lagr", "odom"), "nav_msgs/msg/Odometry")
    assert odom.startswith("3/lagr/odom/nav_msgs::msg::dds_::Odometry_/RIHS01_") and len(odom.rsplit("_", 1)[1]) == 64


def test_names_resolve_in_the_namespace_unless_absolute():
    assert wire.fully_qualified("/lagr", "gps/fix") == "/lagr/gps/fix"
    assert wire.fully_qualified("/lagr", "/tf") == "/tf"
    assert wire.fully_qualified("/a/b/", "eye/left/image_raw") == "/a/b/eye/left/image_raw"
    assert wire.fully_qualified("", "chatter") == "/chatter"
    with pytest.raises(wire.WireError):
        wire.fully_qualified("/lagr", "/")


def test_node_and_subscription_tokens_are_rmw_zenoh_s():
    listener = wire.NodeName(domain=2, zid="aac3178e146ba6f1fc6e6a4085e77f21", node_id=0, namespace="",
                             name="listener")
    assert listener.node_token() == LISTENER_NODE
    token = listener.entity_token(10, wire.SUBSCRIPTION, "/chatter", "std_msgs/msg/String", wire.Qos(depth=10))
    assert token == LISTENER_SUBSCRIPTION + "1:2:1,10:,:,:,,"


def test_a_namespaced_publisher_token_mangles_every_slash():
    node = wire.NodeName(domain=0, zid="28fb0807f77d0acf7ad9ce50d918983c", node_id=0, namespace="/lagr", name="lagr")
    token = node.entity_token(3, wire.PUBLISHER, "/lagr/gps/fix", "sensor_msgs/msg/NavSatFix", wire.Qos())
    parts = token.split("/")
    assert parts[:9] == ["@ros2_lv", "0", "28fb0807f77d0acf7ad9ce50d918983c", "0", "3", "MP", "%", "%lagr", "lagr"]
    assert parts[9] == "%lagr%gps%fix" and parts[10] == "sensor_msgs::msg::dds_::NavSatFix_"
    assert parts[11] == wire.type_hash("sensor_msgs/msg/NavSatFix") and len(parts) == 13


def test_the_qos_component_writes_rmw_s_enum_values():
    assert wire.Qos(reliable=True, depth=10).token() == "1:2:1,10:,:,:,,"  # reliable, volatile, keep last 10
    assert wire.Qos(reliable=False, depth=5).token() == "2:2:1,5:,:,:,,"  # best effort


def test_the_attachment_is_sequence_time_length_and_gid_little_endian():
    gid = bytes(range(16))
    data = wire.attachment(7, 1_700_000_000_123_456_789, gid)
    # the design document: 8 bytes sequence number, 8 bytes timestamp (int64, little-endian), 1 byte GID length, GID
    assert data == struct.pack("<q", 7) + struct.pack("<q", 1_700_000_000_123_456_789) + b"\x10" + gid
    assert len(data) == 33 and wire.parse_attachment(data) == (7, 1_700_000_000_123_456_789, gid)
    with pytest.raises(wire.WireError):
        wire.parse_attachment(data[:-1])
    with pytest.raises(wire.WireError):
        wire.parse_attachment(data[:16] + b"\x08" + data[17:])
    with pytest.raises(wire.WireError):
        wire.attachment(1, 0, b"short")


def test_gids_are_16_bytes_and_differ_between_tokens():
    a, b = wire.gid_of("@ros2_lv/0/x/0/1/MP/%/%/n/%a/t/h/q"), wire.gid_of("@ros2_lv/0/x/0/2/MP/%/%/n/%a/t/h/q")
    assert len(a) == len(b) == 16 and a != b
