"""rmw_zenoh's wire format: data keys, liveliness tokens, QoS strings, attachments, type names and hashes.

What makes a Zenoh sample a ROS 2 message to an ``rmw_zenoh_cpp`` node (Jazzy and newer), as ``rmw_zenoh``'s
``docs/design.md`` gives it:

- data on ``<domain>/<fully qualified topic without its leading '/'>/<DDS type name>/<type hash>``;
- every entity announced by a liveliness token
  ``@ros2_lv/<domain>/<zid>/<nid>/<eid>/<kind>/<enclave>/<namespace>/<node>[/<topic>/<type>/<hash>/<qos>]``
  whose components have every ``/`` mangled to ``%`` (an empty one is ``%``);
- every sample carrying a 33-byte attachment: sequence number and source time (int64 little-endian each),
  a length byte 16 and the publisher's 16-byte GID.

The type hash is REP-2011's ``RIHS01_`` hash of the type description, computed by rosbags from the same
Jazzy type store every payload is encoded with.
"""

from __future__ import annotations

import hashlib
import struct
from dataclasses import dataclass

from lagr.wire import messages

LIVELINESS_PREFIX = "@ros2_lv"
GID_BYTES = 16
_ATTACHMENT = struct.Struct("<qqB")
ATTACHMENT_BYTES = _ATTACHMENT.size + GID_BYTES

# rmw's enum values, as the QoS component of a token writes them
RELIABLE, BEST_EFFORT = 1, 2
TRANSIENT_LOCAL, VOLATILE = 1, 2
KEEP_LAST, KEEP_ALL = 1, 2

NODE, PUBLISHER, SUBSCRIPTION = "NN", "MP", "MS"


class WireError(ValueError):
    """Bytes or a name that rmw_zenoh's format does not allow."""


def dds_type_name(typename: str) -> str:
    """``nav_msgs/msg/Odometry`` → ``nav_msgs::msg::dds_::Odometry_``."""
    package, kind, name = typename.split("/")
    return f"{package}::{kind}::dds_::{name}_"


def type_hash(typename: str) -> str:
    """The ``RIHS01_`` type hash of a Jazzy type (a ROS 2 subscriber with another hash receives nothing)."""
    return messages.typestore().hash_rihs01(typename)


def fully_qualified(namespace: str, name: str) -> str:
    """A topic name resolved in a node's namespace: absolute names stay, relative ones go under it."""
    if not name or name.strip("/") == "":
        raise WireError(f"invalid topic name {name!r}")
    if name.startswith("/"):
        return "/" + name.strip("/")
    return "/" + "/".join(part for part in (namespace.strip("/"), name.strip("/")) if part)


def mangle(component: str) -> str:
    """A token component: every ``/`` becomes ``%``; an empty component is ``%``."""
    return component.replace("/", "%") or "%"


def data_key(domain: int, topic: str, typename: str) -> str:
    """The key a topic's samples travel on."""
    return f"{domain}/{topic.strip('/')}/{dds_type_name(typename)}/{type_hash(typename)}"


@dataclass(frozen=True)
class Qos:
    """The QoS an entity announces; ours are all volatile keep-last (no transient-local cache here)."""

    reliable: bool = True
    depth: int = 10

    def token(self) -> str:
        """``reliability:durability:history,depth:deadline:lifespan:liveliness`` with rmw's numbers."""
        reliability = RELIABLE if self.reliable else BEST_EFFORT
        return f"{reliability}:{VOLATILE}:{KEEP_LAST},{self.depth}:,:,:,,"


@dataclass(frozen=True)
class NodeName:
    """Where a ROS 2 node sits: domain, Zenoh session id, node id, namespace, name, enclave."""

    domain: int
    zid: str
    node_id: int
    namespace: str
    name: str
    enclave: str = ""

    def _prefix(self, entity_id: int, kind: str) -> str:
        return "/".join((LIVELINESS_PREFIX, str(self.domain), self.zid, str(self.node_id), str(entity_id), kind,
                         mangle(self.enclave), mangle(self.namespace), self.name))

    def node_token(self) -> str:
        return self._prefix(self.node_id, NODE)

    def entity_token(self, entity_id: int, kind: str, topic: str, typename: str, qos: Qos) -> str:
        return "/".join((self._prefix(entity_id, kind), mangle(topic), dds_type_name(typename), type_hash(typename),
                         qos.token()))


def gid_of(token: str) -> bytes:
    """A 16-byte GID for an entity, from its token (unique as the token is)."""
    return hashlib.sha256(token.encode()).digest()[:GID_BYTES]


def attachment(sequence: int, source_time_ns: int, gid: bytes) -> bytes:
    """The attachment every sample carries."""
    if len(gid) != GID_BYTES:
        raise WireError(f"a GID has {GID_BYTES} bytes, not {len(gid)}")
    return _ATTACHMENT.pack(sequence, source_time_ns, GID_BYTES) + gid


def parse_attachment(data: bytes) -> tuple[int, int, bytes]:
    """(sequence number, source time in ns, GID) of a sample's attachment."""
    if len(data) != ATTACHMENT_BYTES:
        raise WireError(f"an attachment has {ATTACHMENT_BYTES} bytes, not {len(data)}")
    sequence, source_time_ns, gid_length = _ATTACHMENT.unpack_from(data)
    if gid_length != GID_BYTES:
        raise WireError(f"the attachment's GID length byte is {gid_length}, not {GID_BYTES}")
    return sequence, source_time_ns, bytes(data[_ATTACHMENT.size:])
